#include "denoise.hpp"

#include <tbb/parallel_for.h>

#include <cmath>
#include <cstdint>
#include <cstring>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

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

/// The filter's inputs as planes, so eight neighbouring pixels' taps are eight neighbouring
/// floats: guides (normal, albedo, depth, coverage) and, per pass, irradiance, its luminance
/// and variance.
struct Planes {
    explicit Planes(size_t n) : storage(16 * n) {
        float* at = storage.data();
        for (float** plane : {&nx, &ny, &nz, &ax, &ay, &az, &sr, &sm, &so, &depth, &covered, &r, &g, &b, &lum, &var}) *plane = at, at += n;
    }
    engine::LargeVector<float> storage;  // one block: sixteen small ones each faulted in 4 KB pages
    float *nx, *ny, *nz, *ax, *ay, *az, *sr, *sm, *so, *depth, *covered, *r, *g, *b, *lum, *var;
};

constexpr float kKernel[2] = {1.f / 2, 1.f / 4};  // linear B-spline: 3 × 3 taps
// Edge stops per squared difference: albedo's and the surface guide's (roughness, metallic,
// occlusion). A tap 0.1 away in albedo weighs e^−1; in roughness, e^−kSurfaceStop / 100.
constexpr float kAlbedoStop = 100.f, kSurfaceStop = 100.f;

/// One pixel of one pass. filterEight does the same arithmetic in the same order on eight
/// pixels at once, so both give the same bits.
void filterPixel(const Planes& P, int w, int h, int x, int y, int step, engine::LargeVector<Vec3f>& next,
                 engine::LargeVector<float>& nextVar) {
    const size_t p = size_t(y) * size_t(w) + size_t(x);
    if (P.covered[p] == 0) {
        next[p] = {P.r[p], P.g[p], P.b[p]}, nextVar[p] = P.var[p];
        return;
    }
    const float lumScale = 1 / (4 * std::sqrt(std::max(P.var[p], 0.f)) + 1e-3f);
    const float depthScale = 1 / (0.02f * P.depth[p] * float(step) + 1e-6f);
    float sr = 0, sg = 0, sb = 0, wsum = 0, vsum = 0;
    for (int dy = -1; dy <= 1; ++dy) {
        const int qy = y + dy * step;
        if (qy < 0 || qy >= h) continue;
        for (int dx = -1; dx <= 1; ++dx) {
            const int qx = x + dx * step;
            if (qx < 0 || qx >= w) continue;
            const size_t q = size_t(qy) * size_t(w) + size_t(qx);
            if (P.covered[q] == 0) continue;
            float wn = std::max(0.f, P.nx[p] * P.nx[q] + P.ny[p] * P.ny[q] + P.nz[p] * P.nz[q]);
            for (int i = 0; i < 6; ++i) wn *= wn;  // cos^64
            if (wn < 1e-4f) continue;  // a crease: the tap would weigh nothing
            const float k = kKernel[std::abs(dx)] * kKernel[std::abs(dy)];
            const float dax = P.ax[p] - P.ax[q], day = P.ay[p] - P.ay[q], daz = P.az[p] - P.az[q];
            const float dsr = P.sr[p] - P.sr[q], dsm = P.sm[p] - P.sm[q], dso = P.so[p] - P.so[q];
            // depth, albedo, surface and luminance stops in one exponential
            const float e = std::fabs(P.depth[p] - P.depth[q]) * depthScale + (dax * dax + day * day + daz * daz) * kAlbedoStop +
                            (dsr * dsr + dsm * dsm + dso * dso) * kSurfaceStop + std::fabs(P.lum[p] - P.lum[q]) * lumScale;
            const float wt = k * wn * expNegative(e);
            sr += P.r[q] * wt, sg += P.g[q] * wt, sb += P.b[q] * wt;
            wsum += wt;
            vsum += wt * wt * P.var[q];
        }
    }
    if (wsum > 0) {
        const float inv = 1 / wsum;
        next[p] = {sr * inv, sg * inv, sb * inv}, nextVar[p] = vsum / (wsum * wsum);
    } else {
        next[p] = {P.r[p], P.g[p], P.b[p]}, nextVar[p] = P.var[p];
    }
}

#if defined(__x86_64__)
__attribute__((target("avx2"))) inline __m256 expNegative8(__m256 x) {
    const __m256 t = _mm256_mul_ps(_mm256_min_ps(x, _mm256_set1_ps(80.f)), _mm256_set1_ps(1.44269504f));
    const __m256i whole = _mm256_cvttps_epi32(t);
    const __m256 f = _mm256_sub_ps(t, _mm256_cvtepi32_ps(whole));
    const __m256 g = _mm256_mul_ps(f, _mm256_set1_ps(0.69314718f));
    // 1 − g·(1 − g·(½ − g·(1/6 − g·(1/24 − g/120)))), as expNegative nests it
    __m256 q = _mm256_sub_ps(_mm256_set1_ps(1.f / 24), _mm256_mul_ps(g, _mm256_set1_ps(1.f / 120)));
    q = _mm256_sub_ps(_mm256_set1_ps(1.f / 6), _mm256_mul_ps(g, q));
    q = _mm256_sub_ps(_mm256_set1_ps(0.5f), _mm256_mul_ps(g, q));
    q = _mm256_sub_ps(_mm256_set1_ps(1.f), _mm256_mul_ps(g, q));
    q = _mm256_sub_ps(_mm256_set1_ps(1.f), _mm256_mul_ps(g, q));
    return _mm256_castsi256_ps(_mm256_sub_epi32(_mm256_castps_si256(q), _mm256_slli_epi32(whole, 23)));
}

/// filterPixel for pixels x … x + 7 of row y, all with x − step ≥ 0 and x + 7 + step < w.
__attribute__((target("avx2"))) void filterEight(const Planes& P, int w, int h, int x, int y, int step,
                                                  engine::LargeVector<Vec3f>& next, engine::LargeVector<float>& nextVar) {
    const size_t p = size_t(y) * size_t(w) + size_t(x);
    const __m256 zero = _mm256_setzero_ps(), absMask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
    const __m256 coveredP = _mm256_cmp_ps(_mm256_loadu_ps(P.covered + p), zero, _CMP_NEQ_OQ);
    if (_mm256_movemask_ps(coveredP) == 0) {
        for (int k = 0; k < 8; ++k) next[p + size_t(k)] = {P.r[p + size_t(k)], P.g[p + size_t(k)], P.b[p + size_t(k)]}, nextVar[p + size_t(k)] = P.var[p + size_t(k)];
        return;
    }
    const __m256 nxp = _mm256_loadu_ps(P.nx + p), nyp = _mm256_loadu_ps(P.ny + p), nzp = _mm256_loadu_ps(P.nz + p);
    const __m256 axp = _mm256_loadu_ps(P.ax + p), ayp = _mm256_loadu_ps(P.ay + p), azp = _mm256_loadu_ps(P.az + p);
    const __m256 srp = _mm256_loadu_ps(P.sr + p), smp = _mm256_loadu_ps(P.sm + p), sop = _mm256_loadu_ps(P.so + p);
    const __m256 dp = _mm256_loadu_ps(P.depth + p), lp = _mm256_loadu_ps(P.lum + p), vp = _mm256_loadu_ps(P.var + p);
    const __m256 lumScale = _mm256_div_ps(_mm256_set1_ps(1.f), _mm256_add_ps(_mm256_mul_ps(_mm256_set1_ps(4.f), _mm256_sqrt_ps(_mm256_max_ps(vp, zero))), _mm256_set1_ps(1e-3f)));
    const __m256 depthScale = _mm256_div_ps(_mm256_set1_ps(1.f), _mm256_add_ps(_mm256_mul_ps(_mm256_mul_ps(_mm256_set1_ps(0.02f), dp), _mm256_set1_ps(float(step))), _mm256_set1_ps(1e-6f)));
    __m256 sr = zero, sg = zero, sb = zero, wsum = zero, vsum = zero;
    for (int dy = -1; dy <= 1; ++dy) {
        const int qy = y + dy * step;
        if (qy < 0 || qy >= h) continue;
        for (int dx = -1; dx <= 1; ++dx) {
            const size_t q = size_t(qy) * size_t(w) + size_t(x + dx * step);
            const __m256 coveredQ = _mm256_cmp_ps(_mm256_loadu_ps(P.covered + q), zero, _CMP_NEQ_OQ);
            __m256 wn = _mm256_max_ps(zero, _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(nxp, _mm256_loadu_ps(P.nx + q)), _mm256_mul_ps(nyp, _mm256_loadu_ps(P.ny + q))), _mm256_mul_ps(nzp, _mm256_loadu_ps(P.nz + q))));
            for (int i = 0; i < 6; ++i) wn = _mm256_mul_ps(wn, wn);
            const __m256 use = _mm256_and_ps(coveredQ, _mm256_cmp_ps(wn, _mm256_set1_ps(1e-4f), _CMP_GE_OQ));
            if (_mm256_movemask_ps(use) == 0) continue;
            const __m256 k = _mm256_set1_ps(kKernel[std::abs(dx)] * kKernel[std::abs(dy)]);
            const __m256 dax = _mm256_sub_ps(axp, _mm256_loadu_ps(P.ax + q)), day = _mm256_sub_ps(ayp, _mm256_loadu_ps(P.ay + q)), daz = _mm256_sub_ps(azp, _mm256_loadu_ps(P.az + q));
            const __m256 da2 = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(dax, dax), _mm256_mul_ps(day, day)), _mm256_mul_ps(daz, daz));
            const __m256 dsr = _mm256_sub_ps(srp, _mm256_loadu_ps(P.sr + q)), dsm = _mm256_sub_ps(smp, _mm256_loadu_ps(P.sm + q)), dso = _mm256_sub_ps(sop, _mm256_loadu_ps(P.so + q));
            const __m256 ds2 = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(dsr, dsr), _mm256_mul_ps(dsm, dsm)), _mm256_mul_ps(dso, dso));
            // the scalar path's order: ((depth + albedo) + surface) + luminance
            const __m256 e = _mm256_add_ps(_mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(_mm256_and_ps(absMask, _mm256_sub_ps(dp, _mm256_loadu_ps(P.depth + q))), depthScale),
                                                                       _mm256_mul_ps(da2, _mm256_set1_ps(kAlbedoStop))),
                                                         _mm256_mul_ps(ds2, _mm256_set1_ps(kSurfaceStop))),
                                           _mm256_mul_ps(_mm256_and_ps(absMask, _mm256_sub_ps(lp, _mm256_loadu_ps(P.lum + q))), lumScale));
            const __m256 wt = _mm256_and_ps(use, _mm256_mul_ps(_mm256_mul_ps(k, wn), expNegative8(e)));
            sr = _mm256_add_ps(sr, _mm256_mul_ps(_mm256_loadu_ps(P.r + q), wt));
            sg = _mm256_add_ps(sg, _mm256_mul_ps(_mm256_loadu_ps(P.g + q), wt));
            sb = _mm256_add_ps(sb, _mm256_mul_ps(_mm256_loadu_ps(P.b + q), wt));
            wsum = _mm256_add_ps(wsum, wt);
            vsum = _mm256_add_ps(vsum, _mm256_mul_ps(_mm256_mul_ps(wt, wt), _mm256_loadu_ps(P.var + q)));
        }
    }
    alignas(32) float r[8], gg[8], b[8], ws[8], vs[8], cov[8];
    _mm256_store_ps(r, sr), _mm256_store_ps(gg, sg), _mm256_store_ps(b, sb), _mm256_store_ps(ws, wsum), _mm256_store_ps(vs, vsum);
    _mm256_store_ps(cov, coveredP);
    for (int k = 0; k < 8; ++k) {
        const size_t i = p + size_t(k);
        if (cov[k] == 0 || !(ws[k] > 0)) {
            next[i] = {P.r[i], P.g[i], P.b[i]}, nextVar[i] = P.var[i];
            continue;
        }
        const float inv = 1 / ws[k];
        next[i] = {r[k] * inv, gg[k] * inv, b[k] * inv}, nextVar[i] = vs[k] / (ws[k] * ws[k]);
    }
}
#endif

/// The intercept of the weighted least-squares fit whose normal equations are A·β = B (A's
/// upper triangle, K × K, A[0][0] > 0; B: three right-hand sides), with `ridge` × A[0][0] added
/// to the slopes' diagonal; never below 0 (a fit overshoots where the light is not linear in
/// the features). A feature that the earlier ones already explain (a pivot under 1e-9 of
/// A[0][0]: all depths equal, or all normals) is left out of the fit.
template <int K>
Vec3f fitIntercept(float (&A)[K][K], const float (&B)[K][3], float ridge) {
    for (int i = 1; i < K; ++i) A[i][i] += ridge * A[0][0];
    double L[K][K] = {};  // A = L·Lᵀ over the features kept (in double: the sums are float)
    bool dropped[K] = {};
    for (int j = 0; j < K; ++j) {
        double d = A[j][j];
        for (int k = 0; k < j; ++k) d -= L[j][k] * L[j][k];
        if (!(d > 1e-9 * A[0][0])) {  // as if its column were absent: L's row and column 0, pivot 1
            dropped[j] = true;
            for (int k = 0; k < j; ++k) L[j][k] = 0;
            L[j][j] = 1;
            continue;
        }
        L[j][j] = std::sqrt(d);
        for (int i = j + 1; i < K; ++i) {
            double v = A[j][i];
            for (int k = 0; k < j; ++k) v -= L[i][k] * L[j][k];
            L[i][j] = v / L[j][j];
        }
    }
    float beta0[3];
    for (int c = 0; c < 3; ++c) {
        double z[K], b[K];
        for (int i = 0; i < K; ++i) {  // L·z = B
            double v = B[i][c];
            for (int k = 0; k < i; ++k) v -= L[i][k] * z[k];
            z[i] = dropped[i] ? 0 : v / L[i][i];
        }
        for (int i = K - 1; i >= 0; --i) {  // Lᵀ·b = z
            double v = z[i];
            for (int k = i + 1; k < K; ++k) v -= L[k][i] * b[k];
            b[i] = v / L[i][i];
        }
        beta0[c] = std::max(0.f, float(b[0]));
    }
    return {beta0[0], beta0[1], beta0[2]};
}

/// The weights and features of DenoiseOptions' regression, shared by its scalar and eight-wide
/// paths.
struct RegressionSetup {
    static constexpr int K = 5;  // 1, nx, ny, nz, relative depth
    const DenoiseOptions& o;
    int r;
    float invTwoSigma2;  // 1 / (2σ²), σ = r / 2
    bool wholePower;     // cos^power by squaring (std::pow was most of the filter's time)
    explicit RegressionSetup(const DenoiseOptions& options)
        : o(options), r(options.regressionRadius), invTwoSigma2(2.f / (float(r) * float(r))),
          wholePower(options.regressionNormalPower == std::floor(options.regressionNormalPower) && options.regressionNormalPower <= 64) {}
    float power(float c) const {
        if (!wholePower) return std::pow(c, o.regressionNormalPower);
        float result = 1, base = c;
        for (int e = int(o.regressionNormalPower); e > 0; e >>= 1, base *= base)
            if (e & 1) result *= base;
        return result;
    }
};

/// The regression's input as planes (its colour and luminance), beside the guides' Planes.
struct RegressionInput {
    engine::LargeVector<float> r, g, b, lum;
    explicit RegressionInput(const engine::LargeVector<Vec3f>& in) : r(in.size()), g(in.size()), b(in.size()), lum(in.size()) {
        for (size_t i = 0; i < in.size(); ++i) r[i] = in[i].x, g[i] = in[i].y, b[i] = in[i].z, lum[i] = luminance(in[i]);
    }
};

/// One pixel of the regression (see regress).
Vec3f regressPixel(const Planes& P, const RegressionInput& in, const engine::LargeVector<float>& var, const RegressionSetup& s,
                   int w, int h, int x, int y) {
    constexpr int K = RegressionSetup::K;
    const int r = s.r;
    const size_t p = size_t(y) * size_t(w) + size_t(x);
    // Sums in float (25 taps of weights ≤ 1 and features ≤ 2: ample), the solve in double.
    float A[K][K] = {}, B[K][3] = {};
    const float depthScale = 1 / (0.02f * P.depth[p] * float(r) + 1e-6f), invDepth = 1 / std::max(P.depth[p], 1e-6f);
    const float lumScale = s.o.regressionLuminanceStop > 0 ? 1 / (s.o.regressionLuminanceStop * std::sqrt(std::max(var[p], 0.f)) + 1e-3f) : 0.f;
    const float lumP = in.lum[p];
    for (int qy = std::max(0, y - r); qy <= std::min(h - 1, y + r); ++qy)
        for (int qx = std::max(0, x - r); qx <= std::min(w - 1, x + r); ++qx) {
            const size_t q = size_t(qy) * size_t(w) + size_t(qx);
            if (P.covered[q] == 0) continue;
            const float c = P.nx[p] * P.nx[q] + P.ny[p] * P.ny[q] + P.nz[p] * P.nz[q];
            if (!(c > 0)) continue;  // facing away: another surface
            const float dax = P.ax[p] - P.ax[q], day = P.ay[p] - P.ay[q], daz = P.az[p] - P.az[q];
            const float dsr = P.sr[p] - P.sr[q], dsm = P.sm[p] - P.sm[q], dso = P.so[p] - P.so[q];
            const float dx = float(qx - x), dy = float(qy - y);
            const float e = (dx * dx + dy * dy) * s.invTwoSigma2 + (dax * dax + day * day + daz * daz) * kAlbedoStop +
                            (dsr * dsr + dsm * dsm + dso * dso) * kSurfaceStop + std::fabs(P.depth[p] - P.depth[q]) * depthScale +
                            std::fabs(lumP - in.lum[q]) * lumScale;
            const float wt = s.power(c) * expNegative(e);
            if (!(wt > 1e-6f)) continue;
            const float f[K] = {1, P.nx[q] - P.nx[p], P.ny[q] - P.ny[p], P.nz[q] - P.nz[p], (P.depth[q] - P.depth[p]) * invDepth};
            for (int i = 0; i < K; ++i) {
                const float wf = wt * f[i];
                for (int j = i; j < K; ++j) A[i][j] += wf * f[j];
                B[i][0] += wf * in.r[q], B[i][1] += wf * in.g[q], B[i][2] += wf * in.b[q];
            }
        }
    return A[0][0] > 0 ? fitIntercept(A, B, s.o.regressionRidge) : Vec3f{in.r[p], in.g[p], in.b[p]};
}

#if defined(__x86_64__)
/// regressPixel for pixels x … x + 7 of row y, all with x − r ≥ 0 and x + 7 + r < w: the same
/// arithmetic in the same order per pixel (a tap another pixel skips adds zeros), so the same
/// bits; the sums eight pixels at a time, each pixel's solve on its own.
__attribute__((target("avx2"))) void regressEight(const Planes& P, const RegressionInput& in, const engine::LargeVector<float>& var,
                                                   const RegressionSetup& s, int w, int h, int x, int y,
                                                   const engine::LargeVector<Vec3f>& original, engine::LargeVector<Vec3f>& out) {
    constexpr int K = RegressionSetup::K;
    const int r = s.r;
    const size_t p = size_t(y) * size_t(w) + size_t(x);
    const __m256 zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1.f), absMask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
    const __m256 coveredP = _mm256_cmp_ps(_mm256_loadu_ps(P.covered + p), zero, _CMP_NEQ_OQ);
    if (_mm256_movemask_ps(coveredP) == 0) {
        for (int k = 0; k < 8; ++k) out[p + size_t(k)] = original[p + size_t(k)];
        return;
    }
    const __m256 nxp = _mm256_loadu_ps(P.nx + p), nyp = _mm256_loadu_ps(P.ny + p), nzp = _mm256_loadu_ps(P.nz + p);
    const __m256 axp = _mm256_loadu_ps(P.ax + p), ayp = _mm256_loadu_ps(P.ay + p), azp = _mm256_loadu_ps(P.az + p);
    const __m256 srp = _mm256_loadu_ps(P.sr + p), smp = _mm256_loadu_ps(P.sm + p), sop = _mm256_loadu_ps(P.so + p);
    const __m256 dp = _mm256_loadu_ps(P.depth + p), lp = _mm256_loadu_ps(in.lum.data() + p);
    const __m256 depthScale = _mm256_div_ps(one, _mm256_add_ps(_mm256_mul_ps(_mm256_mul_ps(_mm256_set1_ps(0.02f), dp), _mm256_set1_ps(float(r))), _mm256_set1_ps(1e-6f)));
    const __m256 invDepth = _mm256_div_ps(one, _mm256_max_ps(dp, _mm256_set1_ps(1e-6f)));
    __m256 lumScale = zero;
    if (s.o.regressionLuminanceStop > 0) {
        const __m256 sd = _mm256_sqrt_ps(_mm256_max_ps(_mm256_loadu_ps(var.data() + p), zero));
        lumScale = _mm256_div_ps(one, _mm256_add_ps(_mm256_mul_ps(_mm256_set1_ps(s.o.regressionLuminanceStop), sd), _mm256_set1_ps(1e-3f)));
    }
    __m256 A[K][K], B[K][3];
    for (int i = 0; i < K; ++i) {
        for (int j = 0; j < K; ++j) A[i][j] = zero;
        B[i][0] = B[i][1] = B[i][2] = zero;
    }
    for (int qy = std::max(0, y - r); qy <= std::min(h - 1, y + r); ++qy)
        for (int qx = x - r; qx <= x + r; ++qx) {
            const size_t q = size_t(qy) * size_t(w) + size_t(qx);
            const __m256 coveredQ = _mm256_cmp_ps(_mm256_loadu_ps(P.covered + q), zero, _CMP_NEQ_OQ);
            const __m256 nxq = _mm256_loadu_ps(P.nx + q), nyq = _mm256_loadu_ps(P.ny + q), nzq = _mm256_loadu_ps(P.nz + q);
            const __m256 c = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(nxp, nxq), _mm256_mul_ps(nyp, nyq)), _mm256_mul_ps(nzp, nzq));
            const __m256 facing = _mm256_and_ps(coveredQ, _mm256_cmp_ps(c, zero, _CMP_GT_OQ));
            if (_mm256_movemask_ps(facing) == 0) continue;
            const __m256 dax = _mm256_sub_ps(axp, _mm256_loadu_ps(P.ax + q)), day = _mm256_sub_ps(ayp, _mm256_loadu_ps(P.ay + q)),
                         daz = _mm256_sub_ps(azp, _mm256_loadu_ps(P.az + q));
            const __m256 dsr = _mm256_sub_ps(srp, _mm256_loadu_ps(P.sr + q)), dsm = _mm256_sub_ps(smp, _mm256_loadu_ps(P.sm + q)),
                         dso = _mm256_sub_ps(sop, _mm256_loadu_ps(P.so + q));
            const float dx = float(qx - x), dy = float(qy - y);
            const __m256 dq = _mm256_loadu_ps(P.depth + q);
            // the scalar path's order: (((space + albedo) + surface) + depth) + luminance
            const __m256 da2 = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(dax, dax), _mm256_mul_ps(day, day)), _mm256_mul_ps(daz, daz));
            const __m256 ds2 = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(dsr, dsr), _mm256_mul_ps(dsm, dsm)), _mm256_mul_ps(dso, dso));
            __m256 e = _mm256_add_ps(_mm256_set1_ps((dx * dx + dy * dy) * s.invTwoSigma2), _mm256_mul_ps(da2, _mm256_set1_ps(kAlbedoStop)));
            e = _mm256_add_ps(e, _mm256_mul_ps(ds2, _mm256_set1_ps(kSurfaceStop)));
            e = _mm256_add_ps(e, _mm256_mul_ps(_mm256_and_ps(absMask, _mm256_sub_ps(dp, dq)), depthScale));
            e = _mm256_add_ps(e, _mm256_mul_ps(_mm256_and_ps(absMask, _mm256_sub_ps(lp, _mm256_loadu_ps(in.lum.data() + q))), lumScale));
            // cos^power by the scalar path's squarings (wholePower is checked by the caller)
            __m256 pw = one, base = c;
            for (int k = int(s.o.regressionNormalPower); k > 0; k >>= 1, base = _mm256_mul_ps(base, base))
                if (k & 1) pw = _mm256_mul_ps(pw, base);
            __m256 wt = _mm256_mul_ps(pw, expNegative8(e));
            const __m256 use = _mm256_and_ps(facing, _mm256_cmp_ps(wt, _mm256_set1_ps(1e-6f), _CMP_GT_OQ));
            if (_mm256_movemask_ps(use) == 0) continue;
            wt = _mm256_and_ps(use, wt);
            const __m256 f[K] = {one, _mm256_sub_ps(nxq, nxp), _mm256_sub_ps(nyq, nyp), _mm256_sub_ps(nzq, nzp),
                                 _mm256_mul_ps(_mm256_sub_ps(dq, dp), invDepth)};
            const __m256 cr = _mm256_loadu_ps(in.r.data() + q), cg = _mm256_loadu_ps(in.g.data() + q), cb = _mm256_loadu_ps(in.b.data() + q);
            for (int i = 0; i < K; ++i) {
                const __m256 wf = _mm256_mul_ps(wt, f[i]);
                for (int j = i; j < K; ++j) A[i][j] = _mm256_add_ps(A[i][j], _mm256_mul_ps(wf, f[j]));
                B[i][0] = _mm256_add_ps(B[i][0], _mm256_mul_ps(wf, cr));
                B[i][1] = _mm256_add_ps(B[i][1], _mm256_mul_ps(wf, cg));
                B[i][2] = _mm256_add_ps(B[i][2], _mm256_mul_ps(wf, cb));
            }
        }
    alignas(32) float a[K][K][8], b[K][3][8], cov[8];
    for (int i = 0; i < K; ++i) {
        for (int j = i; j < K; ++j) _mm256_store_ps(a[i][j], A[i][j]);
        for (int c = 0; c < 3; ++c) _mm256_store_ps(b[i][c], B[i][c]);
    }
    _mm256_store_ps(cov, coveredP);
    for (int k = 0; k < 8; ++k) {
        const size_t i = p + size_t(k);
        if (cov[k] == 0) {
            out[i] = original[i];
            continue;
        }
        float Ak[K][K] = {}, Bk[K][3];
        for (int m = 0; m < K; ++m) {
            for (int j = m; j < K; ++j) Ak[m][j] = a[m][j][k];
            for (int c = 0; c < 3; ++c) Bk[m][c] = b[m][c][k];
        }
        out[i] = Ak[0][0] > 0 ? fitIntercept(Ak, Bk, s.o.regressionRidge) : original[i];
    }
}
#endif

/// DenoiseOptions' regression of `in` into `out` (see denoise.hpp): at each covered pixel, the
/// covered pixels of its (2r + 1)² window weighted by a Gaussian of σ = r / 2, the albedo,
/// surface and depth stops, cos^normalPower of the normals' angle and the luminance stop on
/// `var` (the variance of `in`'s luminance); features 1, the normal and the relative depth, all
/// relative to the centre's, so the fit's intercept is the centre's value. Solved in double by
/// Cholesky with a ridge on the slopes; the mean of the taps where it is singular. Written here:
/// no Debian library has a per-pixel regression filter. Eight pixels at a time with AVX2 (the
/// same bits), which made it about four times faster.
void regress(const Planes& P, int w, int h, const engine::LargeVector<Vec3f>& in, const engine::LargeVector<float>& var,
             const DenoiseOptions& o, engine::LargeVector<Vec3f>& out) {
    const RegressionSetup setup(o);
    const RegressionInput input(in);
    tbb::parallel_for(0, h, [&](int y) {
        auto single = [&](int x) {
            const size_t p = size_t(y) * size_t(w) + size_t(x);
            out[p] = P.covered[p] == 0 ? in[p] : regressPixel(P, input, var, setup, w, h, x, y);
        };
        int x = 0;
#if defined(__x86_64__)
        static const bool avx2 = __builtin_cpu_supports("avx2");
        if (avx2 && o.vectorised && setup.wholePower && w >= 2 * setup.r + 8) {
            for (; x < setup.r; ++x) single(x);
            for (; x + setup.r + 8 <= w; x += 8) regressEight(P, input, var, setup, w, h, x, y, in, out);
        }
#endif
        for (; x < w; ++x) single(x);
    });
}

}  // namespace

void denoise(GuideBuffers& g, const DenoiseOptions& o) {
    const int w = g.width, h = g.height;
    const size_t n = size_t(w) * size_t(h);
    auto demodulate = [](Vec3f a) { return Vec3f{std::max(a.x, 0.02f), std::max(a.y, 0.02f), std::max(a.z, 0.02f)}; };
    engine::LargeVector<Vec3f> irr(n), next(n);
    engine::LargeVector<float> var = g.variance, nextVar(n);
    // What the first hits emit is left out of the filter and added back: it is the emissive
    // texture as seen, with no light transport noise, and filtering it blurred emissive detail
    // (DamagedHelmet's lit rings and visor markings).
    const bool emissive = g.emission.size() == n;
    for (size_t i = 0; i < n; ++i) {
        Vec3f a = demodulate(g.albedo[i]);
        const Vec3f c = emissive ? g.color[i] - g.emission[i] : g.color[i];
        irr[i] = {c.x / a.x, c.y / a.y, c.z / a.z};
        float l = luminance(a);
        var[i] /= std::max(l * l, 1e-4f);
    }
    Planes planes(n);
    for (size_t i = 0; i < n; ++i) {
        planes.nx[i] = g.normal[i].x, planes.ny[i] = g.normal[i].y, planes.nz[i] = g.normal[i].z;
        planes.ax[i] = g.albedo[i].x, planes.ay[i] = g.albedo[i].y, planes.az[i] = g.albedo[i].z;
        const Vec3f surface = g.surface.size() == n ? g.surface[i] : Vec3f{};
        planes.sr[i] = surface.x, planes.sm[i] = surface.y, planes.so[i] = surface.z;
        planes.depth[i] = g.depth[i], planes.covered[i] = g.coverage[i] > 0 ? 1.f : 0.f;
    }
    for (int it = 0, step = 1; it < o.iterations; ++it, step *= 2) {
        for (size_t i = 0; i < n; ++i) {
            planes.r[i] = irr[i].x, planes.g[i] = irr[i].y, planes.b[i] = irr[i].z;
            planes.lum[i] = luminance(irr[i]), planes.var[i] = var[i];
        }
        tbb::parallel_for(0, h, [&](int y) {
            int x = 0;
#if defined(__x86_64__)
            static const bool avx2 = __builtin_cpu_supports("avx2");
            if (avx2 && o.vectorised && w >= 2 * step + 8) {
                for (; x < step; ++x) filterPixel(planes, w, h, x, y, step, next, nextVar);
                for (; x + step + 8 <= w; x += 8) filterEight(planes, w, h, x, y, step, next, nextVar);
            }
#endif
            for (; x < w; ++x) filterPixel(planes, w, h, x, y, step, next, nextVar);
        });
        std::swap(irr, next);
        std::swap(var, nextVar);
    }
    if (o.regressionRadius > 0) {
        regress(planes, w, h, irr, var, o, next);
        std::swap(irr, next);
    }
    for (size_t i = 0; i < n; ++i) {
        g.color[i] = mul(irr[i], demodulate(g.albedo[i]));
        if (emissive) g.color[i] += g.emission[i];
    }
}

}  // namespace vantage::render
