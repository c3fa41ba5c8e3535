// Load and load + prepare time for every model in ../shared/models (or the folder given by
// VANTAGE_SHARED_MODELS), one row each, and for generated large files of the mesh formats
// (a 1 M-triangle binary STL, a 1 M-vertex binary PLY grid, a 1 M-point binary PLY cloud, and
// the cloud's spacing alone, with its own weld; prepare measures it from its welded points, for
// the renderer's sphere radius, so the cloud's load+prepare row includes it):
// bench_load [--benchmark_* flags]. Each load row also counts heap_B_per_load, the bytes still
// allocated after a load per load (glibc's mallinfo2 across the row's timed loop, after one
// untimed load; 0 unless a loader leaks, give or take the allocator's caches over a few
// iterations: lib3mf 1.8.1 leaked 528 B per 3-entry 3MF before libzip_source_fix.cpp).
#include "vantage/engine/core/error.hpp"
#include "vantage/engine/load/load.hpp"
#include "vantage/engine/mesh/point_spacing.hpp"
#include "vantage/engine/mesh/prepare.hpp"

#include <benchmark/benchmark.h>

#include <malloc.h>

#include <cmath>
#include <cstring>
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

/// Bytes the heap holds in use now (small blocks and mmapped ones).
size_t heapInUse() {
    const struct mallinfo2 m = mallinfo2();
    return m.uordblks + m.hblkhd;
}

template <typename T>
void put(std::string& out, T v) {
    out.append(reinterpret_cast<const char*>(&v), sizeof(T));
}

/// A binary STL of `n` triangles: a wavy strip, so that prepare welds its shared corners.
std::string generatedStl(size_t n) {
    std::string out(80, '\0');
    put<uint32_t>(out, uint32_t(n));
    const size_t columns = 1000;
    for (size_t t = 0; t < n; ++t) {
        size_t q = t / 2, i = q % columns, j = q / columns;
        auto z = [](size_t a, size_t b) { return 0.1f * std::sin(float(a) * 0.05f) * std::cos(float(b) * 0.05f); };
        float x0 = float(i), x1 = float(i + 1), y0 = float(j), y1 = float(j + 1);
        float v[3][3] = {{x0, y0, z(i, j)}, {x1, y0, z(i + 1, j)}, {x1, y1, z(i + 1, j + 1)}};
        if (t % 2) v[1][0] = x1, v[1][1] = y1, v[1][2] = z(i + 1, j + 1), v[2][0] = x0, v[2][1] = y1, v[2][2] = z(i, j + 1);
        for (int k = 0; k < 3; ++k) put<float>(out, 0.f);
        for (auto& p : v)
            for (float c : p) put<float>(out, c);
        put<uint16_t>(out, 0);
    }
    return out;
}

/// A binary little-endian PLY: side² vertices (x y z float, red green blue uchar) and, with
/// `faces`, the grid's 2 (side − 1)² triangles.
std::string generatedPly(size_t side, bool faces) {
    const size_t nv = side * side, nf = faces ? 2 * (side - 1) * (side - 1) : 0;
    std::string out = "ply\nformat binary_little_endian 1.0\nelement vertex " + std::to_string(nv) +
                      "\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\n"
                      "property uchar blue\nelement face " + std::to_string(nf) +
                      "\nproperty list uchar int vertex_indices\nend_header\n";
    for (size_t j = 0; j < side; ++j)
        for (size_t i = 0; i < side; ++i) {
            put<float>(out, float(i)), put<float>(out, float(j)), put<float>(out, 0.1f * std::sin(float(i + j) * 0.05f));
            put<uint8_t>(out, uint8_t(i)), put<uint8_t>(out, uint8_t(j)), put<uint8_t>(out, 128);
        }
    for (size_t j = 0; faces && j + 1 < side; ++j)
        for (size_t i = 0; i + 1 < side; ++i) {
            int32_t a = int32_t(j * side + i), b = a + 1, c = a + int32_t(side), d = c + 1;
            put<uint8_t>(out, 3), put<int32_t>(out, a), put<int32_t>(out, b), put<int32_t>(out, d);
            put<uint8_t>(out, 3), put<int32_t>(out, a), put<int32_t>(out, d), put<int32_t>(out, c);
        }
    return out;
}

void registerFiles(const std::string& name, std::shared_ptr<MemoryFileSet> files, const std::string& file);

void registerGenerated() {
    auto one = [](const std::string& row, const std::string& file, std::string bytes) {
        auto files = std::make_shared<MemoryFileSet>();
        files->add(file, std::move(bytes));
        registerFiles(row, files, file);
    };
    one("generated/1M-triangles.binary.stl", "m.stl", generatedStl(1'000'000));
    one("generated/1M-vertices-grid.binary.ply", "m.ply", generatedPly(1000, true));
    one("generated/1M-points.binary.ply", "m.ply", generatedPly(1000, false));  // no faces: a point cloud
    MemoryFileSet cloudFile;
    cloudFile.add("m.ply", generatedPly(1000, false));
    auto cloud = std::make_shared<std::vector<Vec3f>>(loadScene(cloudFile, "m.ply").meshes.at(0).primitives.at(0).positions);
    benchmark::RegisterBenchmark("spacing/generated/1M-points.binary.ply", [cloud](benchmark::State& state) {
        float spacing = 0;
        for (auto _ : state) spacing = pointSpacing(*cloud);
        state.counters["spacing"] = double(spacing);
    })->Unit(benchmark::kMillisecond);
}

void registerModel(const fs::path& root, const fs::path& model) {
    // glTF and OBJ reference files beside them; the other formats are one file each.
    std::string ext = model.extension().string();
    auto files = std::make_shared<MemoryFileSet>();
    if (ext == ".gltf" || ext == ".glb" || ext == ".obj") {
        *files = readFolder(model.parent_path());
    } else {
        std::ifstream in(model, std::ios::binary);
        files->add(model.filename().string(), std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), {}));
    }
    registerFiles(fs::relative(model, root).string(), files, model.filename().string());
}

void registerFiles(const std::string& name, std::shared_ptr<MemoryFileSet> files, const std::string& file) {
    benchmark::RegisterBenchmark(("load/" + name).c_str(), [files, file](benchmark::State& state) {
        size_t triangles = 0;
        try {  // one load first, untimed: a library's first call keeps its lasting state
            benchmark::DoNotOptimize(loadScene(*files, file));
        } catch (const Error&) {
        }
        const size_t heapBefore = heapInUse();
        for (auto _ : state) {
            try {
                Scene s = loadScene(*files, file);
                triangles = s.worldTriangleCount();
                benchmark::DoNotOptimize(s);
            } catch (const Error& e) {  // the manifests' must-fail files
                state.SkipWithError(e.what());
                break;
            }
        }
        state.counters["triangles"] = double(triangles);
        state.counters["heap_B_per_load"] =
            state.iterations() ? (double(heapInUse()) - double(heapBefore)) / double(state.iterations()) : 0.0;
    })->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("load+prepare/" + name).c_str(), [files, file](benchmark::State& state) {
        size_t welded = 0;
        for (auto _ : state) {
            try {
                Scene s = loadScene(*files, file);
                Surface surf = prepare(s);
                welded = surf.mesh.positions.size();
            } catch (const Error& e) {  // a must-fail file
                state.SkipWithError(e.what());
                break;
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
        std::string ext = e.path().extension().string();
        for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
        for (const char* known : {".glb", ".gltf", ".obj", ".stl", ".ply", ".off", ".3mf"})
            if (e.is_regular_file() && ext == known) models.push_back(e.path());
    }
    std::sort(models.begin(), models.end());
    registerGenerated();
    for (const auto& m : models) registerModel(root, m);
    benchmark::Initialize(&argc, argv);
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
