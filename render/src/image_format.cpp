#include "vantage/render/image_format.hpp"

#include "vantage/engine/core/error.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>

namespace vantage::render {

using engine::Error;
using engine::ErrorCode;

ImageFormat parseImageFormat(const std::string& name) {
    std::string s = name;
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    if (s == "png") return ImageFormat::Png;
    if (s == "jpeg" || s == "jpg") return ImageFormat::Jpeg;
    if (s == "webp") return ImageFormat::Webp;
    if (s == "exr") return ImageFormat::Exr;
    throw Error(ErrorCode::InvalidInput, "unknown image format '" + name + "' (png, jpeg, webp or exr)");
}

const char* mimeType(ImageFormat f) {
    switch (f) {
        case ImageFormat::Png: return "image/png";
        case ImageFormat::Jpeg: return "image/jpeg";
        case ImageFormat::Webp: return "image/webp";
        case ImageFormat::Exr: return "image/x-exr";
    }
    return "application/octet-stream";
}

float linearToSrgb(float x) {
    x = std::clamp(x, 0.f, 1.f);
    return x <= 0.0031308f ? 12.92f * x : 1.055f * std::pow(x, 1 / 2.4f) - 0.055f;
}

float srgbToLinear(float x) {
    x = std::clamp(x, 0.f, 1.f);
    return x <= 0.04045f ? x / 12.92f : std::pow((x + 0.055f) / 1.055f, 2.4f);
}

}  // namespace vantage::render
