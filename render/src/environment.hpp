// Light from infinitely far away: a studio (soft key, fill and rim lights as discs on the sky,
// placed relative to the camera, over a neutral ambient gradient) or a uniform white sky (the
// furnace test). Importance-sampled: a light is picked by its power, then a direction in it.
#pragma once

#include "render_math.hpp"

#include <vector>

namespace vantage::render {

class Environment {
  public:
    /// Lights placed for a camera looking along `forward` with `up` and `right`.
    static Environment studio(Vec3f forward, Vec3f up, Vec3f right, float intensity);
    static Environment uniform(Vec3f radiance);

    Vec3f radiance(Vec3f dir) const;
    float pdf(Vec3f dir) const;
    /// A direction with its density; u picks the light, uv the direction in it.
    Vec3f sample(float uPick, Vec2f uv, float& pdf) const;

  private:
    struct Disc {
        Vec3f dir;
        float cosMax;
        Vec3f radiance;
        float chance;  // of being picked
        Frame frame;
    };
    Vec3f ambientTop_, ambientBottom_;
    Vec3f up_{0, 1, 0};
    float ambientChance_ = 1;
    std::vector<Disc> discs_;
};

}  // namespace vantage::render
