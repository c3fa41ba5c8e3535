// The render layer: a unidirectional path tracer on Embree for the engine's scene, with glTF
// metallic-roughness materials, a studio environment, a guided à-trous denoiser, tone mapping
// and in-memory image encoding (PNG and JPEG directly, WebP and EXR through the OpenImageIO module).
#pragma once

#include "vantage/engine/core/scene.hpp"
#include "vantage/render/image_format.hpp"

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace vantage::render {

using engine::Vec3f;

enum class ToneMap { PbrNeutral, Aces, Linear };
enum class Lighting { Studio, Uniform, Map };

/// An equirectangular environment, linear RGB: row 0 looks up (+Y), the last row down; column
/// u covers the azimuth φ = 2πu measured from +X towards +Z. Importance-sampled by luminance.
struct EnvironmentMap {
    int width = 0, height = 0;
    std::vector<float> rgb;  // width × height × 3
};

/// Reads an HDR, EXR (or any OpenImageIO format) equirectangular map from a file, through the
/// OpenImageIO module. Throws InvalidInput when it cannot be read or is not at least 2:1-ish and
/// non-empty, Unsupported when the module cannot be loaded.
std::shared_ptr<const EnvironmentMap> loadEnvironmentMap(const std::string& path);

/// A ray as the renderer traced it, for a bench to replay through Embree alone.
struct TracedRay {
    Vec3f org, dir;       // tnear 0, tfar infinite
    bool shadow = false;  // an occlusion test (rtcOccluded1); else a closest hit (rtcIntersect1)
};

/// The denoiser: an edge-avoiding à-trous filter, then a first-order regression of its output
/// on the features (render/src/denoise.hpp says how each works).
struct DenoiseOptions {
    int iterations = 5;             // à-trous passes (3 × 3 taps at steps 1, 2, 4, …)
    // The regression's window: (2 × radius + 1)² pixels; 0: none. 2: lower RMSE and higher SSIM
    // than the à-trous filter alone at equal samples (bench/compare_baseline at 256², 16 spp: Duck
    // 0.0058, 0.9885 against 0.0064, 0.9835; armadillo 0.0079, 0.9702 against 0.0097, 0.9501), so
    // that 10 spp reach 16's quality (RenderOptions::samplesPerPixel); eight pixels at a time with
    // AVX2 it costs 11 ms of a 256² frame (67 ms scalar); 1 was noisier.
    int regressionRadius = 2;
    // A tap whose filtered luminance differs from the centre's by more than this × the filtered
    // value's standard deviation weighs under e^−1: light the features do not explain (DamagedHelmet
    // at 16 spp: 0.0155, 0.9785 with 4; 0.0179, 0.9750 without). 0: no luminance stop.
    float regressionLuminanceStop = 4;
    float regressionNormalPower = 4;  // a tap's weight × cos^this of the normals' angle
    float regressionRidge = 1e-3f;    // × the weight sum, added to the slopes' diagonal (flat windows)
    bool vectorised = true;           // AVX2 where the CPU has it; false: the scalar path (the same bits: tests compare them)
};

struct RenderOptions {
    int width = 256, height = 256;
    // The first pass's samples; edges then get more (silhouetteSampleFactor). 10, with the
    // edge samples and the regression (denoiser.regressionRadius), against the 16 everywhere and
    // the à-trous filter alone that were the default, by bench/compare_baseline on issue 21's
    // five models (Duck, DamagedHelmet, stanford-bunny, 2CylinderEngine, armadillo) at 256² and
    // 512²: equal or lower RMSE and equal or higher SSIM on every one, with at most 14 samples
    // a pixel on average (README, "Benchmarks"). 8 was as good at 256², not at 512² (the bunny's
    // SSIM 0.9656 against 0.9683; Duck's and armadillo's fell short too); 9 not at 256².
    int samplesPerPixel = 10;
    // Pixels the silhouette, an albedo edge or a crease crosses (found after the samplesPerPixel)
    // get up to this × samplesPerPixel samples in all, continuing their own sequences: their
    // alpha, mean albedo and mean normal are fractions of their samples, which no denoiser
    // smooths (at 256², 8 spp with the regression, RMSE and SSIM fell short of 16 spp's on the
    // five models at × 2.5 and beat them at × 4). 1: none extra.
    float silhouetteSampleFactor = 4;
    // The edge pixels' extra samples together stay within this share of the first pass's samples
    // over the covered pixels: each edge pixel gets fewer when edges are most of the frame (the
    // many-part 2CylinderEngine: 70 % of its pixels at 256², so × 1.6 instead of × 4), and the
    // frame costs at most 1.4 × samplesPerPixel a pixel. 0: no budget (the factor everywhere).
    float edgeSampleBudget = 0.4f;
    float edgeAlbedoStep = 0.1f;     // and pixels whose mean albedo differs from a 4-neighbour's by more (any channel); 0: off
    float edgeNormalDeg = 25;        // or whose mean normal turns by more (a crease); 180: off
    int maxPathLength = 8;           // segments from the camera; 1 = direct light only (as Embree counts)
    float margin = 0.05f;            // of the frame, between the silhouette and the border
    float verticalFovDeg = 30;       // the lens; framing sets the distance
    bool denoise = true;             // applied when samplesPerPixel <= denoiseMaxSpp
    int denoiseMaxSpp = 256;
    DenoiseOptions denoiser;
    bool transparentBackground = true;
    Vec3f backgroundColor{1, 1, 1};  // linear RGB, when not transparent
    Vec3f up{0, 1, 0};
    Lighting lighting = Lighting::Studio;
    float lightIntensity = 1;        // scales the studio environment
    Vec3f uniformRadiance{1, 1, 1};  // the sky of Lighting::Uniform
    std::shared_ptr<const EnvironmentMap> environmentMap;  // Lighting::Map, scaled by lightIntensity
    // A soft ground shadow: an invisible plane under the model (touching its lowest point along
    // `up`) that shows only the shadow the model casts on it: the fraction of a uniform sky
    // above the plane that the model hides (cosine-weighted), times shadowOpacity. Over a
    // transparent background it is black with that alpha; over a colour it darkens it.
    bool shadowCatcher = false;
    float shadowOpacity = 1.f;
    double timeBudgetMs = 0;         // 0: none; else stops after the pass that crosses it
    const std::atomic<bool>* cancel = nullptr;  // checked per tile; throws Cancelled
    // Non-null: every camera, bounce and shadow ray of the frame (not the shadow catcher's) is
    // appended, pass by pass and tile by tile in order (bench_render --rays). Costs memory and time.
    std::vector<TracedRay>* rayLog = nullptr;
};

/// A perspective camera looking from `eye` at `target`.
struct CameraView {
    Vec3f eye, target, up;
    float verticalFovDeg = 30;
};

/// Linear radiance with straight (not premultiplied) alpha, rows top to bottom.
struct FloatImage {
    int width = 0, height = 0;
    std::vector<float> rgba;  // width × height × 4
};

struct RenderStats {
    uint64_t rays = 0;       // camera, bounce and shadow rays
    int samplesPerPixel = 0;  // as rendered (fewer when the time budget ran out)
    double milliseconds = 0;
};

struct RenderResult {
    FloatImage image;
    RenderStats stats;
    CameraView camera;
};

/// What the caller has measured of the scene already (engine::prepare's Surface), so that the
/// renderer does not measure it again.
struct SceneFacts {
    // The spacing of the scene's points in world units (engine::Surface::pointSpacing). Their
    // spheres' radius follows from it when the scene has one point set placed once (every PLY,
    // OFF and OBJ point cloud). 0 (the default), or any other scene: each point set's spacing
    // is measured (engine::pointSpacing), in its own units.
    float pointSpacing = 0;
};

/// The scene's BVH (Embree instances of per-mesh scenes) and its materials. The scene must
/// outlive the renderer. Rendering is deterministic: the same bytes for any thread count.
class Renderer {
  public:
    explicit Renderer(const engine::Scene&, const SceneFacts& = {});
    ~Renderer();
    Renderer(const Renderer&) = delete;
    Renderer& operator=(const Renderer&) = delete;

    /// A camera on `direction` from the scene's centre, framing the silhouette to the margin.
    CameraView frame(Vec3f direction, const RenderOptions&) const;
    RenderResult render(const CameraView&, const RenderOptions&) const;

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

struct EncodeOptions {
    ToneMap toneMap = ToneMap::PbrNeutral;
    float exposure = 0;   // stops
    int jpegQuality = 90;
    bool transparent = true;          // PNG/WebP/EXR keep alpha; JPEG composites on the colour
    Vec3f backgroundColor{1, 1, 1};   // linear
};

/// Tone-mapped, sRGB-encoded 8-bit PNG/JPEG/WebP, or linear half-float EXR, in memory.
std::vector<uint8_t> encodeImage(const FloatImage&, ImageFormat, const EncodeOptions& = {});

/// Khronos PBR Neutral and ACES (Narkowicz's fit), per channel on linear RGB; sRGB transfer.
Vec3f toneMap(Vec3f linear, ToneMap);

}  // namespace vantage::render
