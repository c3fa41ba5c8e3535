// Viewpoint selection on every model under ../shared/models (or the folder given): the time of
// selectViews once interest is known, split into symmetry, visibility, selection and
// refinement, with the views found. bench_views [MODELS_DIR]
#include "shared_models.hpp"

#include "vantage/engine/roi/roi.hpp"
#include "vantage/engine/views/views.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <exception>
#include <vector>

namespace fs = std::filesystem;
using namespace vantage::engine;

int main(int argc, char** argv) {
    const fs::path root = argc > 1 ? fs::path(argv[1]) : vantage::bench::sharedModels();
    std::error_code ec;
    std::vector<fs::path> models;
    for (auto it = fs::recursive_directory_iterator(root, ec); !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
        const auto ext = it->path().extension().string();
        if (it->is_regular_file() && (ext == ".glb" || ext == ".gltf" || ext == ".obj")) models.push_back(it->path());
    }
    std::sort(models.begin(), models.end());
    std::printf("machine: %s\n", vantage::bench::machine().c_str());
    std::printf("%-44s %7s %8s %8s  %s\n", "model", "working", "roi ms", "views ms", "split (ms) and views");
    std::vector<double> times;
    for (const auto& path : models) {
        std::string name = fs::relative(path, root).string();
        try {
            Surface s = vantage::bench::loadSurface(path);
            auto t0 = std::chrono::steady_clock::now();
            RoiResult roi = computeRoi(s);
            auto t1 = std::chrono::steady_clock::now();
            ViewResult v = selectViews(s, roi);
            auto t2 = std::chrono::steady_clock::now();
            double viewsMs = std::chrono::duration<double, std::milli>(t2 - t1).count();
            times.push_back(viewsMs);
            std::printf("%-44s %7zu %8.0f %8.1f ", name.c_str(), roi.working.mesh.positions.size(),
                        std::chrono::duration<double, std::milli>(t1 - t0).count(), viewsMs);
            for (const char* stage : {"symmetry", "visibility", "selection", "refinement"})
                std::printf(" %s=%.1f", stage, v.timingsMs[stage]);
            std::printf("  planes=%zu views:", v.symmetryPlanes.size());
            for (const auto& view : v.views)
                std::printf(" (az %.0f el %.0f g %.2f)", view.azimuthDeg, view.elevationDeg, view.interestGain);
            std::printf(" covered=%.2f\n", v.coveredInterest);
        } catch (const std::exception& e) {
            std::printf("%-44s failed: %s\n", name.c_str(), e.what());
        }
        std::fflush(stdout);
    }
    if (!times.empty()) {
        std::sort(times.begin(), times.end());
        std::printf("views: %zu models, median %.1f ms, max %.1f ms\n", times.size(), times[times.size() / 2], times.back());
    }
    return 0;
}
