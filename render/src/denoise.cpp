#include "denoise.hpp"

#include <tbb/parallel_for.h>

#include <cmath>
#include <cstdint>
#include <cstring>

namespace vantage::render {
namespace {

/// e^−x for x ≥ 0, to 3e-4 relative: 2^−x·log2(e) from its integer part (the exponent
/// bits) and a degree-5 polynomial of its fraction. The filter evaluates 25 weights per pixel
/// and pass, and std::exp was a third of the filter's time; a weight needs no more digits.
inline float expNegative(float x) {
    const float t = std::min(x, 80.f) * 1.44269504f;  // −log2 of the result
    const int whole = int(t);  // t ≥ 0: truncation is the floor (std::floor is a libm call here)
    const float f = t - float(whole);  // 2^−t = 2^−whole · 2^−f
    // 2^−f on [0, 1): Taylor series of e^(−f·ln2), five terms.
    const float g = f * 0.69314718f;
    const float p = 1 - g * (1 - g * (0.5f - g * (1.f / 6 - g * (1.f / 24 - g * (1.f / 120)))));
    uint32_t bits;
    std::memcpy(&bits, &p, 4);
    bits -= uint32_t(whole) << 23;  // p ∈ (0.5, 1]: no underflow for whole ≤ 115
    float out;
    std::memcpy(&out, &bits, 4);
    return out;
}

}  // namespace

void denoise(GuideBuffers& g, int iterations) {
    const int w = g.width, h = g.height;
    const size_t n = size_t(w) * size_t(h);
    auto demodulate = [](Vec3f a) { return Vec3f{std::max(a.x, 0.02f), std::max(a.y, 0.02f), std::max(a.z, 0.02f)}; };
    engine::LargeVector<Vec3f> irr(n), next(n);
    engine::LargeVector<float> var = g.variance, nextVar(n);
    for (size_t i = 0; i < n; ++i) {
        Vec3f a = demodulate(g.albedo[i]);
        irr[i] = {g.color[i].x / a.x, g.color[i].y / a.y, g.color[i].z / a.z};
        float l = luminance(a);
        var[i] /= std::max(l * l, 1e-4f);
    }
    const float kernel[2] = {1.f / 2, 1.f / 4};  // linear B-spline: 3 × 3 taps
    // What a tap reads, packed per pixel: one or two cache lines instead of six arrays.
    struct Guide {
        Vec3f normal, albedo;
        float depth, covered;
    };
    engine::LargeVector<Guide> guide(n);
    for (size_t i = 0; i < n; ++i) guide[i] = {g.normal[i], g.albedo[i], g.depth[i], g.coverage[i] > 0 ? 1.f : 0.f};
    struct Value {
        Vec3f irr;
        float lum;
    };
    engine::LargeVector<Value> value(n);
    for (int it = 0, step = 1; it < iterations; ++it, step *= 2) {
        for (size_t i = 0; i < n; ++i) value[i] = {irr[i], luminance(irr[i])};
        tbb::parallel_for(0, h, [&](int y) {
            for (int x = 0; x < w; ++x) {
                const size_t p = size_t(y) * size_t(w) + size_t(x);
                const Guide& gp = guide[p];
                if (gp.covered == 0) {
                    next[p] = irr[p], nextVar[p] = var[p];
                    continue;
                }
                const float lp = value[p].lum;
                const float lumScale = 1 / (4 * std::sqrt(std::max(var[p], 0.f)) + 1e-3f);
                const float depthScale = 1 / (0.02f * gp.depth * float(step) + 1e-6f);
                Vec3f sum{};
                float wsum = 0, vsum = 0;
                for (int dy = -1; dy <= 1; ++dy) {
                    const int qy = y + dy * step;
                    if (qy < 0 || qy >= h) continue;
                    for (int dx = -1; dx <= 1; ++dx) {
                        const int qx = x + dx * step;
                        if (qx < 0 || qx >= w) continue;
                        const size_t q = size_t(qy) * size_t(w) + size_t(qx);
                        const Guide& gq = guide[q];
                        if (gq.covered == 0) continue;
                        float wn = std::max(0.f, dot(gp.normal, gq.normal));
                        for (int i = 0; i < 6; ++i) wn *= wn;  // cos^64
                        if (wn < 1e-4f) continue;  // a crease: the tap would weigh nothing
                        const float k = kernel[std::abs(dx)] * kernel[std::abs(dy)];
                        const Vec3f da = gp.albedo - gq.albedo;
                        // depth, albedo and luminance stops in one exponential
                        const float e = std::fabs(gp.depth - gq.depth) * depthScale + dot(da, da) * 100.f +
                                        std::fabs(lp - value[q].lum) * lumScale;
                        const float wt = k * wn * expNegative(e);
                        sum += value[q].irr * wt;
                        wsum += wt;
                        vsum += wt * wt * var[q];
                    }
                }
                next[p] = wsum > 0 ? sum * (1 / wsum) : irr[p];
                nextVar[p] = wsum > 0 ? vsum / (wsum * wsum) : var[p];
            }
        });
        std::swap(irr, next);
        std::swap(var, nextVar);
    }
    for (size_t i = 0; i < n; ++i) g.color[i] = mul(irr[i], demodulate(g.albedo[i]));
}

}  // namespace vantage::render
