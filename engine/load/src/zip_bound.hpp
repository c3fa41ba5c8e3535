// What the entries of a zip archive (a 3MF package) inflate to, established before a library
// that trusts the archive (lib3mf, through libzip) inflates them for real.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace vantage::engine {

struct ZipEntry {
    std::string name;
    uint64_t compressedSize = 0, uncompressedSize = 0;  // as the central directory declares
    uint64_t dataOffset = 0;                           // of the compressed bytes
    uint16_t method = 0;                               // 0 stored, 8 deflate
};

/// The central directory's entries, every offset and size checked against the archive (zip64
/// fields included). Throws InvalidInput naming what is wrong.
std::vector<ZipEntry> readZipDirectory(std::span<const uint8_t> archive);

/// Checks that the entries together inflate to at most `maxInflatedBytes`: first from the
/// declared sizes (nothing inflated when they already exceed it), then by inflating each entry
/// into a small scratch buffer, stopping as soon as the output passes the entry's declared size
/// or the limit, so a header that lies is caught too. Throws TooLarge or InvalidInput.
void checkZipInflation(std::span<const uint8_t> archive, const std::vector<ZipEntry>& entries,
                       uint64_t maxInflatedBytes);

/// The inflated bytes of one entry; call after checkZipInflation, which bounds them.
std::string inflateEntry(std::span<const uint8_t> archive, const ZipEntry& entry);

}  // namespace vantage::engine
