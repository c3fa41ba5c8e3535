// Reading the bytes of an upload: whitespace-separated tokens of the text formats (ASCII STL,
// PLY and OFF) and bounds-checked little/big-endian scalars of the binary ones. Every read is
// checked against the end of the buffer; nothing here allocates per token.
#pragma once

#include "vantage/engine/core/error.hpp"

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <string_view>

namespace vantage::engine {

/// Tokens of a text format. `comment` (0 = none) starts a comment that runs to the end of the line.
class TextCursor {
  public:
    explicit TextCursor(std::span<const uint8_t> bytes, char comment = 0)
        : p_(reinterpret_cast<const char*>(bytes.data())), end_(p_ + bytes.size()), begin_(p_), comment_(comment) {}

    /// The next token, or "" at the end.
    std::string_view next() {
        skipSpace();
        const char* start = p_;
        while (p_ < end_ && !isSpace(*p_) && *p_ != comment_) ++p_;
        return {start, size_t(p_ - start)};
    }
    /// The rest of the current line (after skipping blanks), and the cursor moved past it.
    std::string_view restOfLine() {
        while (p_ < end_ && (*p_ == ' ' || *p_ == '\t' || *p_ == '\r')) ++p_;
        const char* start = p_;
        while (p_ < end_ && *p_ != '\n') ++p_;
        std::string_view line(start, size_t(p_ - start));
        if (p_ < end_) ++p_;
        while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t')) line.remove_suffix(1);
        return line;
    }
    bool atEnd() {
        skipSpace();
        return p_ >= end_;
    }
    size_t offset() const { return size_t(p_ - begin_); }
    size_t remaining() const { return size_t(end_ - p_); }
    /// 1-based line of the cursor, for messages (counts newlines up to it: for errors only).
    size_t line() const {
        size_t n = 1;
        for (const char* q = begin_; q < p_; ++q) n += *q == '\n';
        return n;
    }

  private:
    static bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }
    void skipSpace() {
        for (;;) {
            while (p_ < end_ && isSpace(*p_)) ++p_;
            if (comment_ == 0 || p_ >= end_ || *p_ != comment_) return;
            while (p_ < end_ && *p_ != '\n') ++p_;
        }
    }

    const char* p_;
    const char* end_;
    const char* begin_;
    char comment_;
};

/// A decimal number token ("+1.5e3", "-2", "nan" parse; the caller decides about finiteness).
inline bool parseNumber(std::string_view t, double& out) {
    if (!t.empty() && t[0] == '+') t.remove_prefix(1);
    auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), out);
    return ec == std::errc() && ptr == t.data() + t.size() && !t.empty();
}

inline bool parseInteger(std::string_view t, int64_t& out) {
    if (!t.empty() && t[0] == '+') t.remove_prefix(1);
    auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), out);
    if (ec == std::errc() && ptr == t.data() + t.size() && !t.empty()) return true;
    // Some writers print integers as "3.0" (range-checked first: casting 1e32 is undefined).
    double d;
    if (!parseNumber(t, d) || !(std::fabs(d) < 9.0e18) || d != double(int64_t(d))) return false;
    out = int64_t(d);
    return true;
}

/// Scalars of a binary body, little or big endian, every read bounds-checked.
class ByteReader {
  public:
    ByteReader(std::span<const uint8_t> bytes, size_t offset, bool bigEndian)
        : bytes_(bytes), pos_(offset), bigEndian_(bigEndian) {}

    size_t remaining() const { return pos_ <= bytes_.size() ? bytes_.size() - pos_ : 0; }
    size_t offset() const { return pos_; }
    bool has(size_t n) const { return n <= remaining(); }
    void skip(size_t n) { pos_ += n; }  // callers check has(n) first

    template <typename T>
    T read() {
        T v;
        std::memcpy(&v, bytes_.data() + pos_, sizeof(T));
        pos_ += sizeof(T);
        if constexpr (sizeof(T) > 1) {
            if (bigEndian_ != (std::endian::native == std::endian::big)) v = byteswap(v);
        }
        return v;
    }

  private:
    template <typename T>
    static T byteswap(T v) {
        uint8_t b[sizeof(T)];
        std::memcpy(b, &v, sizeof(T));
        for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
        std::memcpy(&v, b, sizeof(T));
        return v;
    }

    std::span<const uint8_t> bytes_;
    size_t pos_;
    bool bigEndian_;
};

/// An 8-bit sRGB-encoded channel (how STL, PLY and OFF files store colour) in linear terms.
float srgb8ToLinear(float encoded01);

}  // namespace vantage::engine
