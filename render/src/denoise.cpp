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
    const float whole = std::floor(t), f = t - whole;  // 2^−t = 2^−whole · 2^−f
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
    std::vector<Vec3f> irr(n), next(n);
    std::vector<float> var = g.variance, nextVar(n);
    for (size_t i = 0; i < n; ++i) {
        Vec3f a = demodulate(g.albedo[i]);
        irr[i] = {g.color[i].x / a.x, g.color[i].y / a.y, g.color[i].z / a.z};
        float l = luminance(a);
        var[i] /= std::max(l * l, 1e-4f);
    }
    const float kernel[3] = {3.f / 8, 1.f / 4, 1.f / 16};  // B3 spline
    std::vector<float> lum(n);
    for (int it = 0, step = 1; it < iterations; ++it, step *= 2) {
        for (size_t i = 0; i < n; ++i) lum[i] = luminance(irr[i]);
        tbb::parallel_for(0, h, [&](int y) {
            for (int x = 0; x < w; ++x) {
                const size_t p = size_t(y) * size_t(w) + size_t(x);
                if (g.coverage[p] <= 0) {
                    next[p] = irr[p], nextVar[p] = var[p];
                    continue;
                }
                const float lp = lum[p];
                const float lumScale = 1 / (4 * std::sqrt(std::max(var[p], 0.f)) + 1e-3f);
                const float depthScale = 1 / (0.02f * g.depth[p] * float(step) + 1e-6f);
                Vec3f sum{};
                float wsum = 0, vsum = 0;
                for (int dy = -2; dy <= 2; ++dy)
                    for (int dx = -2; dx <= 2; ++dx) {
                        int qx = x + dx * step, qy = y + dy * step;
                        if (qx < 0 || qy < 0 || qx >= w || qy >= h) continue;
                        const size_t q = size_t(qy) * size_t(w) + size_t(qx);
                        if (g.coverage[q] <= 0) continue;
                        float k = kernel[std::abs(dx)] * kernel[std::abs(dy)];
                        float wn = std::max(0.f, dot(g.normal[p], g.normal[q]));
                        for (int i = 0; i < 6; ++i) wn *= wn;  // cos^64
                        Vec3f da = g.albedo[p] - g.albedo[q];
                        // depth, albedo and luminance stops in one exponential
                        float e = std::fabs(g.depth[p] - g.depth[q]) * depthScale + dot(da, da) * 100.f +
                                  std::fabs(lp - lum[q]) * lumScale;
                        float wt = k * wn * expNegative(e);
                        sum += irr[q] * wt;
                        wsum += wt;
                        vsum += wt * wt * var[q];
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
