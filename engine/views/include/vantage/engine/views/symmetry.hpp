// Reflective symmetry planes of a mesh (§4: zero the interest on one side of each, so no two
// chosen views are mirror images).
#pragma once

#include "vantage/engine/core/math.hpp"
#include "vantage/engine/mesh/mesh.hpp"

#include <vector>

namespace vantage::engine {

/// What a symmetry plane does to the selection. The paper zeroes the interest on one side
/// (ZeroFarSide). That also halves every feature lying on the plane, a face or a car's bonnet,
/// and tilts the first view off it (a sphere with one bump is symmetric in every plane through
/// the bump: its view lands 30° off); so the default credits mirrors instead: a chosen view
/// counts as seeing the mirror image of what it sees, so its mirror view adds nothing (Eq. 9)
/// and is never chosen, and a view on the far side is swapped for its mirror image.
enum class SymmetryHandling { CreditMirrors, ZeroFarSide };

struct SymmetryOptions {
    bool enabled = true;
    SymmetryHandling handling = SymmetryHandling::CreditMirrors;
    // A plane is accepted when the root-mean-square distance from reflected surface samples to
    // the surface is below this, relative to the bounding radius.
    float tolerance = 0.015f;
    int samples = 1024;    // area-uniform surface samples (fixed seed)
    int maxPlanes = 3;     // the best-scoring planes, at least `minAngleDeg` apart
    float minAngleDeg = 10.f;
};

/// The plane dot(normal, x) = offset; `score` is the RMS reflected-sample distance / radius.
struct SymmetryPlane {
    Vec3f normal;
    float offset = 0;
    float score = 0;
};

/// Planes through the area centroid: the principal axes, their pairwise and triple
/// combinations and the coordinate axes, each refined by a small local search of its normal;
/// the accepted ones best first.
std::vector<SymmetryPlane> detectSymmetryPlanes(const TriangleMesh&, float radius, const SymmetryOptions& = {});

/// Orients each plane's normal towards the side that is kept: towards `front` (glTF's +Z),
/// else `up`, else their cross product, by the first with a clear component.
void orientTowardsViewer(std::vector<SymmetryPlane>&, Vec3f front, Vec3f up);

/// For each vertex of `mesh`, the vertex nearest to its reflection in `plane`.
std::vector<uint32_t> mirrorVertices(const TriangleMesh& mesh, const SymmetryPlane& plane);

/// Interest with the far side of every plane zeroed (points within `band` of a plane keep theirs).
std::vector<float> keepOneSide(const std::vector<Vec3f>& points, std::vector<float> interest,
                               const std::vector<SymmetryPlane>&, float band);

}  // namespace vantage::engine
