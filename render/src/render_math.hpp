// Small vector helpers, orthonormal frames and the sampler of the path tracer.
#pragma once

#include "vantage/engine/core/math.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>

namespace vantage::render {

using engine::Vec2f;
using engine::Vec3f;
using engine::Vec4f;
using engine::cross;
using engine::dot;
using engine::length;
using engine::normalizedOr;

constexpr float kPi = 3.14159265358979323846f;

inline Vec3f mul(Vec3f a, Vec3f b) { return {a.x * b.x, a.y * b.y, a.z * b.z}; }
inline Vec3f lerp(Vec3f a, Vec3f b, float t) { return a * (1 - t) + b * t; }
inline float luminance(Vec3f c) { return 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z; }
inline float maxComponent(Vec3f c) { return std::max(c.x, std::max(c.y, c.z)); }
inline Vec3f normalize(Vec3f v) { return normalizedOr(v, {0, 0, 1}); }

/// Orthonormal basis around n (Duff et al. 2017, branchless).
struct Frame {
    Vec3f t, b, n;
    explicit Frame(Vec3f normal) : n(normal) {
        float sign = std::copysign(1.f, n.z);
        float a = -1 / (sign + n.z), bb = n.x * n.y * a;
        t = {1 + sign * n.x * n.x * a, sign * bb, -sign * n.x};
        b = {bb, sign + n.y * n.y * a, -n.y};
    }
    Frame(Vec3f tangent, Vec3f bitangent, Vec3f normal) : t(tangent), b(bitangent), n(normal) {}
    Vec3f toLocal(Vec3f v) const { return {dot(v, t), dot(v, b), dot(v, n)}; }
    Vec3f toWorld(Vec3f v) const { return t * v.x + b * v.y + n * v.z; }
};

class PixelSeeds;

/// Random numbers that depend only on (pixel, sample index, dimension): the image is the same
/// for any number of threads and any tile order. Each pair of dimensions is the 2-D Sobol
/// (0,2)-sequence with hash-based Owen scrambling, its index shuffled per pixel and pair
/// (Burley 2020, "Practical Hash-based Owen Scrambling"): stratified at any sample count and
/// uncorrelated between dimension pairs and pixels.
class Sampler {
  public:
    Sampler(uint32_t pixel, uint32_t sample) : seed_(pixelSeed(pixel)), reversedSample_(reverseBits(sample)) {}
    /// The same numbers, with the pixel's pair seeds from `seeds` (shared by its samples).
    inline Sampler(PixelSeeds& seeds, uint32_t sample);
    [[gnu::always_inline]] inline Vec2f next2();
    float next1() { return next2().x; }

    static uint32_t hash(uint32_t x) {  // lowbias32 (Wellons)
        x ^= x >> 16, x *= 0x7feb352du, x ^= x >> 15, x *= 0x846ca68bu, x ^= x >> 16;
        return x;
    }
    static float unit(uint32_t x) { return float(x >> 8) * (1.f / 16777216.f); }

    /// What a dimension pair's numbers depend on besides the sample index: the seeds of the
    /// index shuffle and of the two dimensions' scrambles.
    struct PairSeeds {
        uint32_t shuffle, x, y;
    };
    static uint32_t pixelSeed(uint32_t pixel) { return hash(pixel ^ 0x9E3779B9u); }
    static PairSeeds pairSeeds(uint32_t pixelSeed, uint32_t pair) {
        const uint32_t s = hash(pixelSeed ^ hash(pair + 0x632BE5ABu));
        return {s, hash(s ^ 0xA511E9B3u), hash(s ^ 0x63D83595u)};
    }

  private:
    static uint32_t reverseBits(uint32_t x) {
        x = __builtin_bswap32(x);
        x = ((x & 0x0f0f0f0fu) << 4) | ((x & 0xf0f0f0f0u) >> 4);
        x = ((x & 0x33333333u) << 2) | ((x & 0xccccccccu) >> 2);
        return ((x & 0x55555555u) << 1) | ((x & 0xaaaaaaaau) >> 1);
    }
    /// The second Sobol dimension in index-bit order (its usual form bit-reversed): the XOR of
    /// the bit-reversed generator columns of the index's set bits, a byte at a time from a table.
    struct SobolTable {
        uint32_t bytes[4][256];
        constexpr SobolTable() : bytes{} {
            uint32_t column[32] = {};
            for (uint32_t k = 0, v = 1u << 31; k < 32; ++k, v ^= v >> 1) {
                uint32_t r = 0;
                for (int b = 0; b < 32; ++b)
                    if (v >> b & 1) r |= 1u << (31 - b);
                column[k] = r;
            }
            for (int b = 0; b < 4; ++b)
                for (uint32_t x = 0; x < 256; ++x) {
                    uint32_t r = 0;
                    for (int k = 0; k < 8; ++k)
                        if (x >> k & 1) r ^= column[8 * b + k];
                    bytes[b][x] = r;
                }
        }
    };
    static uint32_t sobolSecondReversed(uint32_t i) {
        static constexpr SobolTable table;
        return table.bytes[0][i & 255] ^ table.bytes[1][i >> 8 & 255] ^ table.bytes[2][i >> 16 & 255] ^ table.bytes[3][i >> 24];
    }
    static uint32_t laineKarras(uint32_t x, uint32_t seed) {  // on bit-reversed values
        x += seed;  // Laine-Karras permutation, as Burley tuned it
        x ^= x * 0x6c50b47cu;
        x ^= x * 0xb82f1e52u;
        x ^= x * 0xc7afe638u;
        x ^= x * 0x8d22f6e6u;
        return x;
    }
    uint32_t seed_, reversedSample_, pair_ = 0;
    PixelSeeds* seeds_ = nullptr;
};

/// One pixel's pair seeds, computed as its first sample asks for them and kept for the
/// pixel's other samples: three of a pair's four hashes do not depend on the sample index.
class PixelSeeds {
  public:
    static constexpr uint32_t kPairs = 16;  // the camera's pair and five vertices' three
    explicit PixelSeeds(uint32_t pixel) : seed_(Sampler::pixelSeed(pixel)) {}
    uint32_t seed() const { return seed_; }
    /// The seeds of `pair` (< kPairs).
    const Sampler::PairSeeds& at(uint32_t pair) {
        for (; count_ <= pair; ++count_) pairs_[count_] = Sampler::pairSeeds(seed_, count_);
        return pairs_[pair];
    }

  private:
    uint32_t seed_, count_ = 0;
    Sampler::PairSeeds pairs_[kPairs];
};

Sampler::Sampler(PixelSeeds& seeds, uint32_t sample) : seed_(seeds.seed()), reversedSample_(reverseBits(sample)), seeds_(&seeds) {}

Vec2f Sampler::next2() {
    const PairSeeds s = seeds_ && pair_ < PixelSeeds::kPairs ? seeds_->at(pair_) : pairSeeds(seed_, pair_);
    ++pair_;
    // Owen scrambling works on bit-reversed values: scramble(v, s) = reverse(LK(reverse(v), s)).
    // Written out, the reversals of the index, of x and of the second dimension cancel in
    // pairs, leaving three instead of seven (the same numbers).
    const uint32_t index = reverseBits(laineKarras(reversedSample_, s.shuffle));
    const uint32_t x = reverseBits(laineKarras(index, s.x));
    const uint32_t y = reverseBits(laineKarras(sobolSecondReversed(index), s.y));
    return {unit(x), unit(y)};
}

/// (cos 2πu, sin 2πu), within 2e-7 of the exact values. Every sampled direction needs one,
/// and sincosf was 2.6 % of a render: this is the quarter turn nearest 4u, then Taylor
/// polynomials on ±π/4 (their remainders below 2e-9), a dozen multiply-adds and no branch.
inline Vec2f cosSin2Pi(float u) {
    // q = nearbyint(x) without the libm call (SSE2 has no rounding instruction): adding and
    // removing 1.5 · 2^23 rounds to the nearest integer, ties to even, for |x| < 2^22.
    const float x = 4 * u, q = (x + 12582912.f) - 12582912.f, t = (x - q) * (kPi / 2), t2 = t * t;
    const float s = t * (1 + t2 * (-1.f / 6 + t2 * (1.f / 120 + t2 * (-1.f / 5040 + t2 * (1.f / 362880)))));
    const float c = 1 + t2 * (-0.5f + t2 * (1.f / 24 + t2 * (-1.f / 720 + t2 * (1.f / 40320 + t2 * (-1.f / 3628800)))));
    // The quadrant turns (c, s) into (c, s), (−s, c), (−c, −s) or (s, −c). It is random for
    // sampled directions, so a branch on it was mispredicted most of the time: instead, a swap
    // and two sign flips on the bits (exact, the same numbers).
    const uint32_t k = uint32_t(int(q)) & 3, swap = 0u - (k & 1);
    const uint32_t cb = std::bit_cast<uint32_t>(c), sb = std::bit_cast<uint32_t>(s);
    const uint32_t cosBits = ((sb & swap) | (cb & ~swap)) ^ (((k + 1) & 2) << 30);
    const uint32_t sinBits = ((cb & swap) | (sb & ~swap)) ^ ((k & 2) << 30);
    return {std::bit_cast<float>(cosBits), std::bit_cast<float>(sinBits)};
}

inline Vec3f cosineHemisphere(Vec2f u) {
    const float r = std::sqrt(u.x);
    const Vec2f cs = cosSin2Pi(u.y);
    return {r * cs.x, r * cs.y, std::sqrt(std::max(0.f, 1 - u.x))};
}

/// Uniform direction in the cone of half-angle acos(cosMax) around +z.
inline Vec3f uniformCone(Vec2f u, float cosMax) {
    const float c = 1 - u.x * (1 - cosMax), s = std::sqrt(std::max(0.f, 1 - c * c));
    const Vec2f cs = cosSin2Pi(u.y);
    return {s * cs.x, s * cs.y, c};
}

inline Vec3f uniformSphere(Vec2f u) {
    const float z = 1 - 2 * u.x, r = std::sqrt(std::max(0.f, 1 - z * z));
    const Vec2f cs = cosSin2Pi(u.y);
    return {r * cs.x, r * cs.y, z};
}

inline float powerHeuristic(float a, float b) {
    a *= a, b *= b;
    return a + b > 0 ? a / (a + b) : 0;
}

}  // namespace vantage::render
