// Spin images with a uniform grid, and the pyramid embedding of the diffusion distance.
#include "vantage/engine/spin_image.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <unordered_map>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace vantage::engine {

float medianEdgeLength(const TriangleMesh& mesh) {
    std::vector<float> lengths;
    lengths.reserve(mesh.triangles.size() * 3);
    for (const auto& t : mesh.triangles)
        for (int k = 0; k < 3; ++k) {
            uint32_t a = t[size_t(k)], b = t[size_t((k + 1) % 3)];
            if (a < b) lengths.push_back(length(mesh.positions[a] - mesh.positions[b]));
        }
    if (lengths.empty()) return 0;
    auto mid = lengths.begin() + std::ptrdiff_t(lengths.size() / 2);
    std::nth_element(lengths.begin(), mid, lengths.end());
    return *mid;
}

namespace {

std::vector<float> gaussianTaps(float sigma);

/// Separable Gaussian blur of a bins × bins image in place (zero outside).
void smoothImage(float* img, int bins, const std::vector<float>& taps, std::vector<float>& scratch) {
    const int radius = int(taps.size() / 2);
    scratch.assign(size_t(bins) * size_t(bins), 0.f);
    for (int a = 0; a < bins; ++a)
        for (int b = 0; b < bins; ++b)
            for (int k = -radius; k <= radius; ++k)
                if (b + k >= 0 && b + k < bins) scratch[size_t(a * bins + b)] += taps[size_t(k + radius)] * img[a * bins + b + k];
    std::fill(img, img + bins * bins, 0.f);
    for (int a = 0; a < bins; ++a)
        for (int k = -radius; k <= radius; ++k)
            if (a + k >= 0 && a + k < bins)
                for (int b = 0; b < bins; ++b) img[a * bins + b] += taps[size_t(k + radius)] * scratch[size_t((a + k) * bins + b)];
}

}  // namespace

LargeVector<float> spinImages(const TriangleMesh& mesh, const std::vector<Vec3f>& normals,
                              const SpinImageOptions& options) {
    const size_t n = mesh.positions.size();
    const int bins = options.bins;
    const size_t size = size_t(bins) * size_t(bins);
    LargeVector<float> images(n * size, 0.f);
    float b = options.binSize > 0 ? options.binSize : medianEdgeLength(mesh);
    if (!(b > 0) || n == 0) return images;
    const float rMax = float(bins) * b, hMax = float(bins) / 2 * b;
    const float support = std::sqrt(rMax * rMax + hMax * hMax);

    // Grid of cells half the support: the neighbours of a vertex are in the 5 × 5 × 5 cells
    // around its own, a searched volume of 15.6 support³ instead of 27 with full-size cells.
    const float cell = support / 2;
    auto cellOf = [&](Vec3f p) {
        return std::array<int64_t, 3>{int64_t(std::floor(p.x / cell)), int64_t(std::floor(p.y / cell)),
                                      int64_t(std::floor(p.z / cell))};
    };
    const float support2 = support * support;
    struct Hash {
        size_t operator()(const std::array<int64_t, 3>& c) const {
            return size_t(c[0] * 73856093) ^ size_t(c[1] * 19349663) ^ size_t(c[2] * 83492791);
        }
    };
    std::unordered_map<std::array<int64_t, 3>, std::vector<uint32_t>, Hash> grid;
    for (uint32_t v = 0; v < n; ++v) grid[cellOf(mesh.positions[v])].push_back(v);

    const std::vector<float> taps = options.smoothing > 0 ? gaussianTaps(options.smoothing) : std::vector<float>{};
    tbb::parallel_for(size_t(0), n, [&](size_t i) {
        float* img = images.data() + i * size;
        const Vec3f p = mesh.positions[i], nrm = normals[i];
        auto c = cellOf(p);
        for (int dx = -2; dx <= 2; ++dx)
            for (int dy = -2; dy <= 2; ++dy)
                for (int dz = -2; dz <= 2; ++dz) {
                    auto it = grid.find({c[0] + dx, c[1] + dy, c[2] + dz});
                    if (it == grid.end()) continue;
                    for (uint32_t j : it->second) {
                        Vec3f d = mesh.positions[j] - p;
                        const float d2 = dot(d, d);
                        if (d2 > support2) continue;
                        float h = dot(nrm, d);
                        float r2 = d2 - h * h;
                        float r = r2 > 0 ? std::sqrt(r2) : 0.f;
                        // Continuous bin coordinates; a vote is shared by the four nearest bins.
                        float fr = r / b, fh = h / b + float(bins) / 2;
                        if (fr >= float(bins) || fh < 0 || fh >= float(bins)) continue;
                        int r0 = int(fr), h0 = int(fh);
                        float ar = fr - float(r0), ah = fh - float(h0);
                        auto vote = [&](int rr, int hh, float w) {
                            if (rr < bins && hh < bins) img[size_t(rr) * size_t(bins) + size_t(hh)] += w;
                        };
                        vote(r0, h0, (1 - ar) * (1 - ah));
                        vote(r0 + 1, h0, ar * (1 - ah));
                        vote(r0, h0 + 1, (1 - ar) * ah);
                        vote(r0 + 1, h0 + 1, ar * ah);
                    }
                }
        if (!taps.empty()) {
            thread_local std::vector<float> scratch;
            smoothImage(img, bins, taps, scratch);
        }
        // Unit sum: the descriptor describes shape, not how densely the mesh is sampled.
        float sum = 0;
        for (size_t k = 0; k < size; ++k) sum += img[k];
        if (sum > 0)
            for (size_t k = 0; k < size; ++k) img[k] /= sum;
    });
    return images;
}

namespace {

/// Gaussian taps for offsets −radius..radius, normalised to sum 1.
std::vector<float> gaussianTaps(float sigma) {
    int radius = std::max(1, int(std::ceil(3 * sigma)));
    std::vector<float> taps(size_t(2 * radius + 1));
    float sum = 0;
    for (int k = -radius; k <= radius; ++k) sum += taps[size_t(k + radius)] = std::exp(-float(k * k) / (2 * sigma * sigma));
    for (float& t : taps) t /= sum;
    return taps;
}

/// One pyramid step on a size × size layer: separable blur (zero outside), then every other
/// sample. A 1 × 1 layer stays 1 × 1.
std::vector<float> pyramidStep(const std::vector<float>& in, int size, const std::vector<float>& taps) {
    const int radius = int(taps.size() / 2);
    std::vector<float> tmp(in.size(), 0.f), blurred(in.size(), 0.f);
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
            float s = 0;
            for (int k = -radius; k <= radius; ++k)
                if (x + k >= 0 && x + k < size) s += taps[size_t(k + radius)] * in[size_t(y * size + x + k)];
            tmp[size_t(y * size + x)] = s;
        }
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
            float s = 0;
            for (int k = -radius; k <= radius; ++k)
                if (y + k >= 0 && y + k < size) s += taps[size_t(k + radius)] * tmp[size_t((y + k) * size + x)];
            blurred[size_t(y * size + x)] = s;
        }
    int half = std::max(1, size / 2);
    std::vector<float> out(size_t(half * half));
    for (int y = 0; y < half; ++y)
        for (int x = 0; x < half; ++x) out[size_t(y * half + x)] = blurred[size_t((2 * y) * size + 2 * x)];
    return out;
}

}  // namespace

size_t diffusionEmbeddingSize(int bins, const DiffusionOptions& options) {
    size_t total = 0;
    for (int l = 0, s = bins; l <= options.levels; ++l, s = std::max(1, s / 2)) total += size_t(s) * size_t(s);
    return total;
}

std::vector<float> diffusionEmbedding(const float* histogram, int bins, const DiffusionOptions& options) {
    const auto taps = gaussianTaps(options.sigma);
    std::vector<float> layer(histogram, histogram + size_t(bins) * size_t(bins));
    std::vector<float> out = layer;
    for (int l = 1, s = bins; l <= options.levels; ++l) {
        layer = pyramidStep(layer, s, taps);
        s = std::max(1, s / 2);
        out.insert(out.end(), layer.begin(), layer.end());
    }
    return out;
}

float diffusionDistanceDirect(const float* h1, const float* h2, int bins, const DiffusionOptions& options) {
    const auto taps = gaussianTaps(options.sigma);
    const size_t size = size_t(bins) * size_t(bins);
    std::vector<float> d(size);
    for (size_t k = 0; k < size; ++k) d[k] = h1[k] - h2[k];
    float total = 0;
    for (float v : d) total += std::fabs(v);
    for (int l = 1, s = bins; l <= options.levels; ++l) {
        d = pyramidStep(d, s, taps);
        s = std::max(1, s / 2);
        for (float v : d) total += std::fabs(v);
    }
    return total;
}

namespace {

// Both kernels sum lane k of every 8-float block into accumulator k, then add lanes k and k+4
// and sum the four pairs as (0+1)+(2+3): the same additions in the same order, so the AVX2 and
// SSE2 paths give identical bits and results do not depend on the processor.

#if defined(__x86_64__)
__attribute__((target("avx2"))) float l1Avx2(const float* a, const float* b, size_t n) {
    const __m256 signMask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7FFFFFFF));
    __m256 acc = _mm256_setzero_ps();
    size_t i = 0;
    for (; i + 8 <= n; i += 8)
        acc = _mm256_add_ps(acc, _mm256_and_ps(signMask, _mm256_sub_ps(_mm256_loadu_ps(a + i), _mm256_loadu_ps(b + i))));
    __m128 pairs = _mm_add_ps(_mm256_castps256_ps128(acc), _mm256_extractf128_ps(acc, 1));
    alignas(16) float lanes[4];
    _mm_store_ps(lanes, pairs);
    float total = (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]);
    for (; i < n; ++i) total += std::fabs(a[i] - b[i]);
    return total;
}
#endif

float l1Sse2(const float* a, const float* b, size_t n) {
    size_t i = 0;
    float total = 0;
#if defined(__SSE2__)
    const __m128 signMask = _mm_castsi128_ps(_mm_set1_epi32(0x7FFFFFFF));
    __m128 acc0 = _mm_setzero_ps(), acc1 = _mm_setzero_ps();
    for (; i + 8 <= n; i += 8) {
        acc0 = _mm_add_ps(acc0, _mm_and_ps(signMask, _mm_sub_ps(_mm_loadu_ps(a + i), _mm_loadu_ps(b + i))));
        acc1 = _mm_add_ps(acc1, _mm_and_ps(signMask, _mm_sub_ps(_mm_loadu_ps(a + i + 4), _mm_loadu_ps(b + i + 4))));
    }
    alignas(16) float lanes[4];
    _mm_store_ps(lanes, _mm_add_ps(acc0, acc1));
    total = (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]);
#endif
    for (; i < n; ++i) total += std::fabs(a[i] - b[i]);
    return total;
}

#if defined(__x86_64__)
/// Four rows against one b, each summed exactly as l1Avx2 sums it: four independent chains of
/// additions hide the adds' latency, and b is read once for four rows.
__attribute__((target("avx2"))) void l1Avx2x4(const float* const a[4], const float* b, size_t n, float out[4]) {
    const __m256 signMask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7FFFFFFF));
    __m256 acc[4] = {_mm256_setzero_ps(), _mm256_setzero_ps(), _mm256_setzero_ps(), _mm256_setzero_ps()};
    size_t i = 0;
    for (; i + 8 <= n; i += 8) {
        const __m256 vb = _mm256_loadu_ps(b + i);
        for (int r = 0; r < 4; ++r)
            acc[r] = _mm256_add_ps(acc[r], _mm256_and_ps(signMask, _mm256_sub_ps(_mm256_loadu_ps(a[r] + i), vb)));
    }
    for (int r = 0; r < 4; ++r) {
        __m128 pairs = _mm_add_ps(_mm256_castps256_ps128(acc[r]), _mm256_extractf128_ps(acc[r], 1));
        alignas(16) float lanes[4];
        _mm_store_ps(lanes, pairs);
        float total = (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]);
        for (size_t k = i; k < n; ++k) total += std::fabs(a[r][k] - b[k]);
        out[r] = total;
    }
}
#endif

}  // namespace

float l1Distance(const float* a, const float* b, size_t n) {
#if defined(__x86_64__)
    static const bool avx2 = __builtin_cpu_supports("avx2");
    if (avx2) return l1Avx2(a, b, n);
#endif
    return l1Sse2(a, b, n);
}

void l1Distance4(const float* const a[4], const float* b, size_t n, float out[4]) {
#if defined(__x86_64__)
    static const bool avx2 = __builtin_cpu_supports("avx2");
    if (avx2) return l1Avx2x4(a, b, n, out);
#endif
    for (int r = 0; r < 4; ++r) out[r] = l1Sse2(a[r], b, n);
}

}  // namespace vantage::engine
