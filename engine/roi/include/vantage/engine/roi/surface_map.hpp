// Carrying per-vertex values from one mesh to points near its surface: the closest surface
// point, barycentric, not the nearest vertex.
#pragma once

#include "vantage/engine/mesh/mesh.hpp"

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

namespace vantage::engine {

/// Where a point lands on a mesh: a triangle and barycentric weights of its corners.
struct SurfacePoint {
    uint32_t triangle = 0;
    std::array<float, 3> weight{1, 0, 0};
};

/// Closest-point queries on a mesh, through an Embree BVH and its point queries. The mesh
/// must outlive the locator.
class SurfaceLocator {
  public:
    explicit SurfaceLocator(const TriangleMesh&);
    ~SurfaceLocator();
    SurfaceLocator(const SurfaceLocator&) = delete;
    SurfaceLocator& operator=(const SurfaceLocator&) = delete;
    /// The closest surface point; ties go to the lowest triangle index (deterministic). A hint,
    /// a triangle likely to be close, only makes the search faster.
    SurfacePoint closest(Vec3f, uint32_t hint = UINT32_MAX) const;
    /// The closest surface point of each point (in parallel).
    std::vector<SurfacePoint> locate(const std::vector<Vec3f>& points) const;
    /// Per-vertex `values` of the mesh at located points.
    std::vector<float> interpolate(const std::vector<float>& values, const std::vector<SurfacePoint>& at) const;
    /// locate + interpolate, for one set of values.
    std::vector<float> transfer(const std::vector<float>& values, const std::vector<Vec3f>& points) const;

  private:
    struct Bvh;
    const TriangleMesh& mesh_;
    std::unique_ptr<Bvh> bvh_;
};

}  // namespace vantage::engine
