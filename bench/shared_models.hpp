// What the benches share: where ../shared/models is, and loading a model the way an upload is
// loaded (its folder as the file set, in memory).
#pragma once

#include "vantage/engine/load.hpp"
#include "vantage/engine/prepare.hpp"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <vector>

namespace vantage::bench {

inline std::filesystem::path sharedModels() {
    if (const char* env = std::getenv("VANTAGE_SHARED_MODELS")) return env;
    return std::filesystem::path(VANTAGE_SOURCE_DIR) / ".." / "shared" / "models";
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
