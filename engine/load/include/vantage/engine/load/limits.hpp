// What a load may take: every limit is checked before the allocation it guards.
#pragma once

#include <cstddef>
#include <cstdint>

namespace vantage::engine {

class TextureCache;  // texture_cache.hpp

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
    // Not a limit but the resolution textures are decoded at: 0 keeps them whole; otherwise each
    // is reduced by the largest power of two (≤ 8) that keeps its larger side ≥ this many pixels
    // (engine::reductionFor; JPEG in the DCT, the rest by a box filter). The limits above apply
    // to the file's own size.
    int textureTargetSize = 0;
    // Not a limit either: decoded textures kept between loads (the service's), or none.
    TextureCache* textureCache = nullptr;
};

}  // namespace vantage::engine
