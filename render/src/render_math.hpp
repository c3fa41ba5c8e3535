// Small vector helpers, orthonormal frames and the sampler of the path tracer.
#pragma once

#include "vantage/engine/math.hpp"

#include <algorithm>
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

/// Random numbers that depend only on (pixel, sample index, dimension): the image is the same
/// for any number of threads and any tile order. Pairs of dimensions follow the R2 sequence
/// (Roberts 2018) per sample index, shifted per pixel and dimension pair by a hash
/// (Cranley-Patterson rotation): low discrepancy at small sample counts, no correlation
/// between pixels.
class Sampler {
  public:
    Sampler(uint32_t pixel, uint32_t sample) : pixel_(pixel), sample_(sample) {}
    Vec2f next2() {
        const uint32_t pair = pair_++;
        const float a1 = 0.7548776662466927f, a2 = 0.5698402909980532f;  // 1/g, 1/g², g³ = g + 1
        float sx = unit(hash(pixel_ * 0x9E3779B9u ^ hash(pair * 2 + 1)));
        float sy = unit(hash(pixel_ * 0x85EBCA6Bu ^ hash(pair * 2 + 2)));
        float x = frac(sx + a1 * float(sample_)), y = frac(sy + a2 * float(sample_));
        return {x, y};
    }
    float next1() { return next2().x; }

    static uint32_t hash(uint32_t x) {  // lowbias32 (Wellons)
        x ^= x >> 16, x *= 0x7feb352du, x ^= x >> 15, x *= 0x846ca68bu, x ^= x >> 16;
        return x;
    }
    static float unit(uint32_t x) { return float(x >> 8) * (1.f / 16777216.f); }

  private:
    static float frac(float x) { return std::min(x - std::floor(x), 0.99999994f); }
    uint32_t pixel_, sample_, pair_ = 0;
};

inline Vec3f cosineHemisphere(Vec2f u) {
    float r = std::sqrt(u.x), phi = 2 * kPi * u.y;
    return {r * std::cos(phi), r * std::sin(phi), std::sqrt(std::max(0.f, 1 - u.x))};
}

/// Uniform direction in the cone of half-angle acos(cosMax) around +z.
inline Vec3f uniformCone(Vec2f u, float cosMax) {
    float c = 1 - u.x * (1 - cosMax), s = std::sqrt(std::max(0.f, 1 - c * c)), phi = 2 * kPi * u.y;
    return {s * std::cos(phi), s * std::sin(phi), c};
}

inline Vec3f uniformSphere(Vec2f u) {
    float z = 1 - 2 * u.x, r = std::sqrt(std::max(0.f, 1 - z * z)), phi = 2 * kPi * u.y;
    return {r * std::cos(phi), r * std::sin(phi), z};
}

inline float powerHeuristic(float a, float b) {
    a *= a, b *= b;
    return a + b > 0 ? a / (a + b) : 0;
}

}  // namespace vantage::render
