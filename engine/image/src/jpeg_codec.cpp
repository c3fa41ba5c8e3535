// JPEG with libjpeg-turbo: in-memory reads to 8-bit grey or RGB, and baseline writes.
// libjpeg reports errors through error_exit, which here longjmps: each function that calls
// setjmp holds only plain C data, so that the jump skips no destructor.
#include "codecs.hpp"

#include "vantage/engine/core/error.hpp"

#include <cstdio>  // jpeglib.h needs FILE
#include <jerror.h>
#include <jpeglib.h>

#include <algorithm>
#include <csetjmp>
#include <cstdlib>

namespace vantage::engine::detail {
namespace {

// A progressive JPEG may hold any number of scans, each a pass over the whole coefficient
// buffer; a few kilobytes of scans can take minutes (libjpeg-turbo's own fuzzers stop at 500).
constexpr int kMaxScans = 500;

struct JpegError {
    jpeg_error_mgr mgr;
    jmp_buf jump;
    char message[JMSG_LENGTH_MAX] = "";
    bool truncated = false;
};

void onError(j_common_ptr c) {
    auto* e = reinterpret_cast<JpegError*>(c->err);
    (*c->err->format_message)(c, e->message);
    std::longjmp(e->jump, 1);
}

/// Warnings (level -1) are corrupt data libjpeg works around, and a library never prints. A
/// file that ends early is treated as corrupt, as OpenImageIO did; other damage (extraneous
/// bytes before a marker, …) is decoded as every browser shows it.
void onMessage(j_common_ptr c, int level) {
    if (level < 0 && c->err->msg_code == JWRN_JPEG_EOF) reinterpret_cast<JpegError*>(c->err)->truncated = true;
}

void onProgress(j_common_ptr c) {
    auto* d = reinterpret_cast<j_decompress_ptr>(c);
    if (d->input_scan_number > kMaxScans) {
        auto* e = reinterpret_cast<JpegError*>(c->err);
        std::snprintf(e->message, sizeof e->message, "more than %d progressive scans", kMaxScans);
        std::longjmp(e->jump, 1);
    }
}

JpegError* installErrors(JpegError& e) {
    jpeg_std_error(&e.mgr);
    e.mgr.error_exit = onError;
    e.mgr.emit_message = onMessage;
    return &e;
}

struct JpegReader {
    jpeg_decompress_struct cinfo{};
    JpegError error;
    jpeg_progress_mgr progress{};
    bool created = false;
    JpegReader() { cinfo.err = &installErrors(error)->mgr; }
    ~JpegReader() {
        if (created) jpeg_destroy_decompress(&cinfo);
    }
    JpegReader(const JpegReader&) = delete;
    JpegReader& operator=(const JpegReader&) = delete;
};

/// Reads the header and chooses the output: grey stays grey, everything else becomes RGB, at
/// 1/2^scaleLog2 of the size.
bool readInfo(JpegReader& r, std::span<const uint8_t> bytes, int scaleLog2 = 0) {
    if (setjmp(r.error.jump)) return false;
    jpeg_create_decompress(&r.cinfo);
    r.created = true;
    r.progress.progress_monitor = onProgress;
    r.cinfo.progress = &r.progress;
    jpeg_mem_src(&r.cinfo, bytes.data(), static_cast<unsigned long>(bytes.size()));
    jpeg_read_header(&r.cinfo, TRUE);
    if (r.cinfo.num_components != 1 && r.cinfo.num_components != 3 && r.cinfo.num_components != 4)
        ERREXIT1(&r.cinfo, JERR_COMPONENT_COUNT, r.cinfo.num_components);
    r.cinfo.out_color_space = r.cinfo.jpeg_color_space == JCS_GRAYSCALE ? JCS_GRAYSCALE : JCS_RGB;
    r.cinfo.scale_num = 1, r.cinfo.scale_denom = 1u << scaleLog2;
    jpeg_calc_output_dimensions(&r.cinfo);
    return true;
}

bool readRows(JpegReader& r, JSAMPARRAY rows) {
    if (setjmp(r.error.jump)) return false;
    jpeg_start_decompress(&r.cinfo);
    while (r.cinfo.output_scanline < r.cinfo.output_height)
        jpeg_read_scanlines(&r.cinfo, rows + r.cinfo.output_scanline, r.cinfo.output_height - r.cinfo.output_scanline);
    jpeg_finish_decompress(&r.cinfo);
    return true;
}

bool isCmyk(const jpeg_decompress_struct& c) { return c.jpeg_color_space == JCS_CMYK || c.jpeg_color_space == JCS_YCCK; }

}  // namespace

std::optional<ImageHeader> readJpegHeader(std::span<const uint8_t> bytes, bool& cmyk, std::string& why) {
    JpegReader r;
    if (!readInfo(r, bytes)) {
        why = r.error.message;
        return std::nullopt;
    }
    cmyk = isCmyk(r.cinfo);
    ImageHeader h;
    h.format = ImageFileFormat::Jpeg;
    h.width = int(r.cinfo.output_width), h.height = int(r.cinfo.output_height);
    h.channels = cmyk ? 3 : r.cinfo.output_components;
    return h;
}

std::optional<Image> decodeJpeg(std::span<const uint8_t> bytes, int scaleLog2, std::string& why) {
    JpegReader r;
    if (!readInfo(r, bytes, std::clamp(scaleLog2, 0, 3))) {
        why = r.error.message;
        return std::nullopt;
    }
    if (isCmyk(r.cinfo)) {
        why = "a CMYK JPEG";  // image_codec.cpp sends these to OpenImageIO
        return std::nullopt;
    }
    Image image;
    image.width = int(r.cinfo.output_width), image.height = int(r.cinfo.output_height);
    image.channels = r.cinfo.output_components;
    const size_t stride = size_t(image.width) * size_t(image.channels);
    image.pixels.resize(stride * size_t(image.height));
    std::vector<JSAMPROW> rows(size_t(image.height));
    for (size_t y = 0; y < rows.size(); ++y) rows[y] = image.pixels.data() + y * stride;
    if (!readRows(r, rows.data()) || r.error.truncated) {
        why = r.error.truncated ? "the file is truncated" : r.error.message;
        return std::nullopt;
    }
    return image;
}

namespace {

struct JpegWriter {
    jpeg_compress_struct cinfo{};
    JpegError error;
    unsigned char* buffer = nullptr;  // jpeg_mem_dest's, malloc'ed
    unsigned long size = 0;
    bool created = false;
    JpegWriter() { cinfo.err = &installErrors(error)->mgr; }
    ~JpegWriter() {
        if (created) jpeg_destroy_compress(&cinfo);
        std::free(buffer);
    }
    JpegWriter(const JpegWriter&) = delete;
    JpegWriter& operator=(const JpegWriter&) = delete;
};

bool writeAll(JpegWriter& w, const Image& image, int quality, JSAMPARRAY rows) {
    if (setjmp(w.error.jump)) return false;
    jpeg_create_compress(&w.cinfo);
    w.created = true;
    jpeg_mem_dest(&w.cinfo, &w.buffer, &w.size);
    w.cinfo.image_width = JDIMENSION(image.width), w.cinfo.image_height = JDIMENSION(image.height);
    w.cinfo.input_components = image.channels;
    w.cinfo.in_color_space = image.channels == 1 ? JCS_GRAYSCALE : JCS_RGB;
    jpeg_set_defaults(&w.cinfo);  // 4:2:0, the integer DCT
    jpeg_set_quality(&w.cinfo, quality, TRUE);
    w.cinfo.optimize_coding = TRUE;
    jpeg_start_compress(&w.cinfo, TRUE);
    while (w.cinfo.next_scanline < w.cinfo.image_height)
        jpeg_write_scanlines(&w.cinfo, rows + w.cinfo.next_scanline, w.cinfo.image_height - w.cinfo.next_scanline);
    jpeg_finish_compress(&w.cinfo);
    return true;
}

}  // namespace
}  // namespace vantage::engine::detail

namespace vantage::engine {

std::vector<uint8_t> encodeJpeg(const Image& image, int quality) {
    if (image.width <= 0 || image.height <= 0 || (image.channels != 1 && image.channels != 3) ||
        image.pixels.size() != size_t(image.width) * size_t(image.height) * size_t(image.channels))
        throw Error(ErrorCode::Internal, "encodeJpeg: malformed image");
    detail::JpegWriter w;
    const size_t stride = size_t(image.width) * size_t(image.channels);
    std::vector<JSAMPROW> rows(size_t(image.height));
    for (size_t y = 0; y < rows.size(); ++y) rows[y] = const_cast<JSAMPROW>(image.pixels.data() + y * stride);
    if (!detail::writeAll(w, image, std::clamp(quality, 1, 100), rows.data()))
        throw Error(ErrorCode::Internal, std::string("JPEG encoding failed: ") + w.error.message);
    return {w.buffer, w.buffer + w.size};
}

}  // namespace vantage::engine
