#include "environment.hpp"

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
        Disc d{normalize(s.dir), std::cos(s.halfAngleDeg * kPi / 180), s.radiance * intensity, 0, Frame(normalize(s.dir))};
        d.chance = luminance(d.radiance) * 2 * kPi * (1 - d.cosMax);
        total += d.chance;
        e.discs_.push_back(d);
    }
    float ambient = luminance((e.ambientTop_ + e.ambientBottom_) * 0.5f) * 4 * kPi * 0.5f;
    total += ambient;
    for (auto& d : e.discs_) d.chance /= total;
    e.ambientChance_ = ambient / total;
    return e;
}

Environment Environment::uniform(Vec3f radiance) {
    Environment e;
    e.ambientTop_ = e.ambientBottom_ = radiance;
    e.ambientChance_ = 1;
    return e;
}

Vec3f Environment::radiance(Vec3f dir) const {
    float t = 0.5f * (1 + std::clamp(dot(dir, up_), -1.f, 1.f));
    Vec3f l = lerp(ambientBottom_, ambientTop_, t);
    for (const auto& d : discs_)
        if (dot(dir, d.dir) >= d.cosMax) l += d.radiance;
    return l;
}

float Environment::pdf(Vec3f dir) const {
    float p = ambientChance_ / (4 * kPi);
    for (const auto& d : discs_)
        if (dot(dir, d.dir) >= d.cosMax) p += d.chance / (2 * kPi * (1 - d.cosMax));
    return p;
}

Vec3f Environment::sample(float uPick, Vec2f uv, float& density) const {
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
    density = pdf(dir);
    return dir;
}

}  // namespace vantage::render
