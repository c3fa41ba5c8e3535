// One thumbnail request, offline or in a worker: load → prepare → regions of interest → views →
// render → encode, with progress per stage and cancellation between (and inside) stages.
#pragma once

#include "vantage/api/options.hpp"
#include "vantage/api/result.hpp"
#include "vantage/engine/load/file_set.hpp"
#include "vantage/engine/load/limits.hpp"
#include "vantage/render/render.hpp"

#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace vantage::server {

struct PipelineSettings {
    engine::LoadLimits load;
    size_t roiMaxVertices = 4000;
    int maxPathLength = 8;
    std::shared_ptr<const render::EnvironmentMap> environmentMap;  // null: the studio lights
    bool shadowCatcher = false;
    // Non-empty: these directions (centre to camera) are rendered instead of the chosen views',
    // which are still selected (their stages timed as ever). The offline `thumbnail
    // --directions`, so that two builds render the same cameras (bench/compare_baseline).
    std::vector<engine::Vec3f> viewDirections;
};

/// A small model for warming a process up, as OBJ text: a sphere of about 1,100 vertices with
/// one bump (every stage has work: a region of interest, views, shading).
std::string warmUpModelObj();

/// Called with the stage being entered and the job's overall progress in [0, 1].
using ProgressFn = std::function<void(std::string_view stage, float progress)>;

/// Throws engine::Error (its code is the API's error code); Cancelled when `cancel` is set.
api::ThumbnailResult runPipeline(const engine::FileSet&, const std::string& entry, const std::string& sha256,
                                 const api::ThumbnailOptions&, const PipelineSettings&,
                                 const std::atomic<bool>* cancel = nullptr, const ProgressFn& = {});

}  // namespace vantage::server
