// A stable LSD radix sort by an integer key, for the mesh layer's grids (the weld's isolation
// sweep, the point spacing's cells). Written here: std::sort of a million keyed entries was a
// fifth of the point spacing's time, and the standard library has no radix sort.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace vantage::engine {

/// Sorts `values` stably by bits [lowBit, highBit) of key(value), 11 bits a pass (8 measured
/// no faster); a pass whose digit every value shares is skipped.
template <class T, class Key>
void radixSort(std::vector<T>& values, int lowBit, int highBit, const Key& key) {
    constexpr int kDigit = 11;
    constexpr uint64_t kMask = (uint64_t(1) << kDigit) - 1;
    std::vector<T> buffer(values.size());
    for (int shift = lowBit; shift < highBit; shift += kDigit) {
        std::array<size_t, kMask + 2> start{};
        for (const T& v : values) ++start[((uint64_t(key(v)) >> shift) & kMask) + 1];
        if (std::find(start.begin(), start.end(), values.size()) != start.end()) continue;
        for (size_t b = 1; b < start.size(); ++b) start[b] += start[b - 1];
        for (const T& v : values) buffer[start[(uint64_t(key(v)) >> shift) & kMask]++] = v;
        values.swap(buffer);
    }
}

/// The bits a value below 2^bitsFor(n) needs: 0 for 0.
inline int bitsFor(uint64_t n) { return n ? 64 - __builtin_clzll(n) : 0; }

}  // namespace vantage::engine
