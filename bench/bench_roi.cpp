// Regions of interest on the shared scans, 2CylinderEngine and a ~500k-vertex subdivided bunny:
// per-stage time and peak memory, one row per model, each model in a child process so that its
// peak is its own. bench_roi [--working-vertices N] [--compare M] (M: also run at M working
// vertices and print the Pearson correlation of the two interest fields on the same vertices).
// --repeat N: the median of N runs per model (times only; peak memory is of all of them), and
// the first run's time apart (first=), which includes the process's one-time set-up.
#include "vantage/engine/load/load.hpp"
#include "vantage/engine/mesh/prepare.hpp"
#include "vantage/engine/roi/roi.hpp"

#include "mesh_builders.hpp"  // the tests' mesh tools: subdivision, Pearson
#include "shared_models.hpp"

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <vector>

namespace fs = std::filesystem;
using namespace vantage::engine;

namespace {

/// Midpoint subdivision (each triangle into four) `rounds` times: 35k → ~560k vertices for two.
Surface subdivided(Surface s, int rounds) {
    vantage::test::subdivideMidpoints(s.mesh, rounds);
    s.normals = areaWeightedNormals(s.mesh);
    return s;
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

void runOne(const std::string& name, const fs::path& path, int subdivisions, size_t working, size_t compare, int repeat) {
    Surface s = vantage::bench::loadSurface(path);
    if (subdivisions) s = subdivided(std::move(s), subdivisions);
    RoiOptions o;
    o.maxWorkingVertices = working;
    // The median of `repeat` runs, total and per stage: a shared virtual machine is noisy.
    RoiResult r;
    std::vector<double> totals;
    std::map<std::string, std::vector<double>> stages;
    for (int k = 0; k < repeat; ++k) {
        auto t0 = std::chrono::steady_clock::now();
        r = computeRoi(s, o);
        totals.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
        for (const auto& [stage, ms] : r.timingsMs) stages[stage].push_back(ms);
    }
    for (auto& [stage, ms] : r.timingsMs) ms = median(stages[stage]);
    double total = median(totals);
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    std::printf("%-28s %8zu %8.0f %6.0f MB  limb=%d", name.c_str(), s.mesh.positions.size(), total,
                double(usage.ru_maxrss) / 1024.0, int(r.limbLike));
    // The process's first call pays its one-time set-up (thread pool, Embree, page faults);
    // a running service pays it once, at its warm-up.
    if (repeat > 1) std::printf("  first=%.0f", totals.front());
    for (const auto& [stage, ms] : r.timingsMs) std::printf("  %s=%.0f", stage.c_str(), ms);
    if (compare) {
        o.maxWorkingVertices = compare;
        RoiResult big = computeRoi(s, o);
        std::printf("  pearson(%zu vs %zu)=%.3f (distinctness %.3f, association %.3f, extremity %.3f; extremes %zu vs %zu)", working,
                    compare, vantage::test::pearson(r.interest, big.interest),
                    vantage::test::pearson(r.distinctness, big.distinctness),
                    vantage::test::pearson(r.association, big.association), vantage::test::pearson(r.extremity, big.extremity),
                    r.extremeVertices.size(), big.extremeVertices.size());
    }
    std::printf("\n");
    std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
    size_t working = RoiOptions{}.maxWorkingVertices, compare = 0;
    int repeat = 1;
    std::vector<std::string> only;
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--working-vertices") && i + 1 < argc) working = std::stoul(argv[++i]);
        else if (!std::strcmp(argv[i], "--compare") && i + 1 < argc) compare = std::stoul(argv[++i]);
        else if (!std::strcmp(argv[i], "--repeat") && i + 1 < argc) repeat = std::max(1, std::stoi(argv[++i]));
        else only.push_back(argv[i]);
    }
    const fs::path root = vantage::bench::sharedModels();
    struct Case {
        std::string name, path;
        int subdivisions;
    };
    std::vector<Case> cases = {{"stanford-bunny", "common-3d-test-models/stanford-bunny.obj", 0},
                               {"armadillo", "odedstein-meshes/armadillo.obj", 0},
                               {"cow", "common-3d-test-models/cow.obj", 0},
                               {"spot", "common-3d-test-models/spot/spot_triangulated.obj", 0},
                               {"2CylinderEngine", "assimp-test-models/2CylinderEngine/2CylinderEngine.glb", 0},
                               {"bunny-subdivided-x2", "common-3d-test-models/stanford-bunny.obj", 2}};
    std::printf("machine: %s\n", vantage::bench::machine().c_str());
    std::printf("%-28s %8s %8s %9s\n", "model", "vertices", "roi ms", "peak");
    for (const auto& c : cases) {
        if (!only.empty() && std::find(only.begin(), only.end(), c.name) == only.end()) continue;
        std::fflush(stdout);
        pid_t child = fork();
        if (child == 0) {
            runOne(c.name, root / c.path, c.subdivisions, working, compare, repeat);
            _exit(0);
        }
        int status = 0;
        waitpid(child, &status, 0);
        if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) std::printf("%-28s failed\n", c.name.c_str());
    }
    return 0;
}
