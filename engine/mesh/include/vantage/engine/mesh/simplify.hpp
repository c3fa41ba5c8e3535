// Quadric-error simplification with meshoptimizer, to the working sizes the ROI runs on.
#pragma once

#include "vantage/engine/mesh/mesh.hpp"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace vantage::engine {

/// A simplified mesh; sourceVertex maps each of its vertices to the input vertex it is (QEM
/// keeps positions: every output vertex is an input vertex).
struct Simplified {
    TriangleMesh mesh;
    std::vector<uint32_t> sourceVertex;  // #V of mesh
};

/// Simplifies to at most about `targetVertices` vertices (meshopt_simplify, then
/// meshopt_simplifySloppy when borders and thin parts keep the count far above the target).
/// A mesh already small enough is returned as it is.
Simplified simplify(const TriangleMesh&, size_t targetVertices);

/// The same surface sampled about evenly: every edge longer than `maxEdge` is split at its
/// midpoint, pass after pass (each triangle into 2, 3 or 4 by how many of its edges split, its
/// winding kept), the longest first when the next pass would pass `maxVertices`. A new vertex's
/// sourceVertex is its edge's first endpoint's. A cube of 8 vertices has 8 samples, all on its
/// corners; what is computed over the vertices (spin images, geodesic neighbourhoods) then
/// describes the triangulation rather than the surface.
Simplified refineLongEdges(Simplified, float maxEdge, size_t maxVertices);

/// The edge of an even (equilateral) triangulation of `mesh`'s area with `vertices` vertices:
/// about 2 triangles per vertex, so sqrt(2 · area / (√3 · vertices)).
float evenEdgeLength(const TriangleMesh& mesh, size_t vertices);

}  // namespace vantage::engine
