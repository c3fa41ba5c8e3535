#include "environment.hpp"

#include <algorithm>

namespace vantage::render {

Environment Environment::studio(Vec3f f, Vec3f up, Vec3f right, float intensity) {
    Environment e;
    e.up_ = up;
    e.ambientTop_ = Vec3f{0.42f, 0.42f, 0.44f} * intensity;
    e.ambientBottom_ = Vec3f{0.16f, 0.16f, 0.16f} * intensity;
    struct Spec {
        Vec3f dir;
        float halfAngleDeg;
        Vec3f radiance;
    };
    // Directions towards the lights: key above left of the camera, fill low right, rim behind.
    const Spec specs[] = {
        {f * -0.65f + up * 0.6f - right * 0.55f, 22, Vec3f{4.2f, 4.1f, 3.9f}},
        {f * -0.75f + up * 0.1f + right * 0.7f, 28, Vec3f{1.1f, 1.15f, 1.2f}},
        {f * 0.8f + up * 0.6f + right * 0.25f, 14, Vec3f{5.f, 5.f, 5.f}},
    };
    float total = 0;
    for (const auto& s : specs) {
        Disc d{normalize(s.dir), std::cos(s.halfAngleDeg * kPi / 180), s.radiance * intensity, 0, 0, Frame(normalize(s.dir))};
        d.chance = luminance(d.radiance) * 2 * kPi * (1 - d.cosMax);
        total += d.chance;
        e.discs_.push_back(d);
    }
    float ambient = luminance((e.ambientTop_ + e.ambientBottom_) * 0.5f) * 4 * kPi * 0.5f;
    total += ambient;
    for (auto& d : e.discs_) d.chance /= total, d.density = d.chance / (2 * kPi * (1 - d.cosMax));
    e.ambientChance_ = ambient / total;
    return e;
}

Environment Environment::uniform(Vec3f radiance) {
    Environment e;
    e.ambientTop_ = e.ambientBottom_ = radiance;
    e.ambientChance_ = 1;
    return e;
}

Environment Environment::map(const EnvironmentMap& m, float intensity) {
    Environment e;
    e.map_ = &m;
    e.mapScale_ = intensity;
    const int w = m.width, h = m.height;
    e.rowCdf_.assign(size_t(h) + 1, 0.f);
    e.colCdf_.assign(size_t(h) * size_t(w + 1), 0.f);
    double total = 0;
    for (int y = 0; y < h; ++y) {
        const float sinTheta = std::sin(kPi * (float(y) + 0.5f) / float(h));
        double row = 0;
        float* cdf = &e.colCdf_[size_t(y) * size_t(w + 1)];
        for (int x = 0; x < w; ++x) {
            row += double(std::max(luminance(e.mapTexel(x, y)), 0.f)) * sinTheta + 1e-8;
            cdf[x + 1] = float(row);
        }
        for (int x = 1; x <= w; ++x) cdf[x] /= float(row);
        total += row;
        e.rowCdf_[size_t(y) + 1] = float(total);
    }
    for (float& v : e.rowCdf_) v /= float(total);
    e.mapTotal_ = float(total);
    return e;
}

Vec3f Environment::mapTexel(int x, int y) const {
    const float* p = &map_->rgb[3 * (size_t(y) * size_t(map_->width) + size_t(x))];
    return Vec3f{p[0], p[1], p[2]} * mapScale_;
}

void Environment::mapCoordinates(Vec3f d, int& x, int& y, float& sinTheta) const {
    float theta = std::acos(std::clamp(d.y, -1.f, 1.f));
    float phi = std::atan2(d.z, d.x);
    if (phi < 0) phi += 2 * kPi;
    x = std::min(map_->width - 1, int(phi / (2 * kPi) * float(map_->width)));
    y = std::min(map_->height - 1, int(theta / kPi * float(map_->height)));
    sinTheta = std::sin(theta);
}

float Environment::mapDensity(int x, int y, float sinTheta) const {
    const float* cdf = &colCdf_[size_t(y) * size_t(map_->width + 1)];
    float p = (rowCdf_[size_t(y) + 1] - rowCdf_[size_t(y)]) * (cdf[x + 1] - cdf[x]);  // of the texel
    float solidAngle = (2 * kPi / float(map_->width)) * (kPi / float(map_->height)) * std::max(sinTheta, 1e-6f);
    return p / solidAngle;
}

Vec3f Environment::radiance(Vec3f dir, float& density) const {
    if (map_) {
        int x, y;
        float sinTheta;
        mapCoordinates(dir, x, y, sinTheta);
        density = mapDensity(x, y, sinTheta);
        return mapTexel(x, y);
    }
    float t = 0.5f * (1 + std::clamp(dot(dir, up_), -1.f, 1.f));
    Vec3f l = lerp(ambientBottom_, ambientTop_, t);
    float p = ambientChance_ / (4 * kPi);
    for (const auto& d : discs_)
        if (dot(dir, d.dir) >= d.cosMax) l += d.radiance, p += d.density;
    density = p;
    return l;
}

Vec3f Environment::sample(float uPick, Vec2f uv, float& density, Vec3f& light) const {
    if (map_) {
        (void)uPick;
        const int w = map_->width, h = map_->height;
        int y = int(std::upper_bound(rowCdf_.begin(), rowCdf_.end(), uv.y) - rowCdf_.begin()) - 1;
        y = std::clamp(y, 0, h - 1);
        const float* cdf = &colCdf_[size_t(y) * size_t(w + 1)];
        int x = int(std::upper_bound(cdf, cdf + w + 1, uv.x) - cdf) - 1;
        x = std::clamp(x, 0, w - 1);
        // uniformly within the texel, reusing the fractions of the two numbers
        float fx = (uv.x - cdf[x]) / std::max(cdf[x + 1] - cdf[x], 1e-12f);
        float fy = (uv.y - rowCdf_[size_t(y)]) / std::max(rowCdf_[size_t(y) + 1] - rowCdf_[size_t(y)], 1e-12f);
        float phi = 2 * kPi * (float(x) + std::clamp(fx, 0.f, 0.999f)) / float(w);
        float theta = kPi * (float(y) + std::clamp(fy, 0.f, 0.999f)) / float(h);
        Vec3f dir{std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi)};
        light = radiance(dir, density);
        return dir;
    }
    Vec3f dir;
    float acc = 0;
    const Disc* chosen = nullptr;
    for (const auto& d : discs_) {
        acc += d.chance;
        if (uPick < acc) {
            chosen = &d;
            break;
        }
    }
    dir = chosen ? chosen->frame.toWorld(uniformCone(uv, chosen->cosMax)) : uniformSphere(uv);
    light = radiance(dir, density);
    return dir;
}

}  // namespace vantage::render
