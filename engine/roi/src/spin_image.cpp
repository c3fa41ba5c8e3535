// Spin images with a uniform grid, and the pyramid embedding of the diffusion distance.
#include "vantage/engine/roi/spin_image.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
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

SurfaceSamples surfaceSamples(const TriangleMesh& mesh, size_t count) {
    SurfaceSamples out;
    // Areas in double: a float cross product of far-apart corners can overflow to infinity.
    double total = 0;
    std::vector<double> areas(mesh.triangles.size());
    for (size_t t = 0; t < mesh.triangles.size(); ++t) {
        const auto& tri = mesh.triangles[t];
        const Vec3f a = mesh.positions[tri[0]], b = mesh.positions[tri[1]], c = mesh.positions[tri[2]];
        const double ux = double(b.x) - a.x, uy = double(b.y) - a.y, uz = double(b.z) - a.z;
        const double vx = double(c.x) - a.x, vy = double(c.y) - a.y, vz = double(c.z) - a.z;
        const double nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
        total += areas[t] = 0.5 * std::sqrt(nx * nx + ny * ny + nz * nz);
    }
    if (!(total > 0) || !std::isfinite(total) || count == 0) return out;
    const double perArea = double(count) / total;
    for (size_t t = 0; t < mesh.triangles.size(); ++t) {
        if (!(areas[t] > 0)) continue;
        // At most `count` in one triangle: the share is at most count, up to rounding.
        const size_t k = std::clamp<size_t>(size_t(std::llround(std::min(areas[t] * perArea, double(count)))), 1, count);
        const auto& tri = mesh.triangles[t];
        const Vec3f a = mesh.positions[tri[0]], b = mesh.positions[tri[1]], c = mesh.positions[tri[2]];
        for (size_t s = 0; s < k; ++s) {
            // The R2 sequence (Roberts 2018) on the unit square, folded onto the triangle by
            // the square-root warp: evenly spread, and the same points for the same triangle.
            const double u1 = std::fmod(0.5 + 0.7548776662466927 * double(s), 1.0);
            const double u2 = std::fmod(0.5 + 0.5698402909980532 * double(s), 1.0);
            const float r = float(std::sqrt(u1)), wa = 1 - r, wb = r * (1 - float(u2)), wc = r * float(u2);
            out.points.push_back(a * wa + b * wb + c * wc);
            out.weights.push_back(float(areas[t] * perArea / double(k)));  // about 1 each, at any scale
        }
    }
    return out;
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

namespace {

/// What one image's votes need: the owner's point and normal, and the image's geometry.
struct SpinFrame {
    Vec3f p, normal;
    float binSize, support2;
    int bins;
};

/// Voters sorted by grid cell, coordinates in separate arrays, so that a cell's voters are
/// read as a run (eight at a time by the AVX2 kernel).
struct VoterRuns {
    std::vector<float> x, y, z, weight;
};

/// One voter's bilinear votes into `img`; the scalar reference of the kernels below.
inline void voteOne(float* img, const SpinFrame& f, float vx, float vy, float vz, float weight) {
    const float dx = vx - f.p.x, dy = vy - f.p.y, dz = vz - f.p.z;
    const float d2 = dx * dx + dy * dy + dz * dz;
    if (d2 > f.support2) return;
    const float h = f.normal.x * dx + f.normal.y * dy + f.normal.z * dz;
    const float r2 = d2 - h * h;
    const float r = r2 > 0 ? std::sqrt(r2) : 0.f;
    // Continuous bin coordinates; a vote is shared by the four nearest bins.
    const float fr = r / f.binSize, fh = h / f.binSize + float(f.bins) / 2;
    if (!(fr < float(f.bins) && fh >= 0 && fh < float(f.bins))) return;  // NaN fails too
    const int r0 = int(fr), h0 = int(fh);
    const float ar = fr - float(r0), ah = fh - float(h0);
    const float w[4] = {(1 - ar) * (1 - ah) * weight, ar * (1 - ah) * weight, (1 - ar) * ah * weight, ar * ah * weight};
    const size_t bins = size_t(f.bins), at = size_t(r0) * bins + size_t(h0);
    const bool rIn = r0 + 1 < f.bins, hIn = h0 + 1 < f.bins;
    img[at] += w[0];
    if (rIn) img[at + bins] += w[1];
    if (hIn) img[at + 1] += w[2];
    if (rIn && hIn) img[at + bins + 1] += w[3];
}

void voteRunScalar(float* img, const SpinFrame& f, const VoterRuns& v, size_t begin, size_t end) {
    for (size_t j = begin; j < end; ++j) voteOne(img, f, v.x[j], v.y[j], v.z[j], v.weight[j]);
}

#if defined(__x86_64__)
/// voteRunScalar eight voters at a time: the coordinates, tests and weights in vectors with the
/// scalar path's operations in its order, the votes added one voter at a time in voter order.
/// The same bits as the scalar path, as long as neither fuses multiply-adds: this kernel has
/// none, and the project builds for baseline x86-64, where the compiler cannot contract the
/// scalar path (a -march build with FMA would; RoiSpinImage.VectorisedVotesEqualScalarVotes
/// checks).
__attribute__((target("avx2"))) void voteRunAvx2(float* img, const SpinFrame& f, const VoterRuns& v, size_t begin,
                                                 size_t end) {
    const __m256 px = _mm256_set1_ps(f.p.x), py = _mm256_set1_ps(f.p.y), pz = _mm256_set1_ps(f.p.z);
    const __m256 nx = _mm256_set1_ps(f.normal.x), ny = _mm256_set1_ps(f.normal.y), nz = _mm256_set1_ps(f.normal.z);
    const __m256 support2 = _mm256_set1_ps(f.support2), binSize = _mm256_set1_ps(f.binSize);
    const __m256 binsF = _mm256_set1_ps(float(f.bins)), halfBins = _mm256_set1_ps(float(f.bins) / 2);
    const __m256 zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1.f);
    const size_t bins = size_t(f.bins);
    size_t j = begin;
    for (; j + 8 <= end; j += 8) {
        const __m256 dx = _mm256_sub_ps(_mm256_loadu_ps(&v.x[j]), px);
        const __m256 dy = _mm256_sub_ps(_mm256_loadu_ps(&v.y[j]), py);
        const __m256 dz = _mm256_sub_ps(_mm256_loadu_ps(&v.z[j]), pz);
        const __m256 d2 = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)), _mm256_mul_ps(dz, dz));
        const __m256 h = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(nx, dx), _mm256_mul_ps(ny, dy)), _mm256_mul_ps(nz, dz));
        const __m256 r2 = _mm256_sub_ps(d2, _mm256_mul_ps(h, h));
        const __m256 r = _mm256_and_ps(_mm256_cmp_ps(r2, zero, _CMP_GT_OQ), _mm256_sqrt_ps(_mm256_max_ps(r2, zero)));
        const __m256 fr = _mm256_div_ps(r, binSize);
        const __m256 fh = _mm256_add_ps(_mm256_div_ps(h, binSize), halfBins);
        // In: d2 ≤ support², fr < bins, 0 ≤ fh < bins (NaN fails every test, as in voteOne).
        __m256 in = _mm256_cmp_ps(d2, support2, _CMP_LE_OQ);
        in = _mm256_and_ps(in, _mm256_cmp_ps(fr, binsF, _CMP_LT_OQ));
        in = _mm256_and_ps(in, _mm256_cmp_ps(fh, zero, _CMP_GE_OQ));
        in = _mm256_and_ps(in, _mm256_cmp_ps(fh, binsF, _CMP_LT_OQ));
        int mask = _mm256_movemask_ps(in);
        if (!mask) continue;
        const __m256 frSafe = _mm256_and_ps(in, fr), fhSafe = _mm256_and_ps(in, fh);
        const __m256i r0 = _mm256_cvttps_epi32(frSafe), h0 = _mm256_cvttps_epi32(fhSafe);
        const __m256 ar = _mm256_sub_ps(frSafe, _mm256_cvtepi32_ps(r0)), ah = _mm256_sub_ps(fhSafe, _mm256_cvtepi32_ps(h0));
        const __m256 br = _mm256_sub_ps(one, ar), bh = _mm256_sub_ps(one, ah), w = _mm256_loadu_ps(&v.weight[j]);
        alignas(32) float w00[8], w10[8], w01[8], w11[8];
        alignas(32) int32_t ri[8], hi[8];
        _mm256_store_ps(w00, _mm256_mul_ps(_mm256_mul_ps(br, bh), w));
        _mm256_store_ps(w10, _mm256_mul_ps(_mm256_mul_ps(ar, bh), w));
        _mm256_store_ps(w01, _mm256_mul_ps(_mm256_mul_ps(br, ah), w));
        _mm256_store_ps(w11, _mm256_mul_ps(_mm256_mul_ps(ar, ah), w));
        _mm256_store_si256(reinterpret_cast<__m256i*>(ri), r0);
        _mm256_store_si256(reinterpret_cast<__m256i*>(hi), h0);
        for (; mask; mask &= mask - 1) {
            const int k = __builtin_ctz(unsigned(mask));
            const size_t at = size_t(ri[k]) * bins + size_t(hi[k]);
            const bool rIn = ri[k] + 1 < f.bins, hIn = hi[k] + 1 < f.bins;
            img[at] += w00[k];
            if (rIn) img[at + bins] += w10[k];
            if (hIn) img[at + 1] += w01[k];
            if (rIn && hIn) img[at + bins + 1] += w11[k];
        }
    }
    voteRunScalar(img, f, v, j, end);
}
#endif

/// False only when no voter in grid cell `c` (side `cell`) can vote into the image of p: the
/// cell lies beyond the support sphere, or wholly above or below the image's rows (|h| past
/// hMax). Skipping such a cell skips only votes voteOne would reject, so the images keep their
/// bits (a cell's voters still vote in their order). The test is in double with a margin of
/// 1 % of the support, since a voter's cell comes from a rounded division.
bool cellMayVote(const std::array<int64_t, 3>& c, float cell, Vec3f p, Vec3f normal, float support, float hMax) {
    const double side = double(cell);
    const double lo[3] = {double(c[0]) * side, double(c[1]) * side, double(c[2]) * side};
    const double q[3] = {p.x, p.y, p.z}, nrm[3] = {normal.x, normal.y, normal.z};
    // Float rounding of the voters' cells and differences grows with the coordinates' size.
    const double margin = 0.01 * double(support) + 1e-5 * (std::fabs(q[0]) + std::fabs(q[1]) + std::fabs(q[2]) + 3 * side);
    double gap2 = 0, centre = 0, reach = 0;
    for (int k = 0; k < 3; ++k) {
        const double below = lo[k] - q[k], above = q[k] - (lo[k] + side);
        const double gap = std::max({below, above, 0.0});
        gap2 += gap * gap;
        centre += nrm[k] * (lo[k] + side / 2 - q[k]);
        reach += std::fabs(nrm[k]) * side / 2;
    }
    const double outer = double(support) + margin, slab = double(hMax) + margin;
    if (gap2 > outer * outer) return false;
    if (centre - reach > slab || centre + reach < -slab) return false;  // NaN keeps the cell
    return true;
}

void voteRun(float* img, const SpinFrame& f, const VoterRuns& v, size_t begin, size_t end, bool simd) {
#if defined(__x86_64__)
    if (simd) return voteRunAvx2(img, f, v, begin, end);
#endif
    (void)simd;
    voteRunScalar(img, f, v, begin, end);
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
    struct Hash {
        size_t operator()(const std::array<int64_t, 3>& c) const {
            return size_t(c[0] * 73856093) ^ size_t(c[1] * 19349663) ^ size_t(c[2] * 83492791);
        }
    };
    SurfaceSamples sampled = options.samplesPerVertex > 0 ? surfaceSamples(mesh, size_t(options.samplesPerVertex * float(n)))
                                                          : SurfaceSamples{};
    if (sampled.points.empty()) sampled = {mesh.positions, std::vector<float>(n, 1.f)};  // the vertices vote, one each
    const std::vector<Vec3f>& voters = sampled.points;
    // Voters grouped by cell, each cell's run in the voters' own order.
    std::unordered_map<std::array<int64_t, 3>, std::pair<size_t, size_t>, Hash> runs;  // cell → [begin, end)
    VoterRuns soa;
    {
        std::unordered_map<std::array<int64_t, 3>, std::vector<uint32_t>, Hash> members;
        std::vector<std::array<int64_t, 3>> order;  // cells in order of first appearance
        for (uint32_t v = 0; v < voters.size(); ++v) {
            auto [it, fresh] = members.try_emplace(cellOf(voters[v]));
            if (fresh) order.push_back(it->first);
            it->second.push_back(v);
        }
        for (const auto& c : order) {
            const auto& list = members[c];
            runs[c] = {soa.x.size(), soa.x.size() + list.size()};
            for (uint32_t v : list) {
                soa.x.push_back(voters[v].x), soa.y.push_back(voters[v].y), soa.z.push_back(voters[v].z);
                soa.weight.push_back(sampled.weights[v]);
            }
        }
    }
    const std::vector<float> taps = options.smoothing > 0 ? gaussianTaps(options.smoothing) : std::vector<float>{};
#if defined(__x86_64__)
    static const bool avx2 = __builtin_cpu_supports("avx2");
    const bool simd = avx2 && options.vectorised;
#else
    const bool simd = false;
#endif
    const float support2 = support * support;
    tbb::parallel_for(size_t(0), n, [&](size_t i) {
        float* img = images.data() + i * size;
        const SpinFrame frame{mesh.positions[i], normals[i], b, support2, bins};
        auto c = cellOf(frame.p);
        for (int dx = -2; dx <= 2; ++dx)
            for (int dy = -2; dy <= 2; ++dy)
                for (int dz = -2; dz <= 2; ++dz) {
                    const std::array<int64_t, 3> at{c[0] + dx, c[1] + dy, c[2] + dz};
                    if (options.cullCells && !cellMayVote(at, cell, frame.p, frame.normal, support, hMax)) continue;
                    auto it = runs.find(at);
                    if (it != runs.end()) voteRun(img, frame, soa, it->second.first, it->second.second, simd);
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
/// sample, into out (half × half, half = max(1, size / 2)); `rows` is scratch of size × half.
/// A 1 × 1 layer stays 1 × 1. Only the kept samples are blurred: each is the same sum, in the
/// same order, as in the whole blurred layer, without the three samples in four it drops.
void pyramidStep(const float* in, int size, const std::vector<float>& taps, float* rows, float* out) {
    const int radius = int(taps.size() / 2), half = std::max(1, size / 2);
    for (int y = 0; y < size; ++y)
        for (int hx = 0; hx < half; ++hx) {
            const int x = 2 * hx;
            float s = 0;
            for (int k = -radius; k <= radius; ++k)
                if (x + k >= 0 && x + k < size) s += taps[size_t(k + radius)] * in[size_t(y * size + x + k)];
            rows[size_t(y * half + hx)] = s;
        }
    for (int hy = 0; hy < half; ++hy)
        for (int hx = 0; hx < half; ++hx) {
            const int y = 2 * hy;
            float s = 0;
            for (int k = -radius; k <= radius; ++k)
                if (y + k >= 0 && y + k < size) s += taps[size_t(k + radius)] * rows[size_t((y + k) * half + hx)];
            out[size_t(hy * half + hx)] = s;
        }
}

std::vector<float> pyramidStep(const std::vector<float>& in, int size, const std::vector<float>& taps) {
    const int half = std::max(1, size / 2);
    std::vector<float> rows(size_t(size) * size_t(half)), out(size_t(half) * size_t(half));
    pyramidStep(in.data(), size, taps, rows.data(), out.data());
    return out;
}

}  // namespace

size_t diffusionEmbeddingSize(int bins, const DiffusionOptions& options) {
    size_t total = 0;
    for (int l = 0, s = bins; l <= options.levels; ++l, s = std::max(1, s / 2)) total += size_t(s) * size_t(s);
    return total;
}

void diffusionEmbedding(const float* histogram, int bins, const DiffusionOptions& options, float* out) {
    const auto taps = gaussianTaps(options.sigma);
    std::vector<float> rows(size_t(bins) * size_t(std::max(1, bins / 2)));
    std::copy(histogram, histogram + size_t(bins) * size_t(bins), out);
    const float* layer = out;
    float* next = out + size_t(bins) * size_t(bins);
    for (int l = 1, s = bins; l <= options.levels; ++l) {
        pyramidStep(layer, s, taps, rows.data(), next);
        s = std::max(1, s / 2);
        layer = next;
        next += size_t(s) * size_t(s);
    }
}

std::vector<float> diffusionEmbedding(const float* histogram, int bins, const DiffusionOptions& options) {
    std::vector<float> out(diffusionEmbeddingSize(bins, options));
    diffusionEmbedding(histogram, bins, options, out.data());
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
/// Eight rows against one b, each summed exactly as l1Avx2 sums it: eight independent chains
/// of additions hide the adds' latency, and b is read once for eight rows (about 12 % faster
/// than four rows at a time on the 2-core EPYC).
__attribute__((target("avx2"))) void l1Avx2x8(const float* const a[8], const float* b, size_t n, float out[8]) {
    const __m256 signMask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7FFFFFFF));
    __m256 acc[8];
    for (int r = 0; r < 8; ++r) acc[r] = _mm256_setzero_ps();
    size_t i = 0;
    for (; i + 8 <= n; i += 8) {
        const __m256 vb = _mm256_loadu_ps(b + i);
        for (int r = 0; r < 8; ++r)
            acc[r] = _mm256_add_ps(acc[r], _mm256_and_ps(signMask, _mm256_sub_ps(_mm256_loadu_ps(a[r] + i), vb)));
    }
    for (int r = 0; r < 8; ++r) {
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

void l1Distance8(const float* const a[8], const float* b, size_t n, float out[8]) {
#if defined(__x86_64__)
    static const bool avx2 = __builtin_cpu_supports("avx2");
    if (avx2) return l1Avx2x8(a, b, n, out);
#endif
    for (int r = 0; r < 8; ++r) out[r] = l1Sse2(a[r], b, n);
}

float l1Distance(const float* a, const float* b, size_t n) {
#if defined(__x86_64__)
    static const bool avx2 = __builtin_cpu_supports("avx2");
    if (avx2) return l1Avx2(a, b, n);
#endif
    return l1Sse2(a, b, n);
}


}  // namespace vantage::engine
