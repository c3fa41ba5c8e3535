// A leak in lib3mf 1.8.1's zip reading (its COpcPackageReader over Debian's libzip 1.7.3),
// mended where lib3mf calls libzip, because neither library can be patched here: 160 bytes per
// zip entry per read, unbounded in a long-lived server (measured: 528 B per read of a
// three-entry 3MF, 1,057 B for six, steady over 1,000 reads). lib3mf's source callback does not
// list ZIP_SOURCE_FREE among its commands. libzip gives each opened entry a window source whose
// commands are its lower source's (masked), so the window never hears ZIP_SOURCE_FREE and its
// context (`struct window`, 160 B) is never freed.
//
// zip_source_function_create below interposes libzip's: the executable's definition comes
// first in the dynamic symbol lookup, so lib3mf's call reaches it (and libzip's own internal
// calls too, which is harmless). It forwards to libzip's (dlsym RTLD_NEXT) with lib3mf's
// callback wrapped: the wrapper lists ZIP_SOURCE_FREE and answers it, freeing only itself
// unless the wrapped callback lists ZIP_SOURCE_FREE too (then that callback gets it as before).
// Every other command goes to the wrapped callback unchanged. A library (a vendored or patched
// lib3mf) would be the right fix; Debian 12 has none, and the child process per 3MF read that
// would contain the leak costs a fork and a scene's serialisation per upload.
//
// A second leak, on lib3mf's error path (found by fuzz_3mf: 104 B per malformed 3MF): when
// zip_open_from_source fails, libzip leaves the source with its caller (libzip's manual: "the
// source is not freed"); lib3mf tries a second open of the same source with other flags and,
// when that fails too, throws without zip_source_free. So while a Lib3mfZipSources guard lives
// on a thread, the sources lib3mf creates there (its callback's code lies in lib3mf's shared
// object) are recorded, zip_open_from_source (interposed too) strikes off the ones an archive
// took, and the guard's destructor frees the rest once lib3mf has returned. Sources that other
// callers create (libzip's own zip_open frees its file source after a failed open) are never
// recorded, so nothing is freed twice. The guard is active only with lib3mf 1.8 (whose source was
// read for this) and when libzip is not built into lib3mf's own object.
// threemf_loader.cpp reads through a Lib3mfZipSources guard, which keeps this object linked.
#include "libzip_source_fix.hpp"

#include <zip.h>

#include <dlfcn.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>

namespace {

template <class F>
F libzip(const char* name) {
    static_assert(sizeof(F) == sizeof(void*));
    void* f = dlsym(RTLD_NEXT, name);
    if (!f) std::abort();  // libzip without the function it is linked against: nothing safe to do
    return reinterpret_cast<F>(f);
}

using FunctionCreate = zip_source_t* (*)(zip_source_callback, void*, zip_error_t*);
using OpenFromSource = zip_t* (*)(zip_source_t*, int, zip_error_t*);

/// The load address of the shared object holding `code`, or null.
const void* objectBase(const void* code) {
    Dl_info info{};
    return code && dladdr(code, &info) ? info.dli_fbase : nullptr;
}

/// Whether a source callback is lib3mf's: its code lies in the object that defines lib3mf_release.
/// Never when libzip itself lives in that object (a lib3mf built with its own libzip): then
/// libzip's own sources would look like lib3mf's, and the guard would free what libzip frees.
bool isLib3mfCallback(zip_source_callback callback) {
    static const void* const lib3mf = [] {
        const void* base = objectBase(dlsym(RTLD_DEFAULT, "lib3mf_release"));
        const void* zip = objectBase(dlsym(RTLD_NEXT, "zip_source_function_create"));
        return base && base != zip ? base : nullptr;
    }();
    return lib3mf && objectBase(reinterpret_cast<const void*>(callback)) == lib3mf;
}

/// What the wrapper keeps of one function source: the callback it wraps.
struct Wrapped {
    zip_source_callback callback;
    void* userData;
    bool callbackFrees = false;  // the callback lists ZIP_SOURCE_FREE itself: it gets it too
};

zip_int64_t wrappedCallback(void* userData, void* data, zip_uint64_t length, zip_source_cmd_t command) {
    auto* w = static_cast<Wrapped*>(userData);
    if (command == ZIP_SOURCE_FREE) {
        const zip_int64_t r = w->callbackFrees ? w->callback(w->userData, data, length, command) : 0;
        delete w;
        return r;
    }
    zip_int64_t r = w->callback(w->userData, data, length, command);
    if (command == ZIP_SOURCE_SUPPORTS && r >= 0) {
        const zip_int64_t freeBit = zip_source_make_command_bitmap(ZIP_SOURCE_FREE, -1);
        w->callbackFrees = (r & freeBit) != 0;
        r |= freeBit;
    }
    return r;
}

/// Whether this lib3mf is the one whose error path was read (1.8, Debian 12's 1.8.1): a later one
/// that frees its source itself would have it freed twice, so the guard stays inactive there (a
/// leak is the lesser harm).
bool lib3mfDropsFailedSources() {
    static const bool dropped = [] {
        using Version = int32_t (*)(uint32_t*, uint32_t*, uint32_t*);
        void* f = dlsym(RTLD_DEFAULT, "lib3mf_getinterfaceversion");
        uint32_t major = 0, minor = 0, micro = 0;
        return f && reinterpret_cast<Version>(f)(&major, &minor, &micro) == 0 && major == 1 && minor == 8;
    }();
    return dropped;
}

/// The guard alive on this thread, if any.
thread_local vantage::engine::Lib3mfZipSources* activeGuard = nullptr;

}  // namespace

namespace vantage::engine {

Lib3mfZipSources::Lib3mfZipSources() : outer_(activeGuard), active_(lib3mfDropsFailedSources()) {
    if (active_) activeGuard = this;
}

Lib3mfZipSources::~Lib3mfZipSources() {
    if (!active_) return;
    activeGuard = outer_;
    for (zip_source_t* src : abandoned_) zip_source_free(src);
}

void Lib3mfZipSources::record(zip_source_t* src) { abandoned_.push_back(src); }

void Lib3mfZipSources::strikeOff(zip_source_t* src) {
    abandoned_.erase(std::remove(abandoned_.begin(), abandoned_.end(), src), abandoned_.end());
    if (outer_) outer_->strikeOff(src);  // recorded by an enclosing guard
}

}  // namespace vantage::engine

extern "C" {

zip_source_t* zip_source_function_create(zip_source_callback callback, void* userData, zip_error_t* error) {
    static const auto real = libzip<FunctionCreate>("zip_source_function_create");
    auto* w = new Wrapped{callback, userData};
    zip_source_t* src = real(wrappedCallback, w, error);
    if (!src) delete w;
    else if (activeGuard && isLib3mfCallback(callback)) activeGuard->record(src);
    return src;
}

zip_t* zip_open_from_source(zip_source_t* src, int flags, zip_error_t* error) {
    static const auto real = libzip<OpenFromSource>("zip_open_from_source");
    zip_t* archive = real(src, flags, error);
    if (archive && activeGuard) activeGuard->strikeOff(src);  // the archive owns it: zip_close frees it
    return archive;
}

}  // extern "C"
