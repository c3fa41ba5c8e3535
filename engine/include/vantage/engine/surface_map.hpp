// Carrying per-vertex values from one mesh to points near its surface: the closest surface
// point, barycentric, not the nearest vertex.
#pragma once

#include "vantage/engine/mesh.hpp"

#include <array>
#include <cstdint>
#include <unordered_map>
#include <vector>

namespace vantage::engine {

/// Where a point lands on a mesh: a triangle and barycentric weights of its corners.
struct SurfacePoint {
    uint32_t triangle = 0;
    std::array<float, 3> weight{1, 0, 0};
};

/// A uniform grid over a mesh's triangles for closest-point queries.
class SurfaceLocator {
  public:
    explicit SurfaceLocator(const TriangleMesh&);
    SurfacePoint closest(Vec3f) const;
    /// The value at each point, interpolated from per-vertex `values` of the mesh.
    std::vector<float> transfer(const std::vector<float>& values, const std::vector<Vec3f>& points) const;

  private:
    const TriangleMesh& mesh_;
    float cell_ = 1;
    Vec3f origin_;
    std::array<int, 3> dims_{1, 1, 1};
    std::vector<uint32_t> cellStart_, cellTriangles_;  // CSR over cells
};

}  // namespace vantage::engine
