// Scene counts.
#include "vantage/engine/core/scene.hpp"

namespace vantage::engine {

const char* modelFormatName(ModelFormat f) {
    switch (f) {
        case ModelFormat::Gltf: return "gltf";
        case ModelFormat::Glb: return "glb";
        case ModelFormat::Obj: return "obj";
        case ModelFormat::Stl: return "stl";
        case ModelFormat::Ply: return "ply";
        case ModelFormat::Off: return "off";
        case ModelFormat::ThreeMf: return "3mf";
    }
    return "unknown";
}

size_t Scene::primitiveCount() const {
    size_t n = 0;
    for (const auto& m : meshes) n += m.primitives.size();
    return n;
}

size_t Scene::storedTriangleCount() const {
    size_t n = 0;
    for (const auto& m : meshes)
        for (const auto& p : m.primitives) n += p.triangles.size();
    return n;
}

size_t Scene::storedVertexCount() const {
    size_t n = 0;
    for (const auto& m : meshes)
        for (const auto& p : m.primitives) n += p.positions.size();
    return n;
}

size_t Scene::worldTriangleCount() const {
    size_t n = 0;
    for (const auto& inst : instances)
        for (const auto& p : meshes[size_t(inst.mesh)].primitives) n += p.triangles.size();
    return n;
}

size_t Scene::worldPointCount() const {
    size_t n = 0;
    for (const auto& inst : instances)
        for (const auto& p : meshes[size_t(inst.mesh)].primitives)
            if (p.points) n += p.positions.size();
    return n;
}

}  // namespace vantage::engine
