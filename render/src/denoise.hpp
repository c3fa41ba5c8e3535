// An edge-avoiding à-trous wavelet filter (Dammertz et al. 2010) guided by the first hit's
// albedo, normal, depth and surface (roughness, metallic, occlusion), with a colour weight
// scaled by each pixel's own sample variance (as SVGF does), on irradiance demodulated by the
// albedo (base colour and texture, through the BSDF's directional albedo) and multiplied back,
// so that texture detail is kept: what albedo holds by the demodulation, what roughness and
// occlusion maps hold (a worn metal's scratches and grime) by their edge stop. Open Image Denoise
// would do better; it is not in Debian. Each pass is 3 × 3 taps (linear B-spline) at a doubling
// step: on the bunny at 16 spp the error against a 1,024-spp reference is 0.0090 against 0.0085
// with 5 × 5 taps (bench_render --quality), for 9 taps instead of 25 per pixel and pass.
// Then, with DenoiseOptions::regressionRadius > 0 (off by default), a first-order regression
// (Bitterli et al. 2016, "Nonlinearly Weighted First-order Regression for Denoising Monte Carlo
// Renderings", with bilateral weights in place of its NL-means ones): at each pixel, a weighted
// least-squares fit of the filtered light in a small window to the features relative to the
// centre's (normal, relative depth), taken at the centre. Light from a smooth environment varies
// about linearly with the normal, so pixels a crease or a fin apart pool their samples, which
// the edge stops keep apart.
#pragma once

#include "render_math.hpp"

#include "vantage/render/render.hpp"

#include "vantage/engine/core/large_buffer.hpp"

#include <vector>

namespace vantage::render {

struct GuideBuffers {
    int width = 0, height = 0;
    // Frame-sized buffers come from 2 MB pages: a 512² frame's buffers are tens of MB, and
    // faulting them in 4 KB at a time on a virtual machine cost more than the filter.
    engine::LargeVector<Vec3f> color;  // radiance per pixel (straight, over the pixel's hits)
    engine::LargeVector<Vec3f> emission;  // the part of color the first hits emit (not filtered)
    engine::LargeVector<Vec3f> albedo, normal;
    // The first hits' roughness, metallic and occlusion: texture detail that is not albedo (a
    // metal's scratches are rougher, its grime occluded) and that demodulation cannot remove,
    // so the filter must not average across it. Empty: not a guide.
    engine::LargeVector<Vec3f> surface;
    engine::LargeVector<float> depth, coverage, variance;  // variance of the pixel mean's luminance
};

/// Filters `g.color` in place.
void denoise(GuideBuffers& g, const DenoiseOptions& = {});

}  // namespace vantage::render
