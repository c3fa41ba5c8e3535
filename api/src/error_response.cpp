// Error codes to HTTP statuses and the JSON error body.
#include "vantage/api/error_response.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>

namespace vantage::api {

int httpStatusFor(std::string_view code) {
    if (code == "invalid_input" || code == "bad_option") return 400;
    if (code == "unauthorized") return 401;
    if (code == "not_found") return 404;
    if (code == "too_large") return 413;
    if (code == "unsupported") return 415;
    if (code == "unprocessable") return 422;
    if (code == "busy") return 429;
    if (code == "unavailable") return 503;
    if (code == "timeout") return 504;
    if (code == "cancelled") return 409;
    return 500;
}

std::string errorJson(std::string_view code, std::string_view message) {
    nlohmann::json j = {{"error", {{"code", code}, {"message", message}}}};
    return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

namespace {

/// Length of the UTF-8 sequence starting at s[i] (1-4), or 0 when it is not one (overlong
/// forms, surrogates and code points past U+10FFFF included).
size_t utf8Length(std::string_view s, size_t i) {
    const auto b = [&](size_t k) { return static_cast<unsigned char>(s[k]); };
    const unsigned char c = b(i);
    size_t n = c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 0;
    if (n == 0 || i + n > s.size()) return 0;
    for (size_t k = 1; k < n; ++k)
        if ((b(i + k) & 0xC0) != 0x80) return 0;
    if (n == 2 && c < 0xC2) return 0;
    if (n == 3 && ((c == 0xE0 && b(i + 1) < 0xA0) || (c == 0xED && b(i + 1) >= 0xA0))) return 0;
    if (n == 4 && ((c == 0xF0 && b(i + 1) < 0x90) || c > 0xF4 || (c == 0xF4 && b(i + 1) >= 0x90))) return 0;
    return n;
}

}  // namespace

std::string printable(std::string_view text, size_t maxBytes) {
    static constexpr char hex[] = "0123456789abcdef";
    std::string out;
    const size_t end = std::min(text.size(), maxBytes);
    for (size_t i = 0; i < end;) {
        const auto c = static_cast<unsigned char>(text[i]);
        const size_t n = utf8Length(text, i);
        if (n == 1 && c >= 0x20 && c != 0x7F) {
            out += char(c);
        } else if (n > 1 && i + n <= end) {
            out.append(text.substr(i, n));
            i += n;
            continue;
        } else {
            out += "\\x", out += hex[c >> 4], out += hex[c & 15];
        }
        ++i;
    }
    if (text.size() > end) out += "\u2026";
    return out;
}

}  // namespace vantage::api
