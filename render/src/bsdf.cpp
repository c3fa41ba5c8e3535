#include "bsdf.hpp"

#include <algorithm>

namespace vantage::render {
namespace {

float ggxD(float cosH, float alpha) {
    float a2 = alpha * alpha, d = cosH * cosH * (a2 - 1) + 1;
    return a2 / (kPi * d * d);
}

float ggxLambda(float cosTheta, float alpha) {
    float c2 = cosTheta * cosTheta;
    if (c2 <= 0) return 1e30f;
    float t2 = std::max(0.f, 1 - c2) / c2;
    return 0.5f * (-1 + std::sqrt(1 + alpha * alpha * t2));
}

float schlickWeight(float cosTheta) {
    float m = std::clamp(1 - cosTheta, 0.f, 1.f), m2 = m * m;
    return m2 * m2 * m;
}

float alphaOf(float roughness) {
    float r = std::clamp(roughness, 0.02f, 1.f);
    return r * r;
}

/// Visible-normal sampling (Heitz 2018), in the local frame with wo.z > 0. Inlined into its two
/// callers: out of line, the tables took 57 ms to build instead of 45.
[[gnu::always_inline]] inline Vec3f sampleVisibleNormal(Vec3f wo, float alpha, Vec2f u) {
    Vec3f vh = normalize({alpha * wo.x, alpha * wo.y, wo.z});
    float lensq = vh.x * vh.x + vh.y * vh.y;
    Vec3f t1 = lensq > 0 ? Vec3f{-vh.y, vh.x, 0} * (1 / std::sqrt(lensq)) : Vec3f{1, 0, 0};
    Vec3f t2 = cross(vh, t1);
    const float r = std::sqrt(u.x);
    const Vec2f cs = cosSin2Pi(u.y);
    float p1 = r * cs.x, p2 = r * cs.y;
    float s = 0.5f * (1 + vh.z);
    p2 = (1 - s) * std::sqrt(std::max(0.f, 1 - p1 * p1)) + s * p2;
    Vec3f nh = t1 * p1 + t2 * p2 + vh * std::sqrt(std::max(0.f, 1 - p1 * p1 - p2 * p2));
    return normalize({alpha * nh.x, alpha * nh.y, std::max(1e-6f, nh.z)});
}

}  // namespace

EnergyTables::EnergyTables() {
    // A stratified grid per entry, kRadial × kAzimuthal over the visible-normal sampler's disc.
    // The radial number is warped, u = 1 − (1 − t)², t on the grid (weight du/dt = 2 (1 − t)):
    // near u = 1 lie GGX's long tail of steep normals, which reflect below the horizon, and a
    // uniform grid put one row over it and overestimated the albedo by 1 % at roughness 0.3
    // (the white metal furnace came back 1 % dark; brute-force quadrature of eval() agreed).
    // Warped, the same 16 × 16 samples integrate eval() to 1 within 0.15 % at roughness 0.3
    // and 1; 32 radial rows gained under 0.1 % for twice the time.
    constexpr int kRadial = 16, kAzimuthal = 16;
    for (int ri = 0; ri < kSize; ++ri) {
        float roughness = rowRoughness(ri);
        float alpha = alphaOf(roughness);
        double avg = 0;
        for (int mi = 0; mi < kSize; ++mi) {
            float mu = (float(mi) + 0.5f) / kSize;
            Vec3f wo{std::sqrt(1 - mu * mu), 0, mu};
            double a = 0, b = 0;
            for (int k = 0; k < kRadial * kAzimuthal; ++k) {
                const float t = (float(k / kAzimuthal) + 0.5f) / kRadial, weight = 2 * (1 - t);
                Vec2f u{1 - (1 - t) * (1 - t), (float(k % kAzimuthal) + 0.5f) / kAzimuthal};
                Vec3f h = sampleVisibleNormal(wo, alpha, u);
                Vec3f wi = h * (2 * dot(wo, h)) - wo;
                if (wi.z <= 0) continue;
                // weight = F · G2 / G1(wo) for this estimator
                float g2 = 1 / (1 + ggxLambda(wo.z, alpha) + ggxLambda(wi.z, alpha));
                float g1 = 1 / (1 + ggxLambda(wo.z, alpha));
                float w = weight * g2 / g1, fw = schlickWeight(dot(wo, h));
                a += w * (1 - fw), b += w * fw;
            }
            constexpr int kSamples = kRadial * kAzimuthal;
            ab_[size_t(ri * kSize + mi)] = {float(a / kSamples), float(b / kSamples)};
            albedo_[size_t(ri * kSize + mi)] = ab_[size_t(ri * kSize + mi)].x + ab_[size_t(ri * kSize + mi)].y;
            avg += 2 * double(mu) * (a + b) / kSamples / kSize;
        }
        average_[size_t(ri)] = float(avg);
    }
    // The multiple-scattering lobe's shape per bin, (1 − E)·cos θ with E as albedo() gives it,
    // floored so that no direction has zero density.
    for (int ri = 0; ri < kSize; ++ri) {
        double total = 0;
        float* cdf = &multipleCdf_[size_t(ri * (kMultipleBins + 1))];
        for (int bin = 0; bin < kMultipleBins; ++bin) {
            const float mu = (float(bin) + 0.5f) / kMultipleBins;
            total += double(std::max(1e-4f, 1 - albedo(mu, Row{ri, ri, 0})) * mu);
            cdf[bin + 1] = float(total);
        }
        for (int bin = 1; bin <= kMultipleBins; ++bin) cdf[bin] = float(double(cdf[bin]) / total);
        cdf[kMultipleBins] = 1;
    }
}

const EnergyTables& EnergyTables::shared() {
    static const EnergyTables tables;
    return tables;
}

float EnergyTables::rowRoughness(int row) { return float(row) / (kSize - 1); }

EnergyTables::Row EnergyTables::row(float roughness) const {
    const float y = std::clamp(roughness * (kSize - 1), 0.f, float(kSize - 1));
    Row r;
    r.lo = int(y), r.hi = std::min(r.lo + 1, kSize - 1), r.t = y - float(r.lo);
    return r;
}

int EnergyTables::column(float cosTheta, float& t) {
    const float x = std::clamp(cosTheta * kSize - 0.5f, 0.f, float(kSize - 1));
    const int x0 = std::min(int(x), kSize - 2);  // x0 + 1 is a column; at the last, t = 1
    t = x - float(x0);
    return x0;
}

Vec2f EnergyTables::singleScatter(float cosTheta, Row r) const {
    float fx;
    const int x0 = column(cosTheta, fx);
    auto mix = [](Vec2f p, Vec2f q, float t) { return Vec2f{p.x + (q.x - p.x) * t, p.y + (q.y - p.y) * t}; };
    const Vec2f* lo = &ab_[size_t(r.lo * kSize + x0)];
    const Vec2f* hi = &ab_[size_t(r.hi * kSize + x0)];
    return mix(mix(lo[0], lo[1], fx), mix(hi[0], hi[1], fx), r.t);
}

float EnergyTables::albedo(float cosTheta, Row r) const {
    float fx;
    const int x0 = column(cosTheta, fx);
    const float* lo = &albedo_[size_t(r.lo * kSize + x0)];
    const float* hi = &albedo_[size_t(r.hi * kSize + x0)];
    const float a = lo[0] + (lo[1] - lo[0]) * fx, b = hi[0] + (hi[1] - hi[0]) * fx;
    return a + (b - a) * r.t;
}

float EnergyTables::average(Row r) const { return average_[size_t(r.lo)] * (1 - r.t) + average_[size_t(r.hi)] * r.t; }

Vec3f EnergyTables::sampleMultiple(Vec2f u, Row r) const {
    const float* cdf = &multipleCdf_[size_t(nearest(r) * (kMultipleBins + 1))];
    const int bin = std::clamp(int(std::upper_bound(cdf, cdf + kMultipleBins + 1, u.x) - cdf) - 1, 0, kMultipleBins - 1);
    const float width = cdf[bin + 1] - cdf[bin];
    const float within = width > 0 ? std::clamp((u.x - cdf[bin]) / width, 0.f, 1.f) : 0.5f;
    const float cosTheta = std::clamp((float(bin) + within) / kMultipleBins, 1e-6f, 1.f);
    const float sinTheta = std::sqrt(std::max(0.f, 1 - cosTheta * cosTheta));
    const Vec2f cs = cosSin2Pi(u.y);
    return {sinTheta * cs.x, sinTheta * cs.y, cosTheta};
}

float EnergyTables::multiplePdf(float cosTheta, Row r) const {
    // A bin's share of the normalized CDF, per unit cos θ, per radian of azimuth: the density
    // sampleMultiple draws from, read off the same numbers.
    const float* cdf = &multipleCdf_[size_t(nearest(r) * (kMultipleBins + 1))];
    const int bin = std::clamp(int(cosTheta * kMultipleBins), 0, kMultipleBins - 1);
    return (cdf[bin + 1] - cdf[bin]) * (kMultipleBins / (2 * kPi));
}

MaterialTerms::MaterialTerms(const Material& m, const EnergyTables& tables) : material(m) {
    const float roughness = std::clamp(m.roughness, 0.02f, 1.f);
    alpha = alphaOf(roughness);
    row = tables.row(roughness);
    const float metal = std::clamp(m.metallic, 0.f, 1.f);
    f0 = lerp({0.04f, 0.04f, 0.04f}, m.baseColor, metal);
    eAvg = tables.average(row);
    // Kulla-Conty: the energy single scattering loses, coloured by the average Fresnel.
    Vec3f fAvg = f0 * (20.f / 21) + Vec3f{1, 1, 1} * (1.f / 21);
    auto msFactor = [&](float f) { return f * f * eAvg / std::max(1e-4f, 1 - f * (1 - eAvg)); };
    msScale = {msFactor(fAvg.x), msFactor(fAvg.y), msFactor(fAvg.z)};
    diffuseColor = m.baseColor * (1 - metal);
}

Bsdf::Bsdf(const MaterialTerms& m, const Frame& shading, Vec3f wo, const EnergyTables& tables)
    : frame_(shading), alpha_(m.alpha), f0_(m.f0), msScale_(m.msScale), tables_(tables), row_(m.row) {
    wo_ = frame_.toLocal(wo);
    wo_.z = std::max(wo_.z, 1e-4f);
    wo_ = normalize(wo_);
    lambdaO_ = ggxLambda(wo_.z, alpha_);
    Vec2f ab = tables_.singleScatter(wo_.z, row_);
    const float e1o = ab.x + ab.y;
    msNorm_ = (1 - e1o) / (kPi * std::max(1e-4f, 1 - m.eAvg));
    const Vec3f single = f0_ * ab.x + Vec3f{ab.y, ab.y, ab.y}, multiple = msScale_ * (1 - e1o);
    specularAlbedo_ = single + multiple;
    Vec3f left = Vec3f{1, 1, 1} - specularAlbedo_;
    left = {std::max(0.f, left.x), std::max(0.f, left.y), std::max(0.f, left.z)};
    diffuseAlbedo_ = mul(m.diffuseColor, left);
    diffuse_ = diffuseAlbedo_ * (1 / kPi);
    // Each lobe is sampled by its own shape (single scattering by visible normals, the diffuse
    // base by cosine, multiple scattering by its table) and chosen by its albedo, so that a
    // sample's weight stays near the BSDF's albedo. Sampling rough metal's multiple scattering
    // by visible normals gave weights of several per bounce, which compounded over the bounces
    // of a white metal (glTF's default material) into fireflies; sampling it by cosine, weights
    // of hundreds at grazing angles. No floor for the other lobes: on a smooth metal their share
    // is a few thousandths or less, and a fixed 5 % of bounces spent on them came back with
    // almost no weight (speckle on chrome). The 5 % floor of visible normals keeps a
    // dielectric's highlight sampled however dark its base.
    const float s = luminance(single), d = luminance(diffuseAlbedo_), ms = luminance(multiple);
    singleChance_ = s + d + ms > 0 ? std::clamp(s / (s + d + ms), 0.05f, 1.f) : 1.f;
    diffuseChance_ = d + ms > 0 ? (1 - singleChance_) * d / (d + ms) : 0.f;
    multipleChance_ = std::max(0.f, 1 - singleChance_ - diffuseChance_);
}

float Bsdf::mixturePdf(const Half& hd, float cosThetaI) const {
    float p = singleChance_ * specularPdf(hd) + diffuseChance_ * cosThetaI / kPi;
    if (multipleChance_ > 0) p += multipleChance_ * tables_.multiplePdf(cosThetaI, row_);
    return p;
}

Bsdf::Half Bsdf::half(Vec3f wi) const {
    const Vec3f h = normalize(wo_ + wi);
    return {h, ggxD(h.z, alpha_)};
}

Vec3f Bsdf::specular(Vec3f wi, const Half& hd) const {
    if (wi.z <= 0) return {};
    float g2 = 1 / (1 + lambdaO_ + ggxLambda(wi.z, alpha_));
    float fw = schlickWeight(dot(wo_, hd.h));
    Vec3f f = f0_ * (1 - fw) + Vec3f{fw, fw, fw};
    Vec3f single = f * (hd.d * g2 / (4 * wo_.z * wi.z));
    float ms = msNorm_ * (1 - tables_.albedo(wi.z, row_));
    return single + msScale_ * ms;
}

float Bsdf::specularPdf(const Half& hd) const {
    float g1 = 1 / (1 + lambdaO_);
    return g1 * hd.d / (4 * wo_.z);
}

Vec3f Bsdf::eval(Vec3f wiWorld) const {
    float unused;
    return evalWithPdf(wiWorld, unused);
}

float Bsdf::pdf(Vec3f wiWorld) const {
    Vec3f wi = frame_.toLocal(wiWorld);
    if (wi.z <= 0) return 0;
    return mixturePdf(half(wi), wi.z);
}

Vec3f Bsdf::evalWithPdf(Vec3f wiWorld, float& pdf) const {
    Vec3f wi = frame_.toLocal(wiWorld);
    pdf = 0;
    if (wi.z <= 0) return {};
    const Half hd = half(wi);
    pdf = mixturePdf(hd, wi.z);
    return (specular(wi, hd) + diffuse_) * wi.z;
}

Bsdf::Sample Bsdf::sample(Vec2f u, float uLobe) const {
    Sample s;
    Vec3f wi;
    if (uLobe < singleChance_) {
        Vec3f h = sampleVisibleNormal(wo_, alpha_, u);
        wi = h * (2 * dot(wo_, h)) - wo_;
    } else if (uLobe < singleChance_ + diffuseChance_) {
        wi = cosineHemisphere(u);
    } else {
        wi = tables_.sampleMultiple(u, row_);
    }
    if (wi.z <= 1e-6f) return s;
    const Half hd = half(wi);
    s.pdf = mixturePdf(hd, wi.z);
    if (!(s.pdf > 0)) return s;
    s.wi = frame_.toWorld(wi);
    s.weight = (specular(wi, hd) + diffuse_) * (wi.z / s.pdf);
    s.valid = std::isfinite(s.weight.x + s.weight.y + s.weight.z);
    return s;
}

}  // namespace vantage::render
