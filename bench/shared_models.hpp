// What the benches share: where ../shared/models is, and loading a model the way an upload is
// loaded (its folder as the file set, in memory).
#pragma once

#include "vantage/engine/load/load.hpp"
#include "vantage/engine/mesh/prepare.hpp"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

namespace vantage::bench {

inline std::filesystem::path sharedModels() {
    if (const char* env = std::getenv("VANTAGE_SHARED_MODELS")) return env;
    return std::filesystem::path(VANTAGE_SOURCE_DIR) / ".." / "shared" / "models";
}

/// What the figures were measured on: the CPU's model name and the threads available.
inline std::string machine() {
    std::ifstream in("/proc/cpuinfo");
    std::string line, model = "unknown CPU";
    while (std::getline(in, line))
        if (line.rfind("model name", 0) == 0 && line.find(':') != std::string::npos) {
            model = line.substr(line.find(':') + 2);
            break;
        }
    return model + ", " + std::to_string(std::thread::hardware_concurrency()) + " threads";
}

inline engine::Scene loadScene(const std::filesystem::path& path) {
    engine::MemoryFileSet files;
    for (const auto& e : std::filesystem::directory_iterator(path.parent_path())) {
        if (!e.is_regular_file() || e.file_size() > (256u << 20)) continue;
        std::ifstream in(e.path(), std::ios::binary);
        files.add(e.path().filename().string(), std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), {}));
    }
    return engine::loadScene(files, path.filename().string());
}

inline engine::Surface loadSurface(const std::filesystem::path& path) { return engine::prepare(loadScene(path)); }

}  // namespace vantage::bench
