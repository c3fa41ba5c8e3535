// The mending of lib3mf 1.8.1's zip sources (libzip_source_fix.cpp: a leak per zip entry, and
// one per malformed file), by interposing the libzip functions lib3mf calls.
#pragma once

#include <zip.h>

#include <vector>

namespace vantage::engine {

/// Lives on the stack around one lib3mf read: records the zip sources lib3mf creates on this
/// thread meanwhile and frees, when destroyed, those that no archive took (lib3mf drops a source
/// whose zip_open_from_source failed). Referring to it also keeps libzip_source_fix.cpp's
/// interposers in every executable that reads 3MF (a static library's object is linked only
/// when something refers to it).
class Lib3mfZipSources {
public:
    Lib3mfZipSources();
    ~Lib3mfZipSources();
    Lib3mfZipSources(const Lib3mfZipSources&) = delete;
    Lib3mfZipSources& operator=(const Lib3mfZipSources&) = delete;

    /// For the interposers: lib3mf created `src`; an archive opened on it.
    void record(zip_source_t* src);
    void strikeOff(zip_source_t* src);

private:
    std::vector<zip_source_t*> abandoned_;  // created by lib3mf, not (yet) owned by an archive
    Lib3mfZipSources* outer_;  // the guard this one nests in, restored on destruction
    bool active_;              // lib3mf 1.8, whose failed opens leave their source behind
};

}  // namespace vantage::engine
