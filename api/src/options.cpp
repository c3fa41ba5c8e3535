#include "vantage/api/options.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <set>

namespace vantage::api {
namespace {

int parseInt(const std::string& name, const std::string& value, int lo, int hi) {
    int v = 0;
    auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), v);
    if (ec != std::errc() || end != value.data() + value.size())
        throw BadOption(name, "'" + value + "' is not a whole number");
    if (v < lo || v > hi) throw BadOption(name, std::to_string(v) + " is outside " + std::to_string(lo) + ".." + std::to_string(hi));
    return v;
}

float parseFloat(const std::string& name, const std::string& value, float lo, float hi) {
    char* end = nullptr;
    std::string copy = value;
    float v = std::strtof(copy.c_str(), &end);
    if (copy.empty() || end != copy.c_str() + copy.size() || !std::isfinite(v)) throw BadOption(name, "'" + value + "' is not a number");
    if (v < lo || v > hi) throw BadOption(name, value + " is outside " + std::to_string(int(lo)) + ".." + std::to_string(int(hi)));
    return v;
}

bool parseBool(const std::string& name, const std::string& value) {
    if (value == "true" || value == "1" || value.empty()) return true;
    if (value == "false" || value == "0") return false;
    throw BadOption(name, "'" + value + "' is not true or false");
}

int hexDigit(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

void parseBackground(const std::string& value, ThumbnailOptions& o) {
    if (value == "transparent") {
        o.transparent = true;
        return;
    }
    std::string hex = !value.empty() && value[0] == '#' ? value.substr(1) : value;
    if (hex.size() != 6 || std::any_of(hex.begin(), hex.end(), [](char c) { return hexDigit(c) < 0; }))
        throw BadOption("background", "'" + value + "' is neither 'transparent' nor a colour RRGGBB");
    float c[3];
    for (int k = 0; k < 3; ++k)
        c[k] = render::srgbToLinear(float(hexDigit(hex[size_t(2 * k)]) * 16 + hexDigit(hex[size_t(2 * k + 1)])) / 255);
    o.transparent = false;
    o.background = {c[0], c[1], c[2]};
}

}  // namespace

namespace {

/// "auto" or a signed axis, canonical: "x", "-x", … ("+x" and "X" read as "x").
std::string parseUp(const std::string& name, const std::string& value) {
    std::string v;
    for (char c : value) v += char(std::tolower(static_cast<unsigned char>(c)));
    if (v == "auto") return v;
    if (!v.empty() && v[0] == '+') v.erase(0, 1);
    for (const char* axis : {"x", "-x", "y", "-y", "z", "-z"})
        if (v == axis) return v;
    throw BadOption(name, "must be auto, x, -x, y, -y, z or -z (a '+' is %2B in a query)");
}

}  // namespace

ThumbnailOptions parseOptions(const QueryParams& params, const ThumbnailOptions& defaults, const OptionLimits& limits) {
    ThumbnailOptions o = defaults;
    std::set<std::string> seen;
    bool sized = false;
    for (const auto& [name, value] : params) {
        if (!seen.insert(name).second) throw BadOption(name, "given more than once");
        if (name == "size") {
            o.width = o.height = parseInt(name, value, 16, limits.maxSize);
            sized = true;
        } else if (name == "width") {
            o.width = parseInt(name, value, 16, limits.maxSize);
        } else if (name == "height") {
            o.height = parseInt(name, value, 16, limits.maxSize);
        } else if (name == "views") {
            o.maxViews = parseInt(name, value, 1, limits.maxViews);
        } else if (name == "spp") {
            o.samplesPerPixel = parseInt(name, value, 1, limits.maxSamplesPerPixel);
        } else if (name == "format") {
            try {
                o.format = render::parseImageFormat(value);
            } catch (const std::exception&) {
                throw BadOption(name, "'" + value + "' is not png, jpeg, webp or exr");
            }
        } else if (name == "background") {
            parseBackground(value, o);
        } else if (name == "heatmap") {
            o.heatmap = parseBool(name, value);
        } else if (name == "min_elevation") {
            o.minElevationDeg = parseFloat(name, value, -90, 90);
        } else if (name == "up") {
            o.up = parseUp(name, value);
        } else {
            throw BadOption(name, "unknown (size, width, height, views, spp, format, background, heatmap, min_elevation, up)");
        }
    }
    if (sized && (seen.count("width") || seen.count("height"))) throw BadOption("size", "give size or width/height, not both");
    return o;
}

std::string normalizedOptions(const ThumbnailOptions& o) {
    char buf[256];
    std::snprintf(buf, sizeof buf, "w=%d;h=%d;views=%d;spp=%d;format=%s;bg=%s%.6f,%.6f,%.6f;heatmap=%d;minel=%.4f;up=%s", o.width,
                  o.height, o.maxViews, o.samplesPerPixel, render::mimeType(o.format), o.transparent ? "transparent:" : "",
                  double(o.background.x), double(o.background.y), double(o.background.z), int(o.heatmap), double(o.minElevationDeg),
                  o.up.c_str());
    return buf;
}

std::string optionsQuery(const ThumbnailOptions& o) {
    char buf[256];
    std::string bg = "transparent";
    if (!o.transparent) {
        auto h = [](float c) { return int(std::lround(std::clamp(render::linearToSrgb(c), 0.f, 1.f) * 255)); };
        char hex[8];
        std::snprintf(hex, sizeof hex, "%02x%02x%02x", h(o.background.x), h(o.background.y), h(o.background.z));
        bg = hex;
    }
    const char* format = o.format == render::ImageFormat::Jpeg ? "jpeg" : o.format == render::ImageFormat::Webp ? "webp"
                         : o.format == render::ImageFormat::Exr ? "exr" : "png";
    std::snprintf(buf, sizeof buf, "width=%d&height=%d&views=%d&spp=%d&format=%s&background=%s&heatmap=%s&min_elevation=%.6f&up=%s", o.width,
                  o.height, o.maxViews, o.samplesPerPixel, format, bg.c_str(), o.heatmap ? "true" : "false", double(o.minElevationDeg),
                  o.up.c_str());
    return buf;
}

QueryParams parseQueryString(std::string_view q) {
    QueryParams out;
    auto decode = [](std::string_view s) {
        std::string r;
        for (size_t i = 0; i < s.size(); ++i) {
            if (s[i] == '+') r += ' ';
            else if (s[i] == '%' && i + 2 < s.size() && hexDigit(s[i + 1]) >= 0 && hexDigit(s[i + 2]) >= 0) {
                r += char(hexDigit(s[i + 1]) * 16 + hexDigit(s[i + 2]));
                i += 2;
            } else r += s[i];
        }
        return r;
    };
    while (!q.empty()) {
        size_t amp = q.find('&');
        std::string_view part = q.substr(0, amp);
        if (!part.empty()) {
            size_t eq = part.find('=');
            out.emplace_back(decode(part.substr(0, eq)), eq == std::string_view::npos ? "" : decode(part.substr(eq + 1)));
        }
        if (amp == std::string_view::npos) break;
        q.remove_prefix(amp + 1);
    }
    return out;
}

}  // namespace vantage::api
