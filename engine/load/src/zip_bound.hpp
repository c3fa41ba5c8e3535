// What the entries of a zip archive (a 3MF package) inflate to, established before a library
// that trusts the archive (lib3mf, through libzip) inflates them for real.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace vantage::engine {

/// The most entries a 3MF archive may hold. lib3mf 1.8.1 never frees the libzip handle of an
/// entry it opens (160 bytes each; LeakSanitizer and valgrind both show it, see
/// tests/sanitizer/lsan.supp): this bounds what one upload can leak to 160 KB. A 3MF holds a
/// handful of parts; a thousand textures would be extraordinary.
constexpr uint64_t kMaxZipEntries = 1024;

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
