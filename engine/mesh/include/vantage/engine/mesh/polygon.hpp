// Triangulating one planar-ish polygon (OBJ n-gons, concave ones included).
#pragma once

#include "vantage/engine/core/math.hpp"

#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace vantage::engine {

/// Ear clipping in the polygon's best-fit plane (Newell normal). Returns triangles as indices
/// into `corners` (#corners − 2 of them for a simple polygon, in the polygon's winding). Falls
/// back to a fan for polygons that are not simple.
std::vector<std::array<uint32_t, 3>> triangulatePolygon(std::span<const Vec3f> corners);

}  // namespace vantage::engine
