// The one indexed triangle mesh type the engine's algorithms take.
#pragma once

#include "vantage/engine/core/math.hpp"

#include <array>
#include <cstdint>
#include <vector>

namespace vantage::engine {

/// Indexed triangle mesh.
struct TriangleMesh {
    std::vector<Vec3f> positions;                    // #V
    std::vector<std::array<uint32_t, 3>> triangles;  // #F, indices into positions
};

/// Area-weighted vertex normals, #V unit vectors (a vertex of zero area gets +Y).
std::vector<Vec3f> areaWeightedNormals(const TriangleMesh&);

/// Connected components over shared vertices: #V labels in 0..count-1, numbered in order of
/// their smallest vertex.
struct Components {
    std::vector<uint32_t> label;  // #V
    size_t count = 0;
};
Components connectedComponents(const TriangleMesh&);

/// The open boundary: the edges only one triangle uses, grouped by shared vertices into loops
/// (boundaries that touch at a vertex make one loop). Loops in order of their smallest vertex,
/// each's vertices and edges sorted; an edge is (smaller vertex, larger).
struct BoundaryLoop {
    std::vector<uint32_t> vertices;
    std::vector<std::array<uint32_t, 2>> edges;
    double length = 0;
};
std::vector<BoundaryLoop> boundaryLoops(const TriangleMesh&);

/// Smallest enclosing sphere of the points (Welzl's algorithm, move-to-front, a fixed shuffle
/// so the result is deterministic); radius 0 around the origin for no points.
Sphere minimalBoundingSphere(const std::vector<Vec3f>& points);

}  // namespace vantage::engine
