// What a load may take: every limit is checked before the allocation it guards.
#pragma once

#include <cstddef>
#include <cstdint>

namespace vantage::engine {

struct LoadLimits {
    size_t maxUploadBytes = size_t(512) << 20;      // all files together
    size_t maxTriangles = 20'000'000;               // stored, and in the world with instances expanded
    size_t maxVertices = 20'000'000;                // stored
    size_t maxInstances = 1'000'000;
    uint64_t maxImagePixels = uint64_t(8192) * 8192;       // one texture
    uint64_t maxTotalImagePixels = uint64_t(4) * 8192 * 8192;  // all textures together
    size_t maxNodes = 100'000;
    size_t maxNodeDepth = 128;
    uint64_t maxInflatedBytes = uint64_t(1) << 30;  // what a 3MF's zip entries inflate to, together
};

}  // namespace vantage::engine
