// Which decoder reads an image: PNG and JPEG here, the rest through the OpenImageIO module.
#include "codecs.hpp"

#include "vantage/engine/image/oiio_module.hpp"

#include <algorithm>
#include <cstring>
#include <initializer_list>

namespace vantage::engine {

ImageFileFormat imageFileFormatOf(std::span<const uint8_t> b) {
    auto starts = [&](std::initializer_list<uint8_t> magic) {
        return b.size() >= magic.size() && std::equal(magic.begin(), magic.end(), b.begin());
    };
    if (starts({0x89, 'P', 'N', 'G'})) return ImageFileFormat::Png;
    if (starts({0xFF, 0xD8, 0xFF})) return ImageFileFormat::Jpeg;
    if (b.size() >= 12 && std::memcmp(b.data(), "RIFF", 4) == 0 && std::memcmp(b.data() + 8, "WEBP", 4) == 0)
        return ImageFileFormat::Webp;
    if (starts({'B', 'M'})) return ImageFileFormat::Bmp;
    if (starts({'G', 'I', 'F', '8'})) return ImageFileFormat::Gif;
    if (starts({0x76, 0x2F, 0x31, 0x01})) return ImageFileFormat::Exr;
    if (starts({'#', '?'})) return ImageFileFormat::Hdr;
    if (starts({'I', 'I', 42, 0}) || starts({'M', 'M', 0, 42})) return ImageFileFormat::Tiff;
    if (b.size() >= 12 && std::memcmp(b.data() + 4, "ftyp", 4) == 0) return ImageFileFormat::Heif;
    if (starts({'D', 'D', 'S', ' '})) return ImageFileFormat::Dds;
    if (b.size() >= 18 && (b[2] == 2 || b[2] == 10)) return ImageFileFormat::Tga;  // TGA has no magic
    return ImageFileFormat::Unknown;
}

const char* imageFileExtension(ImageFileFormat f) {
    switch (f) {
        case ImageFileFormat::Png: return ".png";
        case ImageFileFormat::Jpeg: return ".jpg";
        case ImageFileFormat::Webp: return ".webp";
        case ImageFileFormat::Bmp: return ".bmp";
        case ImageFileFormat::Gif: return ".gif";
        case ImageFileFormat::Exr: return ".exr";
        case ImageFileFormat::Hdr: return ".hdr";
        case ImageFileFormat::Tiff: return ".tif";
        case ImageFileFormat::Heif: return ".heic";
        case ImageFileFormat::Dds: return ".dds";
        case ImageFileFormat::Tga: return ".tga";
        case ImageFileFormat::Unknown: break;
    }
    return nullptr;
}

namespace {

std::string cannotDecode(const std::string& why) { return "cannot be decoded" + (why.empty() ? "" : ": " + why); }

bool validSize(const ImageHeader& h, std::string& problem) {
    if (h.width > 0 && h.height > 0 && h.channels > 0) return true;
    problem = "invalid dimensions";
    return false;
}

}  // namespace

std::optional<ImageHeader> readImageHeader(std::span<const uint8_t> bytes, std::string& problem) {
    const ImageFileFormat format = imageFileFormatOf(bytes);
    std::string why;
    std::optional<ImageHeader> h;
    bool cmyk = false;
    switch (format) {
        case ImageFileFormat::Unknown: problem = "not a recognised image format"; return std::nullopt;
        case ImageFileFormat::Png: h = detail::readPngHeader(bytes, why); break;
        case ImageFileFormat::Jpeg:
            h = detail::readJpegHeader(bytes, cmyk, why);
            if (h && cmyk) h = oiio::readHeader(bytes, format, why);
            break;
        default: h = oiio::readHeader(bytes, format, why); break;
    }
    if (!h) {
        problem = cannotDecode(why);
        return std::nullopt;
    }
    h->channels = std::min(h->channels, 4);
    if (!validSize(*h, problem)) return std::nullopt;
    return h;
}

std::optional<Image> decodeImage(std::span<const uint8_t> bytes, std::string& problem, int reduction) {
    const ImageFileFormat format = imageFileFormatOf(bytes);
    reduction = std::clamp(reduction, 0, 3);
    std::string why;
    std::optional<Image> image;
    if (format == ImageFileFormat::Png) {
        image = detail::decodePng(bytes, why);
    } else if (format == ImageFileFormat::Jpeg) {
        bool cmyk = false;
        auto h = detail::readJpegHeader(bytes, cmyk, why);
        if (h && !cmyk) {
            image = detail::decodeJpeg(bytes, reduction, why);
            reduction = 0;  // done in the DCT
        } else if (h) {
            image = oiio::decode(bytes, *h, why);
        }
    } else {
        auto h = readImageHeader(bytes, problem);
        if (!h) return std::nullopt;
        image = oiio::decode(bytes, *h, why);
    }
    if (!image) {
        problem = "the pixel data is corrupt or truncated" + (why.empty() ? "" : " (" + why + ")");
        return std::nullopt;
    }
    if (reduction > 0) image = reduceImage(*image, reduction);
    return image;
}

Image reduceImage(const Image& in, int reduction) {
    const int f = 1 << std::clamp(reduction, 0, 3);
    if (f == 1) return in;
    Image out;
    out.name = in.name, out.mimeType = in.mimeType;
    out.width = (in.width + f - 1) / f, out.height = (in.height + f - 1) / f, out.channels = in.channels;
    out.pixels.resize(size_t(out.width) * size_t(out.height) * size_t(out.channels));
    const size_t nc = size_t(in.channels);
    std::vector<uint32_t> sums(size_t(out.width) * nc);
    for (int oy = 0; oy < out.height; ++oy) {
        std::fill(sums.begin(), sums.end(), 0u);
        const int y1 = std::min(in.height, (oy + 1) * f), rows = y1 - oy * f;
        for (int y = oy * f; y < y1; ++y) {
            const uint8_t* row = in.pixels.data() + size_t(y) * size_t(in.width) * nc;
            for (int x = 0; x < in.width; ++x)
                for (size_t c = 0; c < nc; ++c) sums[size_t(x / f) * nc + c] += row[size_t(x) * nc + c];
        }
        uint8_t* dst = out.pixels.data() + size_t(oy) * size_t(out.width) * nc;
        for (int ox = 0; ox < out.width; ++ox) {
            const uint32_t n = uint32_t(rows * (std::min(in.width, (ox + 1) * f) - ox * f));
            for (size_t c = 0; c < nc; ++c) dst[size_t(ox) * nc + c] = uint8_t((sums[size_t(ox) * nc + c] + n / 2) / n);
        }
    }
    return out;
}

int reductionFor(int width, int height, int targetSize) {
    if (targetSize <= 0) return 0;
    const int larger = std::max(width, height);
    int r = 0;
    while (r < 3 && (larger >> (r + 1)) >= targetSize) ++r;
    return r;
}

}  // namespace vantage::engine
