// Limits for fuzzing: small enough that a fuzzer's memory stays bounded, so that only real
// faults (crashes, leaks, reads out of bounds) are reported.
#pragma once

#include "vantage/engine/core/error.hpp"
#include "vantage/engine/load/load.hpp"
#include "vantage/engine/mesh/prepare.hpp"

#include <cstdint>
#include <cstring>
#include <string>

namespace vantage::fuzz {

inline engine::LoadLimits fuzzLimits() {
    engine::LoadLimits l;
    l.maxUploadBytes = 8u << 20;
    l.maxTriangles = 1'000'000;
    l.maxVertices = 1'000'000;
    l.maxInstances = 10'000;
    l.maxImagePixels = 1u << 22;
    l.maxTotalImagePixels = 1u << 23;
    l.maxInflatedBytes = 64u << 20;
    return l;
}

/// Loads `name` from a file set holding the input (split at "\n#--file NAME\n" markers into
/// further files), then prepares it (and measures a point cloud's spacing, as the renderer
/// does). Library errors are expected; anything else is a bug.
inline void loadAndPrepare(const char* name, const uint8_t* data, size_t size) {
    std::string all(reinterpret_cast<const char*>(data), size);
    engine::MemoryFileSet files;
    const std::string marker = "\n#--file ";
    size_t cut = all.find(marker);
    files.add(name, all.substr(0, cut));
    while (cut != std::string::npos) {
        size_t nameEnd = all.find('\n', cut + marker.size());
        if (nameEnd == std::string::npos) break;
        std::string file = all.substr(cut + marker.size(), nameEnd - cut - marker.size());
        size_t next = all.find(marker, nameEnd);
        try {
            files.add(file, all.substr(nameEnd + 1, next == std::string::npos ? std::string::npos : next - nameEnd - 1));
        } catch (const engine::Error&) {
        }
        cut = next;
    }
    try {
        engine::Scene scene = engine::loadScene(files, name, fuzzLimits());
        (void)engine::prepare(scene);  // a point cloud's spacing too
    } catch (const engine::Error&) {
    }
}

}  // namespace vantage::fuzz
