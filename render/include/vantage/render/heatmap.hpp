// The regions of interest as a picture (the left image of the paper's Figure 1): the welded
// surface coloured blue (0) to red (1) by interest, as a scene the renderer draws.
#pragma once

#include "vantage/engine/mesh/prepare.hpp"
#include "vantage/engine/core/scene.hpp"

#include <array>
#include <cstdint>
#include <vector>

namespace vantage::render {

/// Blue (0) → cyan → green → yellow → red (1), 8-bit sRGB.
std::array<uint8_t, 3> heatColor(float t);

/// One mesh of the surface with per-vertex colours from `interest` on a matte white material.
engine::Scene heatmapScene(const engine::Surface&, const std::vector<float>& interest);

}  // namespace vantage::render
