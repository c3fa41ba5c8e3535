// The world-space welded surface: instances expanded, vertices welded, normals, components,
// bounds and the tight bounding sphere.
#include "vantage/engine/prepare.hpp"

#include "vantage/engine/error.hpp"

#include <cmath>
#include <cstring>
#include <unordered_map>

namespace vantage::engine {
namespace {

struct CellHash {
    size_t operator()(const std::array<int64_t, 3>& c) const {
        return size_t(c[0] * 73856093) ^ size_t(c[1] * 19349663) ^ size_t(c[2] * 83492791);
    }
};

}  // namespace

std::vector<uint32_t> weldPositions(const std::vector<Vec3f>& positions, float tolerance, std::vector<Vec3f>& welded) {
    welded.clear();
    std::vector<uint32_t> of(positions.size());
    if (!(tolerance > 0)) {
        // Exact equality only.
        struct PosHash {
            size_t operator()(const Vec3f& p) const {
                auto bits = [](float f) { uint32_t u; std::memcpy(&u, &f, 4); return size_t(u); };
                return bits(p.x) * 73856093u ^ bits(p.y) * 19349663u ^ bits(p.z) * 83492791u;
            }
        };
        std::unordered_map<Vec3f, uint32_t, PosHash> index;
        for (size_t i = 0; i < positions.size(); ++i) {
            auto [it, added] = index.try_emplace(positions[i], uint32_t(welded.size()));
            if (added) welded.push_back(positions[i]);
            of[i] = it->second;
        }
        return of;
    }
    // A grid of cells the size of the tolerance: a match lies in one of the 27 cells around.
    const double inv = 1.0 / double(tolerance);
    const double tol2 = double(tolerance) * double(tolerance);
    std::unordered_map<std::array<int64_t, 3>, std::vector<uint32_t>, CellHash> grid;
    grid.reserve(positions.size());
    for (size_t i = 0; i < positions.size(); ++i) {
        const Vec3f& p = positions[i];
        std::array<int64_t, 3> cell{int64_t(std::floor(p.x * inv)), int64_t(std::floor(p.y * inv)),
                                    int64_t(std::floor(p.z * inv))};
        uint32_t match = UINT32_MAX;
        for (int dx = -1; dx <= 1 && match == UINT32_MAX; ++dx)
            for (int dy = -1; dy <= 1 && match == UINT32_MAX; ++dy)
                for (int dz = -1; dz <= 1 && match == UINT32_MAX; ++dz) {
                    auto it = grid.find({cell[0] + dx, cell[1] + dy, cell[2] + dz});
                    if (it == grid.end()) continue;
                    for (uint32_t w : it->second) {
                        Vec3f d = welded[w] - p;
                        if (double(d.x) * d.x + double(d.y) * d.y + double(d.z) * d.z <= tol2) {
                            match = w;
                            break;
                        }
                    }
                }
        if (match == UINT32_MAX) {
            match = uint32_t(welded.size());
            welded.push_back(p);
            grid[cell].push_back(match);
        }
        of[i] = match;
    }
    return of;
}

Surface prepare(const Scene& scene, const PrepareOptions& options) {
    Surface s;
    std::vector<Vec3f> world;
    std::vector<std::array<uint32_t, 3>> triangles;
    size_t nVertices = 0, nTriangles = 0;
    for (const auto& inst : scene.instances)
        for (const auto& prim : scene.meshes[size_t(inst.mesh)].primitives) {
            nVertices += prim.positions.size();
            nTriangles += prim.triangles.size();
        }
    if (nTriangles == 0) throw Error(ErrorCode::Unprocessable, "the model has no triangles");
    world.reserve(nVertices);
    triangles.reserve(nTriangles);
    Bounds3f inputBounds;
    for (const auto& inst : scene.instances)
        for (const auto& prim : scene.meshes[size_t(inst.mesh)].primitives) {
            const uint32_t base = uint32_t(world.size());
            for (const auto& p : prim.positions) {
                Vec3f w = transformPoint(inst.transform, p);
                if (!isFinite(w)) throw Error(ErrorCode::InvalidInput, "a vertex is not finite in world space");
                world.push_back(w);
                inputBounds.add(w);
            }
            for (auto t : prim.triangles) {
                if (inst.flipsWinding) std::swap(t[1], t[2]);
                triangles.push_back({base + t[0], base + t[1], base + t[2]});
            }
        }
    s.inputVertices = world.size();

    const float diagonal = length(inputBounds.diagonal());
    std::vector<Vec3f> welded;
    std::vector<uint32_t> weldedOf = weldPositions(world, options.weldTolerance * diagonal, welded);

    // Keep only triangles that are still triangles, and only the vertices they use.
    std::vector<uint32_t> compact(welded.size(), UINT32_MAX);
    for (const auto& t : triangles) {
        uint32_t a = weldedOf[t[0]], b = weldedOf[t[1]], c = weldedOf[t[2]];
        if (a == b || b == c || a == c) continue;
        for (uint32_t* v : {&a, &b, &c}) {
            if (compact[*v] == UINT32_MAX) {
                compact[*v] = uint32_t(s.mesh.positions.size());
                s.mesh.positions.push_back(welded[*v]);
            }
            *v = compact[*v];
        }
        s.mesh.triangles.push_back({a, b, c});
    }
    if (s.mesh.triangles.empty()) throw Error(ErrorCode::Unprocessable, "every triangle of the model is degenerate");
    s.weldedOf.resize(weldedOf.size());
    for (size_t i = 0; i < weldedOf.size(); ++i) s.weldedOf[i] = compact[weldedOf[i]];

    for (const auto& p : s.mesh.positions) s.bounds.add(p);
    s.normals = areaWeightedNormals(s.mesh);
    s.components = connectedComponents(s.mesh);
    s.boundingSphere = minimalBoundingSphere(s.mesh.positions);
    return s;
}

}  // namespace vantage::engine
