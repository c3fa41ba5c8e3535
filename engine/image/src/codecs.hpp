// The image stage's own codecs (libpng, libjpeg-turbo), behind image_codec.hpp's dispatch.
#pragma once

#include "vantage/engine/image/image_codec.hpp"

namespace vantage::engine::detail {

/// `why` is the reason alone ("IHDR: CRC error"); image_codec.cpp words the problem.
std::optional<ImageHeader> readPngHeader(std::span<const uint8_t>, std::string& why);
std::optional<Image> decodePng(std::span<const uint8_t>, std::string& why);

/// cmyk: an Adobe CMYK or YCCK JPEG, which libjpeg does not turn into RGB (OpenImageIO does).
std::optional<ImageHeader> readJpegHeader(std::span<const uint8_t>, bool& cmyk, std::string& why);
/// scaleLog2: 0–3, the DCT scaling 1/2^scaleLog2.
std::optional<Image> decodeJpeg(std::span<const uint8_t>, int scaleLog2, std::string& why);

}  // namespace vantage::engine::detail
