// Load and load + prepare time for every model in ../shared/models (or the folder given by
// VANTAGE_SHARED_MODELS), one row each: bench_load [--benchmark_* flags].
#include "vantage/engine/core/error.hpp"
#include "vantage/engine/load/load.hpp"
#include "vantage/engine/mesh/prepare.hpp"

#include <benchmark/benchmark.h>

#include <filesystem>
#include <fstream>
#include <iostream>

namespace fs = std::filesystem;
using namespace vantage::engine;

namespace {

/// The model's folder read into memory first, so the figures are parsing, not disk.
MemoryFileSet readFolder(const fs::path& dir) {
    MemoryFileSet files;
    for (const auto& e : fs::directory_iterator(dir)) {
        if (!e.is_regular_file() || e.file_size() > (256u << 20)) continue;
        std::ifstream in(e.path(), std::ios::binary);
        files.add(e.path().filename().string(), std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), {}));
    }
    return files;
}

void registerModel(const fs::path& root, const fs::path& model) {
    auto files = std::make_shared<MemoryFileSet>(readFolder(model.parent_path()));
    std::string name = fs::relative(model, root).string();
    std::string file = model.filename().string();
    benchmark::RegisterBenchmark(("load/" + name).c_str(), [files, file](benchmark::State& state) {
        size_t triangles = 0;
        for (auto _ : state) {
            Scene s = loadScene(*files, file);
            triangles = s.worldTriangleCount();
            benchmark::DoNotOptimize(s);
        }
        state.counters["triangles"] = double(triangles);
    })->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("load+prepare/" + name).c_str(), [files, file](benchmark::State& state) {
        size_t welded = 0;
        for (auto _ : state) {
            Scene s = loadScene(*files, file);
            try {
                Surface surf = prepare(s);
                welded = surf.mesh.positions.size();
            } catch (const Error&) {
            }
        }
        state.counters["welded_vertices"] = double(welded);
    })->Unit(benchmark::kMillisecond);
}

}  // namespace

int main(int argc, char** argv) {
    fs::path root = std::getenv("VANTAGE_SHARED_MODELS") ? fs::path(std::getenv("VANTAGE_SHARED_MODELS"))
                                                          : fs::path(VANTAGE_SOURCE_DIR) / ".." / "shared" / "models";
    if (!fs::exists(root)) {
        std::cerr << "bench_load: no models at " << root << "\n";
        return 1;
    }
    std::vector<fs::path> models;
    for (const auto& e : fs::recursive_directory_iterator(root)) {
        auto ext = e.path().extension();
        if (e.is_regular_file() && (ext == ".glb" || ext == ".gltf" || ext == ".obj")) models.push_back(e.path());
    }
    std::sort(models.begin(), models.end());
    for (const auto& m : models) registerModel(root, m);
    benchmark::Initialize(&argc, argv);
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
