// The spacing of a point cloud: how far apart its points lie locally, for the radius they are
// drawn with.
#pragma once

#include "vantage/engine/core/math.hpp"

#include <cstddef>
#include <vector>

namespace vantage::engine {

struct PointSpacingOptions {
    // k: the distance to the k-th nearest distinct neighbour. 4 is a square grid's spacing (its
    // 4 edge neighbours), and a hexagonal or cubic grid's too (6 at the spacing).
    int neighbours = 4;
    size_t maxSamples = 16384;  // points whose distance is measured, evenly strided; the median of these
    int maxRings = 8;           // grid rings searched around a sample before it counts as isolated
};

/// The median, over (an even stride of) the points, of the distance to each one's k-th nearest
/// distinct neighbour; points closer than 1e-6 of the bounding diagonal count as one. With
/// fewer than k others a point's farthest neighbour is used; 0 when there are not two distinct
/// points. A grid of cells sized for a surface's density (2 · diagonal / sqrt(#points)),
/// widened 4× while most samples find no neighbours within its rings. Deterministic.
float pointSpacing(const std::vector<Vec3f>& points, const PointSpacingOptions& = {});

/// pointSpacing(points), the same value, for a caller that has welded them already (prepare):
/// `welded` is weldPositions' output for the points at tolerance `weldedAt`. When that is not the
/// tolerance pointSpacing welds at (1e-6 of the finite points' box diagonal, in double), or a
/// point is not finite, it welds them itself.
float pointSpacing(const std::vector<Vec3f>& points, const std::vector<Vec3f>& welded, float weldedAt,
                   const PointSpacingOptions& = {});

}  // namespace vantage::engine
