// A fixed, portable stream of uniform numbers (splitmix64): sampling that gives the same
// points on every platform and build, for the stages that sample surfaces deterministically.
#pragma once

#include <cstdint>

namespace vantage::engine {

struct SampleStream {
    uint64_t state;
    /// 24 bits in [0, 1).
    float next() {
        uint64_t z = (state += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        z ^= z >> 31;
        return float(z >> 40) * (1.f / 16777216.f);
    }
};

}  // namespace vantage::engine
