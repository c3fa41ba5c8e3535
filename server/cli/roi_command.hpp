// `vantage roi`: interest per welded vertex as JSON, and as a coloured PLY.
#pragma once

#include "vantage/engine/mesh/prepare.hpp"
#include "vantage/engine/roi/roi.hpp"

#include <string>

namespace vantage::cli {

/// The roi JSON of DESIGN.md: positions, interest, distinctness, extremity, limb_like,
/// extreme_vertices, timings_ms.
std::string roiJson(const engine::Surface&, const engine::RoiResult&);

/// Binary little-endian PLY of the welded mesh with `interest` as a vertex property and as a
/// blue-to-red colour.
std::string roiPly(const engine::Surface&, const engine::RoiResult&);

}  // namespace vantage::cli
