// OpenImageIO in-memory decoding: an IOMemReader proxy, so that no file is ever opened.
#include "image_decode.hpp"

#include "vantage/engine/error.hpp"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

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
    if (starts({0, 0, 0, 0x0C, 'j', 'P'}) || starts({0xFF, 0x4F, 0xFF, 0x51})) return ".jp2";
    if (starts({'D', 'D', 'S', ' '})) return ".dds";
    if (b.size() >= 18 && (b[2] == 2 || b[2] == 10)) return ".tga";  // TGA has no magic
    return nullptr;
}

}  // namespace

Image decodeImage(std::span<const uint8_t> bytes, const std::string& name, const LoadLimits& limits,
                  ImageBudget& budget) {
    const char* ext = extensionForMagic(bytes);
    if (!ext) throw Error(ErrorCode::InvalidInput, "image '" + name + "': not a recognised image format");

    // The proxy reads only from the uploaded bytes; the file name is a format hint.
    OIIO::Filesystem::IOMemReader reader(const_cast<uint8_t*>(bytes.data()), bytes.size());
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);  // glTF alpha is straight, not premultiplied
    const std::string hint = std::string("memory") + ext;
    auto input = OIIO::ImageInput::create(hint, false, &config, &reader);
    OIIO::ImageSpec opened;
    if (input && (!input->supports("ioproxy") || !input->set_ioproxy(&reader) || !input->open(hint, opened, config)))
        input.reset();
    if (!input) {
        std::string why = OIIO::geterror();
        throw Error(ErrorCode::InvalidInput, "image '" + name + "': cannot be decoded" +
                                                 (why.empty() ? "" : ": " + why.substr(0, why.find('\n'))));
    }
    const OIIO::ImageSpec& spec = input->spec();
    if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0 || spec.depth > 1)
        throw Error(ErrorCode::InvalidInput, "image '" + name + "': invalid dimensions");
    uint64_t pixels = uint64_t(spec.width) * uint64_t(spec.height);
    if (pixels > limits.maxImagePixels)
        throw Error(ErrorCode::TooLarge, "image '" + name + "': " + std::to_string(spec.width) + " x " +
                                             std::to_string(spec.height) + " pixels exceed the limit of " +
                                             std::to_string(limits.maxImagePixels));
    if (budget.usedPixels + pixels > limits.maxTotalImagePixels)
        throw Error(ErrorCode::TooLarge, "image '" + name + "': the textures together exceed the limit of " +
                                             std::to_string(limits.maxTotalImagePixels) + " pixels");

    Image image;
    image.name = name;
    image.width = spec.width;
    image.height = spec.height;
    image.channels = std::min(spec.nchannels, 4);
    image.pixels.resize(size_t(pixels) * size_t(image.channels));
    // The reader's own message is not asked for: ImageInput::geterror leaks its string in
    // OpenImageIO 2.4 (found by the glTF fuzzer under LeakSanitizer).
    if (!input->read_image(0, 0, 0, image.channels, OIIO::TypeDesc::UINT8, image.pixels.data()))
        throw Error(ErrorCode::InvalidInput, "image '" + name + "': the pixel data is corrupt or truncated");
    budget.usedPixels += pixels;
    return image;
}

}  // namespace vantage::engine
