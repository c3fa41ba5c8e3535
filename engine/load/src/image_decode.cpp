// OpenImageIO in-memory decoding: an IOMemReader proxy, so that no file is ever opened.
#include "image_decode.hpp"

#include "vantage/engine/core/error.hpp"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstring>

namespace vantage::engine {
namespace {

/// OpenImageIO picks its reader by the name's extension; images arrive with any name (or none),
/// so the format is recognised by its magic bytes and a matching extension is supplied.
const char* extensionForMagic(std::span<const uint8_t> b) {
    auto starts = [&](std::initializer_list<uint8_t> magic) {
        return b.size() >= magic.size() && std::equal(magic.begin(), magic.end(), b.begin());
    };
    if (starts({0x89, 'P', 'N', 'G'})) return ".png";
    if (starts({0xFF, 0xD8, 0xFF})) return ".jpg";
    if (b.size() >= 12 && std::memcmp(b.data(), "RIFF", 4) == 0 && std::memcmp(b.data() + 8, "WEBP", 4) == 0)
        return ".webp";
    if (starts({'B', 'M'})) return ".bmp";
    if (starts({'G', 'I', 'F', '8'})) return ".gif";
    if (starts({0x76, 0x2F, 0x31, 0x01})) return ".exr";
    if (starts({'#', '?'})) return ".hdr";
    if (starts({'I', 'I', 42, 0}) || starts({'M', 'M', 0, 42})) return ".tif";
    if (b.size() >= 12 && std::memcmp(b.data() + 4, "ftyp", 4) == 0) return ".heic";
    if (starts({'D', 'D', 'S', ' '})) return ".dds";
    if (b.size() >= 18 && (b[2] == 2 || b[2] == 10)) return ".tga";  // TGA has no magic
    return nullptr;
}

/// An open reader over the bytes; the proxy must outlive it.
struct Reader {
    std::unique_ptr<OIIO::Filesystem::IOMemReader> proxy;
    std::unique_ptr<OIIO::ImageInput> input;
    OIIO::ImageSpec spec;
};

/// Opens the image (header only). Empty `problem` on success.
Reader open(const ImageSource& src, std::string& problem) {
    Reader r;
    const char* ext = extensionForMagic(src.bytes);
    if (!ext) {
        problem = "image '" + src.name + "': not a recognised image format";
        return r;
    }
    r.proxy = std::make_unique<OIIO::Filesystem::IOMemReader>(const_cast<uint8_t*>(src.bytes.data()), src.bytes.size());
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);  // glTF alpha is straight, not premultiplied
    const std::string hint = std::string("memory") + ext;
    r.input = OIIO::ImageInput::create(hint, false, &config, r.proxy.get());
    if (r.input && (!r.input->supports("ioproxy") || !r.input->set_ioproxy(r.proxy.get()) ||
                    !r.input->open(hint, r.spec, config)))
        r.input.reset();
    if (!r.input) {
        std::string why = OIIO::geterror();
        problem = "image '" + src.name + "': cannot be decoded" + (why.empty() ? "" : ": " + why.substr(0, why.find('\n')));
    } else if (r.spec.width <= 0 || r.spec.height <= 0 || r.spec.nchannels <= 0 || r.spec.depth > 1) {
        problem = "image '" + src.name + "': invalid dimensions";
        r.input.reset();
    }
    return r;
}

std::optional<Image> decode(const ImageSource& src, std::string& problem) {
    Reader r = open(src, problem);
    if (!r.input) return std::nullopt;
    Image image;
    image.name = src.name;
    image.width = r.spec.width;
    image.height = r.spec.height;
    image.channels = std::min(r.spec.nchannels, 4);
    image.pixels.resize(size_t(image.width) * size_t(image.height) * size_t(image.channels));
    // The reader's own message is not asked for: ImageInput::geterror leaks its string in
    // OpenImageIO 2.4 (found by the glTF fuzzer under LeakSanitizer).
    if (!r.input->read_image(0, 0, 0, image.channels, OIIO::TypeDesc::UINT8, image.pixels.data())) {
        problem = "image '" + src.name + "': the pixel data is corrupt or truncated";
        return std::nullopt;
    }
    return image;
}

}  // namespace

std::vector<DecodedImage> decodeImages(const std::vector<ImageSource>& sources, const LoadLimits& limits) {
    std::vector<DecodedImage> out(sources.size());
    std::vector<char> decodable(sources.size(), 0);
    uint64_t total = 0;
    for (size_t i = 0; i < sources.size(); ++i) {
        Reader r = open(sources[i], out[i].problem);
        if (!r.input) continue;
        uint64_t pixels = uint64_t(r.spec.width) * uint64_t(r.spec.height);
        if (pixels > limits.maxImagePixels)
            throw Error(ErrorCode::TooLarge, "image '" + sources[i].name + "': " + std::to_string(r.spec.width) + " x " +
                                                 std::to_string(r.spec.height) + " pixels exceed the limit of " +
                                                 std::to_string(limits.maxImagePixels));
        total += pixels;
        if (total > limits.maxTotalImagePixels)
            throw Error(ErrorCode::TooLarge, "image '" + sources[i].name + "': the textures together exceed the limit of " +
                                                 std::to_string(limits.maxTotalImagePixels) + " pixels");
        decodable[i] = 1;
    }
    tbb::parallel_for(size_t(0), sources.size(), [&](size_t i) {
        if (decodable[i]) out[i].image = decode(sources[i], out[i].problem);
    });
    return out;
}

}  // namespace vantage::engine
