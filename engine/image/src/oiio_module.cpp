// Opening libvantage_oiio.so on first need, and the calls through its C interface. The module
// is the process's one OpenImageIO: loading it costs ~0.4 s of dynamic linking (OpenImageIO
// brings ~250 shared libraries), which only a process that meets an exotic format pays.
#include "vantage/engine/image/oiio_module.hpp"

#include "oiio_abi.h"
#include "vantage/engine/core/error.hpp"

#include <dlfcn.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <filesystem>
#include <mutex>

namespace vantage::engine::oiio {
namespace {

constexpr const char* kModuleName = "libvantage_oiio.so";

/// The directory of the running executable, or empty.
std::filesystem::path executableDir() {
    std::error_code ec;
    auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
    return ec ? std::filesystem::path() : exe.parent_path();
}

/// Where the module may be: next to the executable (build/, the image's /opt/vantage/), an
/// installed lib/vantage/ beside its bin/, and the build tree this code was compiled in (the
/// test and bench executables live in its subfolders).
std::vector<std::filesystem::path> candidates() {
    std::vector<std::filesystem::path> out;
    if (auto dir = executableDir(); !dir.empty()) {
        out.push_back(dir / kModuleName);
        out.push_back(dir.parent_path() / "lib" / "vantage" / kModuleName);
    }
#ifdef VANTAGE_OIIO_BUILD_DIR
    out.push_back(std::filesystem::path(VANTAGE_OIIO_BUILD_DIR) / kModuleName);
#endif
    return out;
}

struct Module {
    const VantageOiioApi* api = nullptr;
    std::string problem;
};

Module open() {
    Module m;
    std::string tried;
    for (const auto& path : candidates()) {
        std::error_code ec;
        if (!std::filesystem::exists(path, ec)) {
            tried += (tried.empty() ? "" : ", ") + path.string();
            continue;
        }
        // RTLD_LOCAL: OpenImageIO's symbols (and those of the libraries it brings) stay its own.
        void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
        if (!handle) {
            const char* why = dlerror();
            m.problem = kModuleName + std::string(" cannot be loaded: ") + (why ? why : path.string());
            return m;
        }
        auto entry = reinterpret_cast<VantageOiioEntry>(dlsym(handle, VANTAGE_OIIO_ENTRY));
        const VantageOiioApi* api = entry ? entry() : nullptr;
        if (!api || api->abiVersion != VANTAGE_OIIO_ABI_VERSION) {
            m.problem = path.string() + " is not this build's module (ABI version)";
            return m;  // the handle stays open: closing a half-used library gains nothing
        }
        m.api = api;
        return m;
    }
    m.problem = std::string(kModuleName) + " was not found (looked at " + tried + ")";
    return m;
}

std::atomic<bool>& loadedFlag() {
    static std::atomic<bool> flag{false};
    return flag;
}

/// The process's one module: dlopen's handle is process-wide, so the state that records it is too.
const Module& module() {
    static std::once_flag once;
    static Module m;
    std::call_once(once, [] {
        m = open();
        loadedFlag().store(m.api != nullptr, std::memory_order_release);
    });
    return m;
}

const VantageOiioApi* api(std::string& problem) {
    const Module& m = module();
    if (!m.api) problem = m.problem;
    return m.api;
}

using ErrorText = std::array<char, 512>;

void appendTo(void* sink, const uint8_t* data, size_t size) {
    auto* out = static_cast<std::vector<uint8_t>*>(sink);
    out->insert(out->end(), data, data + size);
}

std::vector<uint8_t> encodeWith(const void* pixels, bool isFloat, int width, int height, int channels, ImageFileFormat format,
                                const std::string& compression) {
    std::string problem;
    const VantageOiioApi* a = api(problem);
    const char* ext = imageFileExtension(format);
    if (!a) throw Error(ErrorCode::Unsupported, std::string(ext ? ext + 1 : "this") + " images cannot be written: " + problem);
    std::vector<uint8_t> out;
    ErrorText error{};
    if (!a->encode(pixels, isFloat ? 1 : 0, width, height, channels, ext, compression.c_str(), &out, appendTo, error.data(),
                   error.size()))
        throw Error(ErrorCode::Internal, error.data());
    return out;
}

}  // namespace

bool moduleLoaded() { return loadedFlag().load(std::memory_order_acquire); }

std::string moduleProblem() {
    std::string problem;
    api(problem);
    return problem;
}

std::optional<ImageHeader> readHeader(std::span<const uint8_t> bytes, ImageFileFormat format, std::string& problem) {
    const VantageOiioApi* a = api(problem);
    const char* ext = imageFileExtension(format);
    if (!a || !ext) return std::nullopt;
    ImageHeader h;
    h.format = format;
    ErrorText error{};
    if (!a->readHeader(bytes.data(), bytes.size(), ext, &h.width, &h.height, &h.channels, error.data(), error.size())) {
        problem = error.data();
        return std::nullopt;
    }
    return h;
}

std::optional<Image> decode(std::span<const uint8_t> bytes, const ImageHeader& h, std::string& problem) {
    const VantageOiioApi* a = api(problem);
    const char* ext = imageFileExtension(h.format);
    if (!a || !ext) return std::nullopt;
    Image image;
    image.width = h.width, image.height = h.height, image.channels = std::min(h.channels, 4);
    image.pixels.resize(size_t(image.width) * size_t(image.height) * size_t(image.channels));
    ErrorText error{};
    if (!a->decode8(bytes.data(), bytes.size(), ext, image.channels, image.pixels.data(), error.data(), error.size())) {
        problem = error.data();
        return std::nullopt;
    }
    return image;
}

std::vector<uint8_t> encode(std::span<const uint8_t> pixels, int width, int height, int channels, ImageFileFormat format,
                            const std::string& compression) {
    VANTAGE_CHECK(pixels.size() == size_t(width) * size_t(height) * size_t(channels));
    return encodeWith(pixels.data(), false, width, height, channels, format, compression);
}

std::vector<uint8_t> encode(std::span<const float> pixels, int width, int height, int channels, ImageFileFormat format,
                            const std::string& compression) {
    VANTAGE_CHECK(pixels.size() == size_t(width) * size_t(height) * size_t(channels));
    return encodeWith(pixels.data(), true, width, height, channels, format, compression);
}

FloatPixels readFile(const std::string& path, uint64_t maxPixels) {
    std::string problem;
    const VantageOiioApi* a = api(problem);
    if (!a) throw Error(ErrorCode::Unsupported, "'" + path + "' cannot be read: " + problem);
    FloatPixels p;
    ErrorText error{};
    if (!a->readFileHeader(path.c_str(), &p.width, &p.height, &p.channels, error.data(), error.size()))
        throw Error(ErrorCode::InvalidInput, "cannot read '" + path + "': " + error.data());
    if (p.width <= 0 || p.height <= 0 || p.channels <= 0 || uint64_t(p.width) * uint64_t(p.height) > maxPixels)
        throw Error(ErrorCode::InvalidInput, "'" + path + "' has an unusable size");
    p.channels = std::min(p.channels, 4);
    p.data.resize(size_t(p.width) * size_t(p.height) * size_t(p.channels));
    if (!a->readFileFloat(path.c_str(), p.channels, p.data.data(), error.data(), error.size()))
        throw Error(ErrorCode::InvalidInput, "cannot decode '" + path + "': " + error.data());
    return p;
}

}  // namespace vantage::engine::oiio
