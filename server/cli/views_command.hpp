// `vantage views`: the chosen viewpoints as JSON.
#pragma once

#include "vantage/engine/views/views.hpp"

#include <string>

namespace vantage::cli {

/// The views JSON of DESIGN.md: center, radius, up, views (rank, direction, position,
/// azimuth_deg, elevation_deg, interest_gain), covered_interest, symmetry_planes, timings_ms.
std::string viewsJson(const engine::ViewResult&);

}  // namespace vantage::cli
