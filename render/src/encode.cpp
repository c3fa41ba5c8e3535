// Tone mapping, sRGB encoding and in-memory image files through OpenImageIO (IOVecOutput: no
// file is written).
#include "render_math.hpp"

#include "vantage/engine/core/error.hpp"
#include "vantage/render/render.hpp"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>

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
    auto in = OIIO::ImageInput::open(path);
    if (!in) throw Error(ErrorCode::InvalidInput, "cannot read the environment map '" + path + "'");
    const OIIO::ImageSpec& spec = in->spec();
    if (spec.width < 2 || spec.height < 1 || spec.nchannels < 1 || uint64_t(spec.width) * uint64_t(spec.height) > (uint64_t(1) << 26))
        throw Error(ErrorCode::InvalidInput, "the environment map '" + path + "' has an unusable size");
    std::vector<float> px(size_t(spec.width) * size_t(spec.height) * size_t(spec.nchannels));
    if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, px.data()))
        throw Error(ErrorCode::InvalidInput, "cannot decode the environment map '" + path + "'");
    auto map = std::make_shared<EnvironmentMap>();
    map->width = spec.width, map->height = spec.height;
    map->rgb.resize(size_t(spec.width) * size_t(spec.height) * 3);
    for (size_t i = 0; i < size_t(spec.width) * size_t(spec.height); ++i)
        for (int c = 0; c < 3; ++c) {
            float v = px[i * size_t(spec.nchannels) + size_t(std::min(c, spec.nchannels - 1))];
            map->rgb[3 * i + size_t(c)] = std::isfinite(v) ? std::max(v, 0.f) : 0.f;
        }
    return map;
}

std::vector<uint8_t> encodeImage(const FloatImage& img, ImageFormat format, const EncodeOptions& o) {
    if (img.width <= 0 || img.height <= 0 || img.rgba.size() != size_t(img.width) * size_t(img.height) * 4)
        throw Error(ErrorCode::Internal, "encode: malformed image");
    const size_t n = size_t(img.width) * size_t(img.height);
    const bool alpha = o.transparent && format != ImageFormat::Jpeg;
    const int channels = alpha ? 4 : 3;
    const float gain = std::exp2(o.exposure);
    std::vector<unsigned char> bytes;
    OIIO::Filesystem::IOVecOutput proxy(bytes);
    const char* name = format == ImageFormat::Png ? "thumbnail.png"
                       : format == ImageFormat::Jpeg ? "thumbnail.jpg"
                       : format == ImageFormat::Webp ? "thumbnail.webp"
                                                     : "thumbnail.exr";
    auto out = OIIO::ImageOutput::create(name, &proxy);
    if (!out) throw Error(ErrorCode::Internal, std::string("OpenImageIO cannot write ") + name);
    OIIO::ImageSpec spec(img.width, img.height, channels, format == ImageFormat::Exr ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::UINT8);
    if (format == ImageFormat::Jpeg) spec.attribute("Compression", "jpeg:" + std::to_string(std::clamp(o.jpegQuality, 1, 100)));
    if (format == ImageFormat::Exr) spec.attribute("compression", "zip");
    if (!out->open(name, spec)) throw Error(ErrorCode::Internal, std::string("OpenImageIO cannot open ") + name);
    bool ok;
    if (format == ImageFormat::Exr) {  // linear, premultiplied alpha as EXR expects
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
        ok = out->write_image(OIIO::TypeDesc::FLOAT, px.data());
    } else {
        std::vector<uint8_t> px(n * size_t(channels));
        auto q = [](float v) { return uint8_t(std::lround(std::clamp(v, 0.f, 1.f) * 255)); };
        for (size_t i = 0; i < n; ++i) {
            float a = img.rgba[4 * i + 3];
            Vec3f c = toneMap(Vec3f{img.rgba[4 * i], img.rgba[4 * i + 1], img.rgba[4 * i + 2]} * gain, o.toneMap);
            c = {linearToSrgb(c.x), linearToSrgb(c.y), linearToSrgb(c.z)};
            if (!alpha) {  // composite over the background in display space
                Vec3f bg = {linearToSrgb(o.backgroundColor.x), linearToSrgb(o.backgroundColor.y), linearToSrgb(o.backgroundColor.z)};
                c = c * a + bg * (1 - a);
            }
            px[i * size_t(channels)] = q(c.x), px[i * size_t(channels) + 1] = q(c.y), px[i * size_t(channels) + 2] = q(c.z);
            if (alpha) px[i * 4 + 3] = q(a);
        }
        ok = out->write_image(OIIO::TypeDesc::UINT8, px.data());
    }
    ok = out->close() && ok;
    if (!ok) throw Error(ErrorCode::Internal, std::string("OpenImageIO failed to encode ") + name);
    return {bytes.begin(), bytes.end()};
}

}  // namespace vantage::render
