// Shape extremities (§2.2): MDS of the geodesic matrix, its convex hull, the limb test, and
// the extreme vertices of Eq. 4.
#pragma once

#include "vantage/engine/roi/geodesic.hpp"
#include "vantage/engine/mesh/mesh.hpp"

#include <array>
#include <cstdint>
#include <vector>

namespace vantage::engine {

/// Classical MDS of a distance matrix to 3-D: the top three eigenpairs of −½ J D² J by an
/// iterative eigensolver (Spectra), never a dense decomposition. #V points. Above `landmarks`
/// vertices it is landmark MDS: the eigenproblem of that many farthest-point landmarks, every
/// vertex placed from its distances to them (0: all vertices are landmarks).
std::vector<Vec3f> classicalMds(const DistanceMatrix&, size_t landmarks = 512);

struct Hull {
    double volume = 0;
    std::vector<uint32_t> vertices;  // indices of the input points on the hull
    std::vector<std::array<double, 4>> planes;  // facets: unit outward normal, offset (n·p + offset ≤ 0 inside)
    std::vector<double> areas;                  // of each facet, in the order of planes
};

/// For each local maximum of f over the graph (`ring`: each vertex's neighbours), its persistence
/// in the superlevel-set filtration: how far f falls from it before its region joins a region
/// with a higher maximum. Infinite for the highest maximum of each connected part, 0 for
/// vertices that are no maximum. Union-find over the vertices from the highest f down (ties
/// by index); at each merge the region with the lower peak dies.
std::vector<double> maximumPersistence(const std::vector<double>& f, const std::vector<std::vector<uint32_t>>& ring);

/// How far a point lies inside the hull (0 on or outside it; infinite for no hull).
double hullDepth(const Hull&, Vec3f);
/// Convex hull with Qhull (its reentrant C API); volume 0 and no vertices for flat sets.
Hull convexHull(const std::vector<Vec3f>&);

/// Volume enclosed by a mesh that need not be closed: the surface is voxelised (`resolution`
/// voxels along the longest side), closed morphologically by `closing` voxels so that holes up to
/// about twice that do not leak, the outside flood-filled from the border, and every voxel not
/// reached counts, shell voxels by half. For a closed mesh this approaches the divergence-theorem
/// volume; for one with small holes it is the volume the holes' rims enclose.
double enclosedVolume(const TriangleMesh&, int resolution = 64, int closing = 2);

/// Eq. 4: vertices whose summed geodesic distance exceeds that of every 1-ring neighbour and the
/// mesh's mean (a prominence condition the paper leaves implicit), and that lie on the hull of
/// the MDS points. With `neighbourhood` > 0 the maximum must also hold over that normalised
/// geodesic radius, and "on the hull" means within half of it of the hull's surface, so the
/// result does not depend on how finely the mesh is sampled. A tip must also be prominent: its
/// mean geodesic distance must fall by minProminence (normalised) before its region of the
/// mesh joins one with a higher tip (its persistence), so a bump on a limb is not a second tip.
std::vector<uint32_t> extremeVertices(const TriangleMesh&, const DistanceMatrix&, const std::vector<Vec3f>& mds,
                                      const Hull& mdsHull, float neighbourhood = 0, float minProminence = 0);

}  // namespace vantage::engine
