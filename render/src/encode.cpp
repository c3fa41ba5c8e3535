// Tone mapping, sRGB encoding and in-memory image files: PNG and JPEG with libpng and
// libjpeg-turbo (engine/image), WebP and EXR, and environment maps, through the OpenImageIO
// module, loaded only then.
#include "render_math.hpp"

#include "vantage/engine/core/error.hpp"
#include "vantage/render/render.hpp"

#include "vantage/engine/image/image_codec.hpp"
#include "vantage/engine/image/oiio_module.hpp"

#include <algorithm>
#include <cmath>

namespace vantage::render {

using engine::Error;
using engine::ErrorCode;

Vec3f toneMap(Vec3f c, ToneMap mode) {
    c = {std::max(c.x, 0.f), std::max(c.y, 0.f), std::max(c.z, 0.f)};
    switch (mode) {
        case ToneMap::Linear: return c;
        case ToneMap::Aces: {  // Narkowicz 2015
            auto f = [](float x) { return std::clamp(x * (2.51f * x + 0.03f) / (x * (2.43f * x + 0.59f) + 0.14f), 0.f, 1.f); };
            return {f(c.x * 0.6f), f(c.y * 0.6f), f(c.z * 0.6f)};
        }
        case ToneMap::PbrNeutral: {  // Khronos PBR Neutral
            const float start = 0.8f - 0.04f, desaturation = 0.15f;
            float x = std::min(c.x, std::min(c.y, c.z));
            float offset = x < 0.08f ? x - 6.25f * x * x : 0.04f;
            c = c - Vec3f{offset, offset, offset};
            float peak = maxComponent(c);
            if (peak < start) return c;
            const float d = 1 - start;
            float newPeak = 1 - d * d / (peak + d - start);
            c = c * (newPeak / peak);
            float g = 1 - 1 / (desaturation * (peak - newPeak) + 1);
            return lerp(c, Vec3f{newPeak, newPeak, newPeak}, g);
        }
    }
    return c;
}

std::shared_ptr<const EnvironmentMap> loadEnvironmentMap(const std::string& path) {
    engine::oiio::FloatPixels px = engine::oiio::readFile(path, uint64_t(1) << 26);
    if (px.width < 2) throw Error(ErrorCode::InvalidInput, "the environment map '" + path + "' has an unusable size");
    auto map = std::make_shared<EnvironmentMap>();
    map->width = px.width, map->height = px.height;
    map->rgb.resize(size_t(px.width) * size_t(px.height) * 3);
    for (size_t i = 0; i < size_t(px.width) * size_t(px.height); ++i)
        for (int c = 0; c < 3; ++c) {
            float v = px.data[i * size_t(px.channels) + size_t(std::min(c, px.channels - 1))];
            map->rgb[3 * i + size_t(c)] = std::isfinite(v) ? std::max(v, 0.f) : 0.f;
        }
    return map;
}

namespace {

/// Linear, premultiplied alpha as EXR expects (or composited over the background).
std::vector<float> linearPixels(const FloatImage& img, bool alpha, float gain, const EncodeOptions& o) {
    const size_t n = size_t(img.width) * size_t(img.height);
    const int channels = alpha ? 4 : 3;
    std::vector<float> px(n * size_t(channels));
    const float bg[3] = {o.backgroundColor.x, o.backgroundColor.y, o.backgroundColor.z};
    for (size_t i = 0; i < n; ++i) {
        float a = alpha ? img.rgba[4 * i + 3] : 1;
        for (int k = 0; k < 3; ++k) {
            float c = img.rgba[4 * i + size_t(k)] * gain;
            px[i * size_t(channels) + size_t(k)] = alpha ? c * a : c * img.rgba[4 * i + 3] + bg[k] * (1 - img.rgba[4 * i + 3]);
        }
        if (alpha) px[i * 4 + 3] = a;
    }
    return px;
}

/// Tone-mapped, sRGB-encoded 8-bit RGB(A); without alpha composited over the background in display space.
engine::Image displayPixels(const FloatImage& img, bool alpha, float gain, const EncodeOptions& o) {
    const size_t n = size_t(img.width) * size_t(img.height);
    engine::Image out;
    out.width = img.width, out.height = img.height, out.channels = alpha ? 4 : 3;
    out.pixels.resize(n * size_t(out.channels));
    const size_t channels = size_t(out.channels);
    auto q = [](float v) { return uint8_t(std::lround(std::clamp(v, 0.f, 1.f) * 255)); };
    const Vec3f bg = {linearToSrgb(o.backgroundColor.x), linearToSrgb(o.backgroundColor.y), linearToSrgb(o.backgroundColor.z)};
    for (size_t i = 0; i < n; ++i) {
        float a = img.rgba[4 * i + 3];
        Vec3f c = toneMap(Vec3f{img.rgba[4 * i], img.rgba[4 * i + 1], img.rgba[4 * i + 2]} * gain, o.toneMap);
        c = {linearToSrgb(c.x), linearToSrgb(c.y), linearToSrgb(c.z)};
        if (!alpha) c = c * a + bg * (1 - a);
        out.pixels[i * channels] = q(c.x), out.pixels[i * channels + 1] = q(c.y), out.pixels[i * channels + 2] = q(c.z);
        if (alpha) out.pixels[i * 4 + 3] = q(a);
    }
    return out;
}

}  // namespace

std::vector<uint8_t> encodeImage(const FloatImage& img, ImageFormat format, const EncodeOptions& o) {
    if (img.width <= 0 || img.height <= 0 || img.rgba.size() != size_t(img.width) * size_t(img.height) * 4)
        throw Error(ErrorCode::Internal, "encode: malformed image");
    const bool alpha = o.transparent && format != ImageFormat::Jpeg;
    const float gain = std::exp2(o.exposure);
    switch (format) {
        case ImageFormat::Png: return engine::encodePng(displayPixels(img, alpha, gain, o));
        case ImageFormat::Jpeg: return engine::encodeJpeg(displayPixels(img, false, gain, o), o.jpegQuality);
        case ImageFormat::Webp: {
            engine::Image px = displayPixels(img, alpha, gain, o);
            return engine::oiio::encode(px.pixels, px.width, px.height, px.channels, engine::ImageFileFormat::Webp);
        }
        case ImageFormat::Exr:
            return engine::oiio::encode(linearPixels(img, alpha, gain, o), img.width, img.height, alpha ? 4 : 3,
                                        engine::ImageFileFormat::Exr, "zip");
    }
    throw Error(ErrorCode::Internal, "encode: unknown format");
}

}  // namespace vantage::render
