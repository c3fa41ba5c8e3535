// `vantage views`: the chosen viewpoints as JSON.
#pragma once

#include "vantage/engine/views/views.hpp"

#include <string>

namespace vantage::cli {

/// The views JSON of DESIGN.md (center, radius, up, views with rank, direction, position,
/// azimuth_deg, elevation_deg and interest_gain, covered_interest, symmetry_planes, timings_ms),
/// extended as the README lists: up_estimate, front, front_lean, flat_faces, picture, hedged_up, and each
/// view's candidate_gain.
std::string viewsJson(const engine::ViewResult&);

}  // namespace vantage::cli
