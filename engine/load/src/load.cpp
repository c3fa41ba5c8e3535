// Format detection and the one entry point that picks a loader.
#include "vantage/engine/core/error.hpp"
#include "vantage/engine/load/load.hpp"

#include <algorithm>
#include <cctype>
#include <cstring>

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

}  // namespace

std::optional<ModelFormat> detectFormat(std::string_view name, std::span<const uint8_t> bytes) {
    if (bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0) return ModelFormat::Glb;
    std::string ext = lowerExtension(name);
    if (ext == "glb") return ModelFormat::Glb;
    if (ext == "gltf") return ModelFormat::Gltf;
    if (ext == "obj") return ModelFormat::Obj;
    // No telling extension: a JSON object is glTF; OBJ text has no magic, so it needs its name.
    auto first = std::find_if(bytes.begin(), bytes.end(), [](uint8_t c) { return !std::isspace(c); });
    if (first != bytes.end() && *first == '{') return ModelFormat::Gltf;
    return std::nullopt;
}

Scene loadScene(const FileSet& files, const std::string& mainName, const LoadLimits& limits) {
    std::string name = normalizeReference(mainName);
    auto bytes = files.find(name);
    if (!bytes) throw Error(ErrorCode::InvalidInput, "model file '" + mainName + "' was not supplied");
    auto format = detectFormat(name, *bytes);
    if (!format) throw Error(ErrorCode::Unsupported, "'" + mainName + "' is neither glTF, GLB nor OBJ");
    size_t slash = name.rfind('/');
    std::string baseDir = slash == std::string::npos ? "" : name.substr(0, slash);
    if (*format == ModelFormat::Obj) return loadObj(*bytes, files, baseDir, limits);
    return loadGltf(*bytes, *format == ModelFormat::Glb, files, baseDir, limits);
}

}  // namespace vantage::engine
