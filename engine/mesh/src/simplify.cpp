// meshoptimizer's QEM simplification, and compaction to the vertices still used.
#include "vantage/engine/mesh/simplify.hpp"

#include <meshoptimizer.h>

#include <sys/mman.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <mutex>

namespace vantage::engine {
namespace {

constexpr size_t kPreclusterFactor = 8;

/// meshoptimizer's scratch for a 556k-vertex mesh is tens of MB, freshly faulted in 4 KB pages
/// at every call; on a virtual machine that doubled the time of a first simplification. Large
/// blocks get transparent huge pages (as engine::LargeVector does). free() releases both kinds.
void* meshoptAllocate(size_t bytes) {
    constexpr size_t kHuge = size_t(2) << 20;
    if (bytes < 2 * kHuge) return std::malloc(bytes);
    const size_t rounded = (bytes + kHuge - 1) / kHuge * kHuge;
    void* p = std::aligned_alloc(kHuge, rounded);
    if (p) madvise(p, rounded, MADV_HUGEPAGE);
    return p;
}

void useHugePagesForMeshopt() {
    static std::once_flag once;  // meshoptimizer's allocator is process-wide: set it once
    std::call_once(once, [] { meshopt_setAllocator(meshoptAllocate, std::free); });
}

Simplified compact(const TriangleMesh& in, const std::vector<unsigned int>& indices) {
    Simplified out;
    std::vector<uint32_t> newIndex(in.positions.size(), UINT32_MAX);
    for (size_t i = 0; i + 2 < indices.size(); i += 3) {
        std::array<uint32_t, 3> t{};
        for (int k = 0; k < 3; ++k) {
            uint32_t v = indices[i + size_t(k)];
            if (newIndex[v] == UINT32_MAX) {
                newIndex[v] = uint32_t(out.mesh.positions.size());
                out.mesh.positions.push_back(in.positions[v]);
                out.sourceVertex.push_back(v);
            }
            t[size_t(k)] = newIndex[v];
        }
        if (t[0] != t[1] && t[1] != t[2] && t[0] != t[2]) out.mesh.triangles.push_back(t);
    }
    return out;
}

}  // namespace

Simplified simplify(const TriangleMesh& mesh, size_t targetVertices) {
    useHugePagesForMeshopt();
    std::vector<unsigned int> indices;
    indices.reserve(mesh.triangles.size() * 3);
    for (const auto& t : mesh.triangles) indices.insert(indices.end(), t.begin(), t.end());
    if (mesh.positions.size() <= targetVertices) return compact(mesh, indices);

    // Triangles per vertex of this mesh (about 2 when closed, fewer with borders and parts).
    const double ratio = double(targetVertices) / double(mesh.positions.size());
    size_t targetIndices = size_t(double(indices.size()) * ratio) / 3 * 3;
    const float* xyz = &mesh.positions[0].x;
    if (mesh.positions.size() > kPreclusterFactor * targetVertices) {
        // QEM's cost grows with the input (1.1 s for 1.1M triangles). Vertex clustering down to
        // kPreclusterFactor × the target costs a tenth of that and only merges detail far below
        // the working mesh's edge length; QEM then makes the working mesh from that, on a
        // vertex buffer of its own size.
        std::vector<unsigned int> clustered(indices.size());
        const size_t clusteredIndices = size_t(double(targetIndices) * kPreclusterFactor) / 3 * 3;
        size_t m = meshopt_simplifySloppy(clustered.data(), indices.data(), indices.size(), xyz, mesh.positions.size(),
                                          sizeof(Vec3f), clusteredIndices, 1.f, nullptr);
        clustered.resize(m);
        Simplified coarse = compact(mesh, clustered);
        if (coarse.mesh.positions.size() > targetVertices && coarse.mesh.positions.size() < mesh.positions.size() / 2) {
            Simplified s = simplify(coarse.mesh, targetVertices);
            for (uint32_t& v : s.sourceVertex) v = coarse.sourceVertex[v];
            return s;
        }
    }
    std::vector<unsigned int> out(indices.size());
    size_t n = meshopt_simplify(out.data(), indices.data(), indices.size(), xyz, mesh.positions.size(), sizeof(Vec3f),
                                targetIndices, /*target_error=*/1.f, /*options=*/0, nullptr);
    out.resize(n);
    Simplified s = compact(mesh, out);
    if (s.mesh.positions.size() > targetVertices + targetVertices / 4) {
        // Borders and many small parts stop QEM early; sloppy clustering always reaches the size.
        out.assign(indices.size(), 0);
        n = meshopt_simplifySloppy(out.data(), indices.data(), indices.size(), xyz, mesh.positions.size(),
                                   sizeof(Vec3f), targetIndices, 1.f, nullptr);
        out.resize(n);
        Simplified sloppy = compact(mesh, out);
        if (!sloppy.mesh.triangles.empty()) s = std::move(sloppy);
    }
    return s;
}

namespace {

uint64_t edgeKey(uint32_t a, uint32_t b) { return a < b ? uint64_t(a) << 32 | b : uint64_t(b) << 32 | a; }

double squaredLength(const std::vector<Vec3f>& p, uint64_t key) {
    const Vec3f d = p[size_t(key >> 32)] - p[size_t(key & 0xffffffffu)];
    return double(d.x) * d.x + double(d.y) * d.y + double(d.z) * d.z;
}

/// The triangles of `t` once the edges with a midpoint (mid[k] for edge t[k]–t[k+1], or
/// UINT32_MAX) are split; appended to `out` in t's winding.
void splitTriangle(const std::vector<Vec3f>& p, std::array<uint32_t, 3> t, const uint32_t mid[3],
                   std::vector<std::array<uint32_t, 3>>& out) {
    const int split = (mid[0] != UINT32_MAX) + (mid[1] != UINT32_MAX) + (mid[2] != UINT32_MAX);
    if (split == 0) {
        out.push_back(t);
    } else if (split == 3) {
        out.push_back({t[0], mid[0], mid[2]});
        out.push_back({mid[0], t[1], mid[1]});
        out.push_back({mid[2], mid[1], t[2]});
        out.push_back({mid[0], mid[1], mid[2]});
    } else if (split == 1) {
        const int k = mid[0] != UINT32_MAX ? 0 : mid[1] != UINT32_MAX ? 1 : 2;
        const uint32_t a = t[size_t(k)], b = t[size_t((k + 1) % 3)], c = t[size_t((k + 2) % 3)], m = mid[k];
        out.push_back({a, m, c});
        out.push_back({m, b, c});
    } else {
        // Edges k (a–b) and k + 1 (b–c) split, c–a not: the corner at b, and the quad
        // a, mab, mbc, c cut along its shorter diagonal.
        const int k = mid[0] == UINT32_MAX ? 1 : mid[1] == UINT32_MAX ? 2 : 0;
        const uint32_t a = t[size_t(k)], b = t[size_t((k + 1) % 3)], c = t[size_t((k + 2) % 3)];
        const uint32_t mab = mid[k], mbc = mid[(k + 1) % 3];
        out.push_back({mab, b, mbc});
        if (squaredLength(p, edgeKey(a, mbc)) <= squaredLength(p, edgeKey(mab, c))) {
            out.push_back({a, mab, mbc});
            out.push_back({a, mbc, c});
        } else {
            out.push_back({a, mab, c});
            out.push_back({mab, mbc, c});
        }
    }
}

}  // namespace

float evenEdgeLength(const TriangleMesh& mesh, size_t vertices) {
    double area = 0;
    for (const auto& t : mesh.triangles)
        area += 0.5 * double(length(cross(mesh.positions[t[1]] - mesh.positions[t[0]], mesh.positions[t[2]] - mesh.positions[t[0]])));
    if (vertices == 0 || !(area > 0)) return 0;
    return float(std::sqrt(2 * area / (std::sqrt(3.0) * double(vertices))));
}

Simplified refineLongEdges(Simplified s, float maxEdge, size_t maxVertices) {
    if (!(maxEdge > 0)) return s;
    const double limit = double(maxEdge) * maxEdge;
    auto& p = s.mesh.positions;
    for (int pass = 0; pass < 32; ++pass) {
        std::vector<uint64_t> edges;
        for (const auto& t : s.mesh.triangles)
            for (int k = 0; k < 3; ++k) {
                const uint64_t e = edgeKey(t[size_t(k)], t[size_t((k + 1) % 3)]);
                if (squaredLength(p, e) > limit) edges.push_back(e);
            }
        std::sort(edges.begin(), edges.end());
        edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
        if (edges.empty() || p.size() >= maxVertices) break;
        const bool last = p.size() + edges.size() > maxVertices;
        if (last) {  // the budget's worth of the longest (ties by key), then in key order again
            std::stable_sort(edges.begin(), edges.end(),
                             [&](uint64_t a, uint64_t b) { return squaredLength(p, a) > squaredLength(p, b); });
            edges.resize(maxVertices - p.size());
            std::sort(edges.begin(), edges.end());
        }
        std::vector<uint32_t> midpoint(edges.size());
        for (size_t i = 0; i < edges.size(); ++i) {
            const auto a = uint32_t(edges[i] >> 32), b = uint32_t(edges[i] & 0xffffffffu);
            midpoint[i] = uint32_t(p.size());
            p.push_back((p[a] + p[b]) * 0.5f);
            s.sourceVertex.push_back(s.sourceVertex[a]);
        }
        auto midOf = [&](uint32_t a, uint32_t b) {
            const auto it = std::lower_bound(edges.begin(), edges.end(), edgeKey(a, b));
            return it != edges.end() && *it == edgeKey(a, b) ? midpoint[size_t(it - edges.begin())] : UINT32_MAX;
        };
        std::vector<std::array<uint32_t, 3>> triangles;
        triangles.reserve(s.mesh.triangles.size() * 2);
        for (const auto& t : s.mesh.triangles) {
            const uint32_t mid[3] = {midOf(t[0], t[1]), midOf(t[1], t[2]), midOf(t[2], t[0])};
            splitTriangle(p, t, mid, triangles);
        }
        s.mesh.triangles = std::move(triangles);
        if (last) break;
    }
    return s;
}

}  // namespace vantage::engine
