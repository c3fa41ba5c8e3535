// What is painted, not modelled: a label, a logo, a visor, the cut face of an avocado. Samples of
// the scene's base colour and emission over its surface, and the interest of regions whose paint
// is rare on the model. A model painted one colour everywhere has none: its interest is exactly
// the paper's geometric interest.
#pragma once

#include "vantage/engine/core/math.hpp"
#include "vantage/engine/core/scene.hpp"
#include "vantage/engine/mesh/mesh.hpp"

#include <vector>

namespace vantage::engine {

/// Points on the surface with the colour a person sees there, in OKLab (perceptual: a distance
/// of about 0.02 is just noticeable, 0.1 plainly different).
struct PaintSamples {
    std::vector<Vec3f> positions;  // world space, as prepare places the instances
    std::vector<Vec3f> colors;     // OKLab of base colour factor × texture × vertex colour + emission
    bool empty() const { return positions.empty(); }
};

struct AppearanceOptions {
    int samples = 20000;          // area-uniform over the scene's triangles (fixed seed)
    float scale = 0.1f;           // OKLab: paint this far apart counts 1/e alike (a plain difference)
    float justNoticeable = 0.01f; // paint within this of one colour everywhere is no paint
};

/// Area-uniform samples of what is painted on the scene's triangles (nearest texel, the
/// sampler's wrap modes and KHR_texture_transform). Empty when every sample lies within a just
/// noticeable difference of the first: nothing is painted that the geometry does not already say.
PaintSamples samplePaint(const Scene&, const AppearanceOptions& = {});

/// Appearance interest of each vertex of `mesh` in [0, 1]: the paint near it (the samples' mean
/// colour and spread, by closest surface point) is rare when little of the surface is painted
/// alike (a Gaussian of width `scale` in OKLab, by area); 0 for the most common paint, 1 for
/// paint nothing else shares. All 0 without samples.
std::vector<float> appearanceInterest(const TriangleMesh& mesh, const PaintSamples&, const AppearanceOptions& = {});

/// OKLab of a linear sRGB colour.
Vec3f linearToOklab(Vec3f);

}  // namespace vantage::engine
