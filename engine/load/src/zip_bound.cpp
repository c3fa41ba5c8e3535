// Zip central directory and bounded inflation (zlib). Written here rather than taken from
// libzip: libzip trusts the declared sizes and inflates to the end of the stream; this only
// measures, in a 64 KB scratch buffer, and stops at the first byte past a bound.
#include "zip_bound.hpp"

#include "vantage/engine/core/error.hpp"

#include <zlib.h>

#include <cstring>

namespace vantage::engine {
namespace {

constexpr uint32_t kEndOfCentralDirectory = 0x06054b50, kZip64Locator = 0x07064b50, kZip64End = 0x06064b50;
constexpr uint32_t kCentralHeader = 0x02014b50, kLocalHeader = 0x04034b50;

[[noreturn]] void fail(const std::string& why) { throw Error(ErrorCode::InvalidInput, "3MF: the zip archive " + why); }

uint64_t le(std::span<const uint8_t> b, uint64_t at, int n) {
    if (at > b.size() || uint64_t(n) > b.size() - at) fail("is truncated (a header runs past its end)");
    uint64_t v = 0;
    for (int i = n - 1; i >= 0; --i) v = v << 8 | b[at + uint64_t(i)];
    return v;
}

struct Directory {
    uint64_t offset = 0, size = 0, entries = 0;
};

Directory findDirectory(std::span<const uint8_t> z) {
    if (z.size() < 22) fail("is too short to be a zip");
    // The end record is in the last 64 KB + 22 bytes (its comment is at most 65535 bytes).
    const uint64_t lowest = z.size() > 65557 ? z.size() - 65557 : 0;
    for (uint64_t at = z.size() - 22 + 1; at-- > lowest;) {
        if (le(z, at, 4) != kEndOfCentralDirectory) continue;
        Directory d{le(z, at + 16, 4), le(z, at + 12, 4), le(z, at + 10, 2)};
        if (at >= 20 && le(z, at - 20, 4) == kZip64Locator) {
            uint64_t end64 = le(z, at - 20 + 8, 8);
            if (le(z, end64, 4) != kZip64End) fail("has a zip64 locator pointing at no zip64 end record");
            d = {le(z, end64 + 48, 8), le(z, end64 + 40, 8), le(z, end64 + 32, 8)};
        }
        if (d.offset > z.size() || d.size > z.size() - d.offset) fail("has a central directory outside the file");
        return d;
    }
    fail("has no end of central directory record (truncated, or not a zip)");
}

/// Zip64 extended information: the 64-bit values of the fields that hold 0xFFFFFFFF.
void applyZip64(std::span<const uint8_t> extra, ZipEntry& e, uint64_t& localOffset) {
    uint64_t at = 0;
    while (at + 4 <= extra.size()) {
        uint64_t id = le(extra, at, 2), len = le(extra, at + 2, 2);
        if (at + 4 + len > extra.size()) fail("has an extra field running past its entry");
        if (id == 1) {
            uint64_t p = at + 4, end = at + 4 + len;
            auto take = [&](uint64_t& field) {
                if (field != 0xFFFFFFFFu) return;
                if (p + 8 > end) fail("has a short zip64 field in '" + e.name + "'");
                field = le(extra, p, 8);
                p += 8;
            };
            take(e.uncompressedSize);
            take(e.compressedSize);
            take(localOffset);
        }
        at += 4 + len;
    }
}

/// Inflates (or copies) one entry, counting the output and discarding it; false as soon as the
/// output passes `bound`.
bool inflatedWithin(std::span<const uint8_t> data, uint16_t method, uint64_t bound, uint64_t& produced) {
    produced = 0;
    if (method == 0) {
        produced = data.size();
        return produced <= bound;
    }
    z_stream s{};
    if (inflateInit2(&s, -MAX_WBITS) != Z_OK) throw Error(ErrorCode::Internal, "zlib: inflateInit2 failed");
    static constexpr size_t kScratch = 64 << 10;
    std::vector<uint8_t> scratch(kScratch);
    s.next_in = const_cast<Bytef*>(data.data());
    s.avail_in = uInt(data.size());
    int rc = Z_OK;
    while (rc != Z_STREAM_END) {
        s.next_out = scratch.data();
        s.avail_out = uInt(kScratch);
        rc = inflate(&s, Z_NO_FLUSH);
        produced += kScratch - s.avail_out;
        if (produced > bound) break;
        if (rc == Z_BUF_ERROR && s.avail_in == 0) break;  // the stream ends early: libzip reports that itself
        if (rc != Z_OK && rc != Z_STREAM_END) {
            inflateEnd(&s);
            fail("holds an entry that does not inflate (" + std::string(s.msg ? s.msg : "corrupt deflate data") + ")");
        }
    }
    inflateEnd(&s);
    return produced <= bound;
}

}  // namespace

std::string inflateEntry(std::span<const uint8_t> z, const ZipEntry& e) {
    std::span<const uint8_t> data = z.subspan(size_t(e.dataOffset), size_t(e.compressedSize));
    if (e.method == 0) return std::string(data.begin(), data.end());
    std::string out(size_t(e.uncompressedSize), '\0');
    z_stream s{};
    if (inflateInit2(&s, -MAX_WBITS) != Z_OK) throw Error(ErrorCode::Internal, "zlib: inflateInit2 failed");
    s.next_in = const_cast<Bytef*>(data.data());
    s.avail_in = uInt(data.size());
    s.next_out = reinterpret_cast<Bytef*>(out.data());
    s.avail_out = uInt(out.size());
    int rc = inflate(&s, Z_FINISH);
    out.resize(out.size() - s.avail_out);
    inflateEnd(&s);
    if (rc != Z_STREAM_END && rc != Z_BUF_ERROR) fail("entry '" + e.name + "' does not inflate");
    return out;
}

std::vector<ZipEntry> readZipDirectory(std::span<const uint8_t> z) {
    Directory d = findDirectory(z);
    // Each central header takes at least 46 bytes: the count cannot pass what the directory holds.
    if (d.entries > d.size / 46) fail("declares more entries than its central directory holds");
    if (d.entries > kMaxZipEntries)
        throw Error(ErrorCode::TooLarge, "3MF: the zip archive holds " + std::to_string(d.entries) + " entries, more than " +
                                             std::to_string(kMaxZipEntries));
    std::vector<ZipEntry> out;
    out.reserve(size_t(d.entries));
    uint64_t at = d.offset;
    for (uint64_t i = 0; i < d.entries; ++i) {
        if (le(z, at, 4) != kCentralHeader) fail("has a broken central directory");
        ZipEntry e;
        e.method = uint16_t(le(z, at + 10, 2));
        e.compressedSize = le(z, at + 20, 4);
        e.uncompressedSize = le(z, at + 24, 4);
        uint64_t nameLen = le(z, at + 28, 2), extraLen = le(z, at + 30, 2), commentLen = le(z, at + 32, 2);
        uint64_t localOffset = le(z, at + 42, 4);
        le(z, at + 46, 0);
        if (at + 46 + nameLen + extraLen + commentLen > z.size()) fail("has a central entry running past its end");
        e.name.assign(reinterpret_cast<const char*>(z.data() + at + 46), size_t(nameLen));
        applyZip64(z.subspan(size_t(at + 46 + nameLen), size_t(extraLen)), e, localOffset);
        if (le(z, localOffset, 4) != kLocalHeader) fail("names a local header for '" + e.name + "' that is not there");
        uint64_t localName = le(z, localOffset + 26, 2), localExtra = le(z, localOffset + 28, 2);
        e.dataOffset = localOffset + 30 + localName + localExtra;
        if (e.dataOffset > z.size() || e.compressedSize > z.size() - e.dataOffset)
            fail("entry '" + e.name + "' runs past the end of the file (truncated)");
        if (e.method != 0 && e.method != 8)
            throw Error(ErrorCode::Unsupported, "3MF: entry '" + e.name + "' uses zip compression method " +
                                                    std::to_string(e.method) + " (only stored and deflate are read)");
        out.push_back(std::move(e));
        at += 46 + nameLen + extraLen + commentLen;
    }
    return out;
}

void checkZipInflation(std::span<const uint8_t> z, const std::vector<ZipEntry>& entries, uint64_t maxInflatedBytes) {
    uint64_t declared = 0;
    for (const auto& e : entries) {
        if (e.uncompressedSize > maxInflatedBytes - std::min(declared, maxInflatedBytes))
            throw Error(ErrorCode::TooLarge, "3MF: the zip entries declare more than limits.max_inflated_bytes (" +
                                                 std::to_string(maxInflatedBytes) + " bytes) when inflated ('" + e.name + "')");
        declared += e.uncompressedSize;
    }
    uint64_t total = 0;
    for (const auto& e : entries) {
        uint64_t produced = 0;
        const uint64_t room = maxInflatedBytes - total;
        if (!inflatedWithin(z.subspan(size_t(e.dataOffset), size_t(e.compressedSize)), e.method,
                            std::min(e.uncompressedSize, room), produced)) {
            if (produced > room)
                throw Error(ErrorCode::TooLarge, "3MF: entry '" + e.name + "' inflates past limits.max_inflated_bytes (" +
                                                     std::to_string(maxInflatedBytes) + " bytes)");
            fail("entry '" + e.name + "' inflates past its declared size of " + std::to_string(e.uncompressedSize) + " bytes");
        }
        total += produced;
    }
}

}  // namespace vantage::engine
