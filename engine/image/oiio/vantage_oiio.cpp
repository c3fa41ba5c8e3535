// libvantage_oiio.so: every use of OpenImageIO, behind the C interface of oiio_abi.h. Opened by
// engine/image/src/oiio_module.cpp on first need; nothing here is linked into the executable.
// In-memory reads go through IOMemReader and writes through IOVecOutput: no file is opened but
// an environment map's.
#include "oiio_abi.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

namespace {

int fail(char* error, size_t errorSize, const std::string& message) {
    if (error && errorSize) {
        size_t n = std::min(message.size(), errorSize - 1);
        std::memcpy(error, message.data(), n);
        error[n] = 0;
    }
    return 0;
}

/// OpenImageIO's first error line, or empty. ImageInput::geterror is not asked: it leaks its
/// string in OpenImageIO 2.4 (found by the glTF fuzzer under LeakSanitizer).
std::string globalError() {
    std::string why = OIIO::geterror();
    return why.substr(0, why.find('\n'));
}

/// An open reader over in-memory bytes; the proxy must outlive it.
struct MemoryReader {
    std::unique_ptr<OIIO::Filesystem::IOMemReader> proxy;
    std::unique_ptr<OIIO::ImageInput> input;
    OIIO::ImageSpec spec;
};

bool open(const uint8_t* bytes, size_t size, const char* extension, MemoryReader& r, std::string& why) {
    r.proxy = std::make_unique<OIIO::Filesystem::IOMemReader>(const_cast<uint8_t*>(bytes), size);
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);  // glTF alpha is straight, not premultiplied
    const std::string hint = std::string("memory") + extension;
    r.input = OIIO::ImageInput::create(hint, false, &config, r.proxy.get());
    if (r.input && (!r.input->supports("ioproxy") || !r.input->set_ioproxy(r.proxy.get()) ||
                    !r.input->open(hint, r.spec, config)))
        r.input.reset();
    if (!r.input) {
        why = globalError();
        return false;
    }
    if (r.spec.width <= 0 || r.spec.height <= 0 || r.spec.nchannels <= 0 || r.spec.depth > 1) {
        why = "invalid dimensions";
        return false;
    }
    return true;
}

int readHeader(const uint8_t* bytes, size_t size, const char* extension, int* width, int* height, int* channels,
               char* error, size_t errorSize) try {
    MemoryReader r;
    std::string why;
    if (!open(bytes, size, extension, r, why)) return fail(error, errorSize, why);
    *width = r.spec.width, *height = r.spec.height, *channels = r.spec.nchannels;
    return 1;
} catch (const std::exception& e) {
    return fail(error, errorSize, e.what());
}

int decode8(const uint8_t* bytes, size_t size, const char* extension, int channels, uint8_t* out, char* error,
            size_t errorSize) try {
    MemoryReader r;
    std::string why;
    if (!open(bytes, size, extension, r, why)) return fail(error, errorSize, why);
    if (channels < 1 || channels > r.spec.nchannels) return fail(error, errorSize, "bad channel count");
    if (!r.input->read_image(0, 0, 0, channels, OIIO::TypeDesc::UINT8, out))
        return fail(error, errorSize, "the pixel data is corrupt or truncated");
    return 1;
} catch (const std::exception& e) {
    return fail(error, errorSize, e.what());
}

int readFileHeader(const char* path, int* width, int* height, int* channels, char* error, size_t errorSize) try {
    auto in = OIIO::ImageInput::open(path);
    if (!in) return fail(error, errorSize, globalError());
    const OIIO::ImageSpec& spec = in->spec();
    *width = spec.width, *height = spec.height, *channels = spec.nchannels;
    return 1;
} catch (const std::exception& e) {
    return fail(error, errorSize, e.what());
}

int readFileFloat(const char* path, int channels, float* out, char* error, size_t errorSize) try {
    auto in = OIIO::ImageInput::open(path);
    if (!in) return fail(error, errorSize, globalError());
    if (channels < 1 || channels > in->spec().nchannels) return fail(error, errorSize, "bad channel count");
    if (!in->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, out))
        return fail(error, errorSize, "the pixel data is corrupt or truncated");
    return 1;
} catch (const std::exception& e) {
    return fail(error, errorSize, e.what());
}

int encode(const void* pixels, int isFloat, int width, int height, int channels, const char* extension,
           const char* compression, void* sink, void (*append)(void*, const uint8_t*, size_t), char* error,
           size_t errorSize) try {
    std::vector<unsigned char> bytes;
    OIIO::Filesystem::IOVecOutput proxy(bytes);
    const std::string name = std::string("image") + extension;
    auto out = OIIO::ImageOutput::create(name, &proxy);
    if (!out) return fail(error, errorSize, "OpenImageIO cannot write " + name);
    const bool exr = std::strcmp(extension, ".exr") == 0;
    OIIO::ImageSpec spec(width, height, channels, exr ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::UINT8);
    if (compression && *compression) spec.attribute("compression", compression);
    // 8-bit pixels come with straight alpha (PNG's and WebP's own); OpenImageIO would otherwise
    // take them for premultiplied and divide by alpha again. Float pixels are premultiplied (EXR).
    if (!isFloat) spec.attribute("oiio:UnassociatedAlpha", 1);
    if (!out->open(name, spec)) return fail(error, errorSize, "OpenImageIO cannot open " + name);
    bool ok = out->write_image(isFloat ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8, pixels);
    ok = out->close() && ok;
    if (!ok) return fail(error, errorSize, "OpenImageIO failed to encode " + name);
    append(sink, bytes.data(), bytes.size());
    return 1;
} catch (const std::exception& e) {
    return fail(error, errorSize, e.what());
}

const VantageOiioApi kApi = {VANTAGE_OIIO_ABI_VERSION, readHeader, decode8, readFileHeader, readFileFloat, encode};

}  // namespace

extern "C" __attribute__((visibility("default"))) const VantageOiioApi* vantage_oiio_api(void) { return &kApi; }
