// meshoptimizer's QEM simplification, and compaction to the vertices still used.
#include "vantage/engine/mesh/simplify.hpp"

#include <meshoptimizer.h>

#include <sys/mman.h>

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

}  // namespace vantage::engine
