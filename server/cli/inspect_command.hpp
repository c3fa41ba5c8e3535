// `vantage inspect`: what a model loads into, as JSON.
#pragma once

#include "vantage/engine/mesh/prepare.hpp"
#include "vantage/engine/core/scene.hpp"

#include <string>

namespace vantage::cli {

/// The inspect JSON of DESIGN.md: format, counts, bounds, bounding sphere, cameras, warnings.
std::string inspectJson(const engine::Scene&, const engine::Surface&);

}  // namespace vantage::cli
