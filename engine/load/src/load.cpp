// Format detection and the one entry point that picks a loader.
#include "vantage/engine/core/error.hpp"
#include "vantage/engine/load/load.hpp"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <string_view>

namespace vantage::engine {
namespace {

std::string lowerExtension(std::string_view name) {
    size_t dot = name.rfind('.');
    size_t slash = name.rfind('/');
    if (dot == std::string_view::npos || (slash != std::string_view::npos && dot < slash)) return "";
    std::string ext(name.substr(dot + 1));
    for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    return ext;
}

std::string_view asView(std::span<const uint8_t> bytes, size_t max = SIZE_MAX) {
    return {reinterpret_cast<const char*>(bytes.data()), std::min(bytes.size(), max)};
}

bool isPly(std::string_view s) { return s.starts_with("ply\n") || s.starts_with("ply\r\n"); }

/// The first word after blanks and '#' comments is an OFF keyword: [ST][C][N][4][n]OFF, maybe
/// with the vertex count glued on ("OFF8").
bool isOff(std::string_view s) {
    size_t i = 0;
    for (;;) {
        while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
        if (i < s.size() && s[i] == '#') {
            while (i < s.size() && s[i] != '\n') ++i;
            continue;
        }
        break;
    }
    size_t end = i;
    while (end < s.size() && !std::isspace(static_cast<unsigned char>(s[end]))) ++end;
    std::string_view word = s.substr(i, end - i);
    size_t at = word.find("OFF");
    if (at == std::string_view::npos || at > 5) return false;
    for (char c : word.substr(0, at))
        if (!std::strchr("STCN4n", c)) return false;
    for (char c : word.substr(at + 3))
        if (!std::isdigit(static_cast<unsigned char>(c))) return false;
    return true;
}

/// A zip (local header magic) naming "[Content_Types].xml": names are stored uncompressed, so a
/// search finds it even in a truncated archive, whose loader then says what is wrong.
bool is3mf(std::span<const uint8_t> bytes) {
    if (bytes.size() < 4 || std::memcmp(bytes.data(), "PK\x03\x04", 4) != 0) return false;
    return asView(bytes).find("[Content_Types].xml") != std::string_view::npos;
}

bool isBinaryStlBySize(std::span<const uint8_t> bytes) {
    if (bytes.size() < 84) return false;
    uint32_t n = uint32_t(bytes[80]) | uint32_t(bytes[81]) << 8 | uint32_t(bytes[82]) << 16 | uint32_t(bytes[83]) << 24;
    return bytes.size() == 84 + 50 * uint64_t(n);
}

bool startsWithSolid(std::string_view s) {
    size_t i = 0;
    while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    return s.substr(i).starts_with("solid") && (s.size() == i + 5 || std::isspace(static_cast<unsigned char>(s[i + 5])));
}

}  // namespace

std::optional<ModelFormat> detectFormatByContent(std::span<const uint8_t> bytes) {
    std::string_view head = asView(bytes, 4096);
    if (head.starts_with("glTF")) return ModelFormat::Glb;
    if (isPly(head)) return ModelFormat::Ply;
    if (is3mf(bytes)) return ModelFormat::ThreeMf;
    if (isOff(head)) return ModelFormat::Off;
    if (isBinaryStlBySize(bytes)) return ModelFormat::Stl;
    return std::nullopt;
}

std::optional<ModelFormat> detectFormat(std::string_view name, std::span<const uint8_t> bytes) {
    if (auto byContent = detectFormatByContent(bytes)) return byContent;
    std::string ext = lowerExtension(name);
    if (ext == "glb") return ModelFormat::Glb;
    if (ext == "gltf") return ModelFormat::Gltf;
    if (ext == "obj") return ModelFormat::Obj;
    if (ext == "stl") return ModelFormat::Stl;
    if (ext == "ply") return ModelFormat::Ply;
    if (ext == "off") return ModelFormat::Off;
    if (ext == "3mf") return ModelFormat::ThreeMf;
    // No telling extension: "solid …" is ASCII STL, a JSON object is glTF; OBJ text has no
    // magic, so it needs its name.
    std::string_view head = asView(bytes, 4096);
    if (startsWithSolid(head)) return ModelFormat::Stl;
    auto first = std::find_if(head.begin(), head.end(), [](char c) { return !std::isspace(static_cast<unsigned char>(c)); });
    if (first != head.end() && *first == '{') return ModelFormat::Gltf;
    return std::nullopt;
}

Scene loadScene(const FileSet& files, const std::string& mainName, const LoadLimits& limits) {
    std::string name = normalizeReference(mainName);
    auto bytes = files.find(name);
    if (!bytes) throw Error(ErrorCode::InvalidInput, "model file '" + mainName + "' was not supplied");
    auto format = detectFormat(name, *bytes);
    if (!format)
        throw Error(ErrorCode::Unsupported, "'" + mainName + "' is none of glTF, GLB, OBJ, STL, PLY, OFF or 3MF");
    size_t slash = name.rfind('/');
    std::string baseDir = slash == std::string::npos ? "" : name.substr(0, slash);
    switch (*format) {
        case ModelFormat::Obj: return loadObj(*bytes, files, baseDir, limits);
        case ModelFormat::Stl: return loadStl(*bytes, limits);
        case ModelFormat::Ply: return loadPly(*bytes, limits);
        case ModelFormat::Off: return loadOff(*bytes, limits);
        case ModelFormat::ThreeMf: return load3mf(*bytes, limits);
        case ModelFormat::Gltf:
        case ModelFormat::Glb: break;
    }
    return loadGltf(*bytes, *format == ModelFormat::Glb, files, baseDir, limits);
}

}  // namespace vantage::engine
