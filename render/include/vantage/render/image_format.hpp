// The output image formats and the sRGB transfer: plain data and functions, no renderer, so that
// the API's request options can name a format without the path tracer's headers.
#pragma once

#include <string>

namespace vantage::render {

enum class ImageFormat { Png, Jpeg, Webp, Exr };

/// "png", "jpeg"/"jpg", "webp", "exr"; throws InvalidInput otherwise.
ImageFormat parseImageFormat(const std::string&);
const char* mimeType(ImageFormat);

/// The sRGB transfer function and its inverse, on [0, 1] (inputs are clamped).
float linearToSrgb(float);
float srgbToLinear(float);

}  // namespace vantage::render
