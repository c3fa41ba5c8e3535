// Decoding texture images from memory (engine/image), dimensions checked before decoding.
#pragma once

#include "vantage/engine/load/limits.hpp"
#include "vantage/engine/core/scene.hpp"

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace vantage::engine {

struct ImageSource {
    std::span<const uint8_t> bytes;  // encoded: PNG, JPEG, WebP, …
    std::string name;
};

/// An image, or why it could not be used (undecodable bytes are a reason, not an error).
struct DecodedImage {
    std::optional<Image> image;
    std::string problem;
};

/// Decodes every image to 8 bits per channel, in parallel. All headers are read first, in
/// order: one whose width × height exceeds limits.maxImagePixels, or that takes the total past
/// maxTotalImagePixels, throws TooLarge before any pixel is decoded. Each is decoded at the
/// reduction limits.textureTargetSize asks for (reductionFor), or taken from
/// limits.textureCache. Never touches a file.
std::vector<DecodedImage> decodeImages(const std::vector<ImageSource>&, const LoadLimits&);

}  // namespace vantage::engine
