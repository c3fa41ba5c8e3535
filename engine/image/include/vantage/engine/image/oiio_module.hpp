// OpenImageIO for what it alone reads and writes (WebP, EXR, HDR, TIFF, …), in
// libvantage_oiio.so, opened with dlopen the first time one of these functions is called. It is
// looked for next to the executable, then in ../lib/vantage/ beside it, then in the build tree
// the executable came from (as CMake's build RPATH would). Thread-safe.
#pragma once

#include "vantage/engine/image/image_codec.hpp"

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace vantage::engine::oiio {

/// Whether the module is loaded in this process (false until something needed it).
bool moduleLoaded();

/// The module, loading it if needed: empty when it works, else why it cannot be used.
std::string moduleProblem();

/// The header of in-memory bytes of `format`; std::nullopt with `problem` when unreadable or
/// when the module cannot be loaded.
std::optional<ImageHeader> readHeader(std::span<const uint8_t>, ImageFileFormat format, std::string& problem);

/// The first min(header.channels, 4) channels at 8 bits; std::nullopt with `problem`.
std::optional<Image> decode(std::span<const uint8_t>, const ImageHeader&, std::string& problem);

/// An in-memory file of `format` (Webp, Exr, …) from width × height × channels pixels, uint8 or
/// float (EXR stores half); `compression` is OpenImageIO's attribute ("zip") or empty. Throws
/// Unsupported when the module cannot be loaded, Internal when encoding fails.
std::vector<uint8_t> encode(std::span<const uint8_t> pixels, int width, int height, int channels, ImageFileFormat format,
                            const std::string& compression = "");
std::vector<uint8_t> encode(std::span<const float> pixels, int width, int height, int channels, ImageFileFormat format,
                            const std::string& compression = "");

/// A float image read from a file (an environment map).
struct FloatPixels {
    int width = 0, height = 0, channels = 0;
    std::vector<float> data;  // width × height × channels
};

/// Reads the file, refusing (InvalidInput) more than maxPixels before allocating. Throws
/// InvalidInput when it cannot be read, Unsupported when the module cannot be loaded.
FloatPixels readFile(const std::string& path, uint64_t maxPixels);

}  // namespace vantage::engine::oiio
