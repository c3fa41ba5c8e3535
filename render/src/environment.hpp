// Light from infinitely far away: a studio (soft key, fill and rim lights as discs on the sky,
// placed relative to the camera, over a neutral ambient gradient) or a uniform white sky (the
// furnace test). Importance-sampled: a light is picked by its power, then a direction in it.
#pragma once

#include "render_math.hpp"

#include "vantage/render/render.hpp"

#include <vector>

namespace vantage::render {

class Environment {
  public:
    /// Lights placed for a camera looking along `forward` with `up` and `right`.
    static Environment studio(Vec3f forward, Vec3f up, Vec3f right, float intensity);
    static Environment uniform(Vec3f radiance);
    /// An equirectangular map (must outlive the environment), importance-sampled by luminance.
    static Environment map(const EnvironmentMap&, float intensity);

    /// The radiance from `dir`, and the density with which sample() picks it: a path that
    /// leaves the scene needs both (one pass over the lights, one map lookup).
    Vec3f radiance(Vec3f dir, float& pdf) const;
    /// A direction with its density and radiance; u picks the light, uv the direction in it.
    Vec3f sample(float uPick, Vec2f uv, float& pdf, Vec3f& radiance) const;

  private:
    struct Disc {
        Vec3f dir;
        float cosMax;
        Vec3f radiance;
        float chance;   // of being picked
        float density;  // chance / the disc's solid angle: the sampling density inside it
        Frame frame;
    };
    Vec3f ambientTop_, ambientBottom_;
    Vec3f up_{0, 1, 0};
    float ambientChance_ = 1;
    std::vector<Disc> discs_;
    // The map: radiance per texel, and the sampling CDFs (marginal over rows, conditional per row).
    const EnvironmentMap* map_ = nullptr;
    float mapScale_ = 1;
    std::vector<float> rowCdf_, colCdf_;  // rowCdf_: height + 1; colCdf_: height × (width + 1)
    float mapTotal_ = 0;
    Vec3f mapTexel(int x, int y) const;
    void mapCoordinates(Vec3f dir, int& x, int& y, float& sinTheta) const;
    float mapDensity(int x, int y, float sinTheta) const;
};

}  // namespace vantage::render
