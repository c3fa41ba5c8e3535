// PNG with libpng: in-memory reads to 8 bits per channel and writes with fixed settings.
// libpng reports errors by longjmp: each function that calls setjmp holds only plain C data, so
// that the jump skips no destructor (the buffers it fills are allocated by its caller).
#include "codecs.hpp"

#include "vantage/engine/core/error.hpp"

#include <png.h>

#include <csetjmp>
#include <cstdio>
#include <cstring>

namespace vantage::engine::detail {
namespace {

/// What the callbacks share: the input and how far it is read, and libpng's last error.
struct PngIo {
    const uint8_t* bytes = nullptr;
    size_t size = 0, offset = 0;
    std::vector<uint8_t>* out = nullptr;  // writing
    char error[200] = "";
};

void onError(png_structp png, png_const_charp message) {
    auto* io = static_cast<PngIo*>(png_get_error_ptr(png));
    std::snprintf(io->error, sizeof io->error, "%s", message);
    png_longjmp(png, 1);
}

void onWarning(png_structp, png_const_charp) {}  // a library never prints

void readFromMemory(png_structp png, png_bytep out, size_t n) {
    auto* io = static_cast<PngIo*>(png_get_io_ptr(png));
    if (n > io->size - io->offset) png_error(png, "the file is truncated");
    std::memcpy(out, io->bytes + io->offset, n);
    io->offset += n;
}

void writeToMemory(png_structp png, png_bytep data, size_t n) {
    auto* io = static_cast<PngIo*>(png_get_io_ptr(png));
    io->out->insert(io->out->end(), data, data + n);
}

void flushNothing(png_structp) {}

/// A read struct and its info, destroyed at scope exit.
struct PngReader {
    PngIo io;
    png_structp png = nullptr;
    png_infop info = nullptr;

    explicit PngReader(std::span<const uint8_t> bytes) {
        io.bytes = bytes.data(), io.size = bytes.size();
        png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &io, onError, onWarning);
        if (png) info = png_create_info_struct(png);
        if (info) png_set_read_fn(png, &io, readFromMemory);
    }
    ~PngReader() { png_destroy_read_struct(&png, info ? &info : nullptr, nullptr); }
    PngReader(const PngReader&) = delete;
    PngReader& operator=(const PngReader&) = delete;
};

/// Reads up to the pixels and asks for OpenImageIO's conversions: palettes and low bit depths
/// expanded, tRNS as an alpha channel, 16 bits rounded to 8, no gamma applied, interlacing
/// undone. False with r.io.error set on a corrupt header.
bool readInfo(PngReader& r, int& width, int& height, int& channels) {
    if (setjmp(png_jmpbuf(r.png))) return false;
    png_read_info(r.png, r.info);
    png_set_expand(r.png);
    png_set_scale_16(r.png);
    png_set_interlace_handling(r.png);
    png_read_update_info(r.png, r.info);
    width = int(png_get_image_width(r.png, r.info));
    height = int(png_get_image_height(r.png, r.info));
    channels = png_get_channels(r.png, r.info);
    if (png_get_rowbytes(r.png, r.info) != size_t(width) * size_t(channels)) png_error(r.png, "unexpected row size");
    return true;
}

bool readRows(PngReader& r, png_bytepp rows) {
    if (setjmp(png_jmpbuf(r.png))) return false;
    png_read_image(r.png, rows);
    png_read_end(r.png, nullptr);
    return true;
}

bool writeAll(png_structp png, png_infop info, const Image& image, png_bytepp rows) {
    if (setjmp(png_jmpbuf(png))) return false;
    static const int kColorType[] = {PNG_COLOR_TYPE_GRAY, PNG_COLOR_TYPE_GRAY_ALPHA, PNG_COLOR_TYPE_RGB,
                                     PNG_COLOR_TYPE_RGB_ALPHA};
    png_set_IHDR(png, info, png_uint_32(image.width), png_uint_32(image.height), 8, kColorType[image.channels - 1],
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_set_sRGB(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
    // zlib level 6 with libpng's adaptive filters: within a few per cent of level 9's size on
    // rendered thumbnails at a third of its time.
    png_set_compression_level(png, 6);
    png_write_info(png, info);
    png_write_image(png, rows);
    png_write_end(png, info);
    return true;
}

}  // namespace

std::optional<ImageHeader> readPngHeader(std::span<const uint8_t> bytes, std::string& why) {
    PngReader r(bytes);
    if (!r.info) {
        why = "out of memory";
        return std::nullopt;
    }
    ImageHeader h;
    h.format = ImageFileFormat::Png;
    if (!readInfo(r, h.width, h.height, h.channels)) {
        why = r.io.error;
        return std::nullopt;
    }
    return h;
}

std::optional<Image> decodePng(std::span<const uint8_t> bytes, std::string& why) {
    PngReader r(bytes);
    Image image;
    if (!r.info || !readInfo(r, image.width, image.height, image.channels)) {
        why = r.info ? r.io.error : "out of memory";
        return std::nullopt;
    }
    const size_t stride = size_t(image.width) * size_t(image.channels);
    image.pixels.resize(stride * size_t(image.height));
    std::vector<png_bytep> rows(size_t(image.height));
    for (size_t y = 0; y < rows.size(); ++y) rows[y] = image.pixels.data() + y * stride;
    if (!readRows(r, rows.data())) {
        why = r.io.error;
        return std::nullopt;
    }
    return image;
}

}  // namespace vantage::engine::detail

namespace vantage::engine {

std::vector<uint8_t> encodePng(const Image& image) {
    if (image.width <= 0 || image.height <= 0 || image.channels < 1 || image.channels > 4 ||
        image.pixels.size() != size_t(image.width) * size_t(image.height) * size_t(image.channels))
        throw Error(ErrorCode::Internal, "encodePng: malformed image");
    std::vector<uint8_t> out;
    detail::PngIo io;
    io.out = &out;
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &io, detail::onError, detail::onWarning);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    const size_t stride = size_t(image.width) * size_t(image.channels);
    std::vector<png_bytep> rows(size_t(image.height));
    for (size_t y = 0; y < rows.size(); ++y) rows[y] = const_cast<png_bytep>(image.pixels.data() + y * stride);
    bool ok = false;
    if (info) {
        png_set_write_fn(png, &io, detail::writeToMemory, detail::flushNothing);
        ok = detail::writeAll(png, info, image, rows.data());
    }
    png_destroy_write_struct(&png, info ? &info : nullptr);
    if (!ok) throw Error(ErrorCode::Internal, std::string("PNG encoding failed: ") + (info ? io.error : "out of memory"));
    return out;
}

}  // namespace vantage::engine
