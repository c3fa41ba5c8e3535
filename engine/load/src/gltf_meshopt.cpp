// EXT_meshopt_compression (and the JSON patches tinygltf 2.7 needs for both compression extensions).
#include "gltf_compression.hpp"

#include "vantage/engine/core/error.hpp"

#include <meshoptimizer.h>
#include <nlohmann/json.hpp>

namespace vantage::engine::gltf {
namespace {

constexpr const char* kMeshopt = "EXT_meshopt_compression";

[[noreturn]] void invalid(const std::string& message) { throw Error(ErrorCode::InvalidInput, message); }

std::string stringField(const tinygltf::Value& o, const char* key, const char* fallback) {
    if (!o.Has(key) || !o.Get(key).IsString()) return fallback;
    return o.Get(key).Get<std::string>();
}

uint64_t uintField(const tinygltf::Value& o, const char* key, uint64_t fallback) {
    if (!o.Has(key) || !o.Get(key).IsNumber()) return fallback;
    double d = o.Get(key).GetNumberAsDouble();
    if (!(d >= 0) || d > 9.0e15) invalid(std::string(kMeshopt) + ": '" + key + "' is out of range");
    return uint64_t(d);
}

}  // namespace

std::optional<std::string> patchJsonForTinygltf(std::string_view text) {
    constexpr const char* kDraco = "KHR_draco_mesh_compression";
    if (text.find(kMeshopt) == std::string_view::npos && text.find(kDraco) == std::string_view::npos) return std::nullopt;
    nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
    if (!j.is_object()) return std::nullopt;
    bool changed = false;
    // Draco primitives' index accessors have no buffer view (the faces are in the Draco data),
    // which tinygltf 2.7 refuses; the faces are taken from Draco, so the reference is dropped.
    if (j.contains("meshes") && j["meshes"].is_array())
        for (auto& mesh : j["meshes"]) {
            if (!mesh.is_object() || !mesh.contains("primitives") || !mesh["primitives"].is_array()) continue;
            for (auto& prim : mesh["primitives"]) {
                if (!prim.is_object() || !prim.contains("indices")) continue;
                auto ext = prim.find("extensions");
                if (ext != prim.end() && ext->is_object() && ext->contains(kDraco)) {
                    prim.erase("indices");
                    changed = true;
                }
            }
        }
    if (!j.contains("buffers") || !j["buffers"].is_array()) return changed ? std::optional(j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)) : std::nullopt;
    for (auto& b : j["buffers"]) {
        if (!b.is_object() || b.contains("uri")) continue;
        auto ext = b.find("extensions");
        if (ext == b.end() || !ext->is_object() || !ext->contains(kMeshopt)) continue;
        // A GLB's first uri-less buffer is its BIN chunk, never a fallback.
        b["uri"] = "data:application/octet-stream;base64,AA==";
        b["byteLength"] = 1;
        changed = true;
    }
    if (!changed) return std::nullopt;
    return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

void decodeMeshoptViews(tinygltf::Model& model, const LoadLimits& limits) {
    const size_t maxElements = std::max(limits.maxVertices, 3 * limits.maxTriangles);
    for (size_t v = 0; v < model.bufferViews.size(); ++v) {
        auto it = model.bufferViews[v].extensions.find(kMeshopt);
        if (it == model.bufferViews[v].extensions.end() || !it->second.IsObject()) continue;
        const auto& ext = it->second;
        const std::string what = "buffer view " + std::to_string(v) + " " + kMeshopt;
        uint64_t buffer = uintField(ext, "buffer", UINT64_MAX), offset = uintField(ext, "byteOffset", 0);
        uint64_t length = uintField(ext, "byteLength", UINT64_MAX), stride = uintField(ext, "byteStride", 0);
        uint64_t count = uintField(ext, "count", UINT64_MAX);
        std::string mode = stringField(ext, "mode", ""), filter = stringField(ext, "filter", "NONE");
        if (buffer >= model.buffers.size()) invalid(what + ": buffer " + std::to_string(buffer) + " does not exist");
        const auto& src = model.buffers[buffer].data;
        if (offset > src.size() || length > src.size() - offset) invalid(what + ": source range exceeds its buffer");
        if (count > maxElements)
            throw Error(ErrorCode::TooLarge, what + ": count " + std::to_string(count) + " exceeds the limit");
        if (stride == 0 || stride > 256) invalid(what + ": byteStride " + std::to_string(stride) + " is out of range");
        std::vector<unsigned char> out(size_t(count * stride));
        const unsigned char* in = src.data() + offset;
        int rc = -1;
        if (mode == "ATTRIBUTES") {
            if (stride % 4) invalid(what + ": ATTRIBUTES byteStride must be a multiple of 4");
            rc = meshopt_decodeVertexBuffer(out.data(), size_t(count), size_t(stride), in, size_t(length));
        } else if (mode == "TRIANGLES" || mode == "INDICES") {
            if (stride != 2 && stride != 4) invalid(what + ": index byteStride must be 2 or 4");
            if (mode == "TRIANGLES" && count % 3) invalid(what + ": TRIANGLES count is not a multiple of 3");
            rc = mode == "TRIANGLES" ? meshopt_decodeIndexBuffer(out.data(), size_t(count), size_t(stride), in, size_t(length))
                                     : meshopt_decodeIndexSequence(out.data(), size_t(count), size_t(stride), in, size_t(length));
        } else {
            throw Error(ErrorCode::Unsupported, what + ": mode '" + mode + "'");
        }
        if (rc != 0) invalid(what + ": the compressed data is corrupt");
        if (filter == "OCTAHEDRAL") {
            if (stride != 4 && stride != 8) invalid(what + ": OCTAHEDRAL needs byteStride 4 or 8");
            meshopt_decodeFilterOct(out.data(), size_t(count), size_t(stride));
        } else if (filter == "QUATERNION") {
            if (stride != 8) invalid(what + ": QUATERNION needs byteStride 8");
            meshopt_decodeFilterQuat(out.data(), size_t(count), size_t(stride));
        } else if (filter == "EXPONENTIAL") {
            if (stride % 4) invalid(what + ": EXPONENTIAL needs a byteStride multiple of 4");
            meshopt_decodeFilterExp(out.data(), size_t(count), size_t(stride));
        } else if (filter != "NONE") {
            throw Error(ErrorCode::Unsupported, what + ": filter '" + filter + "'");
        }
        tinygltf::Buffer decoded;
        decoded.data = std::move(out);
        model.buffers.push_back(std::move(decoded));
        auto& view = model.bufferViews[v];
        view.buffer = int(model.buffers.size() - 1);
        view.byteOffset = 0;
        view.byteLength = size_t(count * stride);
        view.byteStride = mode == "ATTRIBUTES" ? size_t(stride) : 0;
    }
}

}  // namespace vantage::engine::gltf
