// The mending of lib3mf 1.8.1's zip source (libzip_source_fix.cpp: a leak per zip entry), by
// interposing the libzip function lib3mf creates it with.
#pragma once

namespace vantage::engine {

/// Does nothing; calling it keeps libzip_source_fix.cpp's interposers in every executable that
/// reads 3MF (a static library's object is linked only when something refers to it).
bool libzipSourceFixLinked();

}  // namespace vantage::engine
