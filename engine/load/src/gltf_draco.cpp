// KHR_draco_mesh_compression with Debian's libdraco. Only its decoder is used: Draco's own glTF
// reader carries an old private tinygltf (see DEPENDENCIES.md, trap 3).
#include "gltf_accessor.hpp"
#include "gltf_compression.hpp"

#include "vantage/engine/core/error.hpp"

#include <draco/compression/decode.h>

namespace vantage::engine::gltf {
namespace {

[[noreturn]] void invalid(const std::string& message) { throw Error(ErrorCode::InvalidInput, message); }

/// Values of one Draco attribute for every point, as #points × nComponents floats.
std::vector<float> dracoValues(const draco::Mesh& mesh, int uniqueId, int nComponents, const std::string& what) {
    const draco::PointAttribute* attr = mesh.GetAttributeByUniqueId(uint32_t(uniqueId));
    if (!attr) invalid(what + ": Draco attribute " + std::to_string(uniqueId) + " does not exist");
    std::vector<float> out(size_t(mesh.num_points()) * size_t(nComponents), 0.f);
    for (uint32_t p = 0; p < mesh.num_points(); ++p) {
        auto index = attr->mapped_index(draco::PointIndex(p));
        if (index.value() >= attr->size()) invalid(what + ": Draco attribute index out of range");
        if (!attr->ConvertValue<float>(index, int8_t(nComponents), out.data() + size_t(p) * size_t(nComponents)))
            invalid(what + ": Draco attribute " + std::to_string(uniqueId) + " cannot be read as floats");
    }
    for (float v : out)
        if (!std::isfinite(v)) invalid(what + ": Draco attribute has a value that is not finite");
    return out;
}

}  // namespace

Primitive decodeDracoPrimitive(const tinygltf::Model& model, const tinygltf::Primitive& prim,
                               const tinygltf::Value& ext, SceneCounter& counter, const std::string& what) {
    int viewIndex = ext.Has("bufferView") && ext.Get("bufferView").IsNumber() ? ext.Get("bufferView").GetNumberAsInt() : -1;
    if (viewIndex < 0 || size_t(viewIndex) >= model.bufferViews.size())
        invalid(what + ": KHR_draco_mesh_compression bufferView " + std::to_string(viewIndex) + " does not exist");
    const auto& view = model.bufferViews[size_t(viewIndex)];
    if (view.buffer < 0 || size_t(view.buffer) >= model.buffers.size()) invalid(what + ": Draco buffer does not exist");
    const auto& buffer = model.buffers[size_t(view.buffer)].data;
    if (view.byteOffset > buffer.size() || view.byteLength > buffer.size() - view.byteOffset)
        invalid(what + ": Draco buffer view exceeds its buffer");
    if (!ext.Has("attributes") || !ext.Get("attributes").IsObject()) invalid(what + ": Draco extension has no attributes");
    const auto& ids = ext.Get("attributes");

    // The accessors declare the decoded counts: check the limit before Draco allocates.
    auto pos = prim.attributes.find("POSITION");
    if (pos == prim.attributes.end() || !ids.Has("POSITION")) invalid(what + ": Draco primitive without POSITION");
    const size_t declared = accessorCount(model, pos->second, what + " POSITION");
    counter.addVertices(declared, what);

    draco::DecoderBuffer in;
    in.Init(reinterpret_cast<const char*>(buffer.data() + view.byteOffset), view.byteLength);
    draco::Decoder decoder;
    auto decoded = decoder.DecodeMeshFromBuffer(&in);
    if (!decoded.ok()) invalid(what + ": Draco data cannot be decoded: " + decoded.status().error_msg_string());
    std::unique_ptr<draco::Mesh> mesh = std::move(decoded).value();
    if (!mesh) invalid(what + ": Draco data holds no mesh");
    if (mesh->num_points() != declared)
        invalid(what + ": Draco decoded " + std::to_string(mesh->num_points()) + " points but POSITION declares " +
                std::to_string(declared));

    Primitive out;
    const size_t n = mesh->num_points();
    auto read = [&](const char* name, int nComp) -> std::vector<float> {
        if (!ids.Has(name) || !ids.Get(name).IsNumber() || prim.attributes.find(name) == prim.attributes.end()) return {};
        return dracoValues(*mesh, ids.Get(name).GetNumberAsInt(), nComp, what + " " + name);
    };
    auto p = read("POSITION", 3), nrm = read("NORMAL", 3), t0 = read("TEXCOORD_0", 2), t1 = read("TEXCOORD_1", 2);
    auto tan = read("TANGENT", 4), col = read("COLOR_0", 4);
    out.positions.resize(n);
    for (size_t i = 0; i < n; ++i) out.positions[i] = {p[3 * i], p[3 * i + 1], p[3 * i + 2]};
    if (!nrm.empty()) {
        out.normals.resize(n);
        for (size_t i = 0; i < n; ++i) out.normals[i] = {nrm[3 * i], nrm[3 * i + 1], nrm[3 * i + 2]};
    }
    auto uv = [&](const std::vector<float>& src, std::vector<Vec2f>& dst) {
        if (src.empty()) return;
        dst.resize(n);
        for (size_t i = 0; i < n; ++i) dst[i] = {src[2 * i], src[2 * i + 1]};
    };
    uv(t0, out.texcoords0);
    uv(t1, out.texcoords1);
    auto four = [&](const std::vector<float>& src, std::vector<Vec4f>& dst) {
        if (src.empty()) return;
        dst.resize(n);
        for (size_t i = 0; i < n; ++i) dst[i] = {src[4 * i], src[4 * i + 1], src[4 * i + 2], src[4 * i + 3]};
    };
    four(tan, out.tangents);
    if (!col.empty() && componentsOf(model, prim.attributes.at("COLOR_0")) == 3)
        for (size_t i = 0; i < n; ++i) col[4 * i + 3] = 1;  // RGB colours decode with a zero fourth component
    four(col, out.colors);

    counter.addStoredTriangles(mesh->num_faces(), what);
    out.triangles.reserve(mesh->num_faces());
    for (uint32_t f = 0; f < mesh->num_faces(); ++f) {
        const auto& face = mesh->face(draco::FaceIndex(f));
        std::array<uint32_t, 3> t{face[0].value(), face[1].value(), face[2].value()};
        for (uint32_t v : t)
            if (v >= n) invalid(what + ": Draco face index " + std::to_string(v) + " is out of range");
        out.triangles.push_back(t);
    }
    return out;
}

}  // namespace vantage::engine::gltf
