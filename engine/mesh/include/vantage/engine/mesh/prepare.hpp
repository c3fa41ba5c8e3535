// `prepare`: the world-space surface the engine's algorithms work on.
#pragma once

#include "vantage/engine/mesh/mesh.hpp"
#include "vantage/engine/core/scene.hpp"

namespace vantage::engine {

struct PrepareOptions {
    float weldTolerance = 1e-6f;  // relative to the bounding box diagonal
};

/// All instances expanded into one welded mesh, with the facts the later stages need. A point
/// cloud (a scene of point sets only) gives its distinct world points as `mesh.positions`, no
/// triangles, no normals and no components (count 0).
struct Surface {
    TriangleMesh mesh;               // welded world positions; degenerate triangles dropped
    std::vector<Vec3f> normals;      // #V, area-weighted; empty for a point cloud
    Components components;           // over the welded mesh
    Bounds3f bounds;
    Sphere boundingSphere;           // the smallest enclosing sphere
    size_t inputVertices = 0;        // world vertices before welding (instances expanded)
    std::vector<uint32_t> weldedOf;  // #inputVertices: welded vertex of each input vertex
    // A point cloud's spacing in world units (pointSpacing of its world points), which the
    // renderer sizes its spheres by (render::SceneFacts); 0 for a mesh.
    float pointSpacing = 0;
    /// Points and no surface: nothing for the regions of interest, views from the camera prior.
    bool isPointCloud() const { return mesh.triangles.empty() && !mesh.positions.empty(); }
};

/// Scales the world (instance transforms, camera positions) about the origin so that the
/// bounding box's diagonal becomes 1 when it lies outside [minDiagonal, maxDiagonal]: a model
/// at 1e-38 or 1e30 units is framed and rendered like any other. Returns the factor (1: as it was).
double normalizeScale(Scene&, double minDiagonal = 1e-4, double maxDiagonal = 1e7);

/// Throws Unprocessable when the scene has no triangles, or none with an area; a scene of point
/// sets only is a point cloud, Unprocessable when its points are not at two distinct places.
Surface prepare(const Scene&, const PrepareOptions& = {});

/// Merges vertices closer than `tolerance` (absolute); returns, per input vertex, its welded
/// index. Deterministic: the first vertex of a cluster (in input order) is its representative.
std::vector<uint32_t> weldPositions(const std::vector<Vec3f>& positions, float tolerance,
                                    std::vector<Vec3f>& welded);

}  // namespace vantage::engine
