// Decoding texture images from memory with OpenImageIO, dimensions checked before decoding.
#pragma once

#include "vantage/engine/limits.hpp"
#include "vantage/engine/scene.hpp"

#include <cstdint>
#include <span>
#include <string>

namespace vantage::engine {

/// Keeps the running total of decoded pixels across the images of one load.
struct ImageBudget {
    uint64_t usedPixels = 0;
};

/// Decodes PNG, JPEG, WebP, … to 8 bits per channel. A header whose width × height exceeds
/// limits.maxImagePixels, or that would exceed maxTotalImagePixels, throws TooLarge before any
/// pixel is decoded; undecodable bytes throw InvalidInput. Never touches the file system.
Image decodeImage(std::span<const uint8_t> bytes, const std::string& name, const LoadLimits& limits,
                  ImageBudget& budget);

}  // namespace vantage::engine
