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

}  // namespace vantage::engine
