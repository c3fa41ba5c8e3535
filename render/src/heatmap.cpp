#include "vantage/render/heatmap.hpp"

#include "vantage/render/render.hpp"

#include <algorithm>
#include <cmath>

namespace vantage::render {

std::array<uint8_t, 3> heatColor(float t) {
    t = std::clamp(std::isfinite(t) ? t : 0.f, 0.f, 1.f);
    const float stops[5][3] = {{0, 0, 1}, {0, 1, 1}, {0, 1, 0}, {1, 1, 0}, {1, 0, 0}};
    float x = t * 4;
    int i = std::min(3, int(x));
    float f = x - float(i);
    std::array<uint8_t, 3> c{};
    for (int k = 0; k < 3; ++k) c[size_t(k)] = uint8_t(std::lround(255 * (stops[i][k] * (1 - f) + stops[i + 1][k] * f)));
    return c;
}

engine::Scene heatmapScene(const engine::Surface& s, const std::vector<float>& interest) {
    engine::Scene scene;
    engine::Primitive p;
    p.positions = s.mesh.positions;
    p.normals = s.normals;
    p.triangles = s.mesh.triangles;
    p.colors.resize(p.positions.size());
    for (size_t v = 0; v < p.colors.size(); ++v) {
        auto c = heatColor(v < interest.size() ? interest[v] : 0.f);
        p.colors[v] = {srgbToLinear(float(c[0]) / 255), srgbToLinear(float(c[1]) / 255), srgbToLinear(float(c[2]) / 255), 1};
    }
    p.material = 0;
    engine::Material m;
    m.name = "heatmap";
    m.metallicFactor = 0;
    m.roughnessFactor = 0.7f;
    m.doubleSided = true;
    scene.materials.push_back(m);
    engine::Mesh mesh;
    mesh.name = "interest";
    mesh.primitives.push_back(std::move(p));
    scene.meshes.push_back(std::move(mesh));
    engine::Instance inst;
    inst.mesh = 0;
    scene.instances.push_back(inst);
    return scene;
}

}  // namespace vantage::render
