#include "pipeline.hpp"

#include "vantage/api/error_response.hpp"
#include "vantage/engine/core/error.hpp"
#include "vantage/engine/load/load.hpp"
#include "vantage/engine/mesh/prepare.hpp"
#include "vantage/engine/roi/roi.hpp"
#include "vantage/engine/views/views.hpp"
#include "vantage/render/heatmap.hpp"
#include "vantage/render/render.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

namespace vantage::server {
namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

void checkCancel(const std::atomic<bool>* cancel, const char* where) {
    if (cancel && cancel->load(std::memory_order_relaxed))
        throw engine::Error(engine::ErrorCode::Cancelled, std::string("cancelled before ") + where);
}

api::EncodedImage encode(const render::FloatImage& img, const api::ThumbnailOptions& o) {
    render::EncodeOptions e;
    e.transparent = o.transparent;
    e.backgroundColor = o.background;
    api::EncodedImage out;
    out.mime = render::mimeType(o.format);
    out.width = img.width, out.height = img.height;
    out.bytes = render::encodeImage(img, o.format, e);
    return out;
}

/// What the loader repaired or ignored, as the result's warnings: each printable (file names and
/// text from the upload) and at most kMaxWarnings of them, the rest counted.
std::vector<std::string> loadWarnings(const std::vector<std::string>& warnings) {
    constexpr size_t kMaxWarnings = 32;
    std::vector<std::string> out;
    for (size_t i = 0; i < warnings.size() && i < kMaxWarnings; ++i) out.push_back(api::printable(warnings[i]));
    if (warnings.size() > kMaxWarnings) out.push_back("... and " + std::to_string(warnings.size() - kMaxWarnings) + " more warnings");
    return out;
}

/// Views looking from `directions` (normalised) instead of the chosen ones: no interest gain,
/// azimuth from +Z around the result's up, elevation from the plane normal to it.
std::vector<engine::View> givenViews(const std::vector<engine::Vec3f>& directions, const engine::ViewResult& chosen) {
    constexpr float kDegree = 3.14159265358979f / 180;
    const engine::Vec3f up = engine::normalizedOr(chosen.up, {0, 1, 0});
    const engine::Vec3f front = engine::normalizedOr(engine::Vec3f{0, 0, 1} - up * up.z, {1, 0, 0}), right = cross(up, front);
    std::vector<engine::View> out;
    for (engine::Vec3f d : directions) {
        engine::View v;
        v.direction = engine::normalizedOr(d, {0, 0, 1});
        v.position = chosen.center + v.direction * (2 * chosen.radius);
        v.elevationDeg = std::asin(std::clamp(dot(v.direction, up), -1.f, 1.f)) / kDegree;
        v.azimuthDeg = std::atan2(dot(v.direction, right), dot(v.direction, front)) / kDegree;
        out.push_back(v);
    }
    return out;
}

}  // namespace

std::string warmUpModelObj() {
    constexpr int kRings = 24, kSegments = 48;
    constexpr double kPi = 3.14159265358979323846;
    std::string obj = "# Vantage warm-up model\n";
    char line[96];
    // Poles, then the rings between them; radius 1 with a bump around +Z.
    auto vertex = [&](double theta, double phi) {
        const double x = std::sin(theta) * std::cos(phi), y = std::sin(theta) * std::sin(phi), z = std::cos(theta);
        const double r = 1 + 0.3 * std::pow(std::max(0.0, z), 8);
        std::snprintf(line, sizeof line, "v %.6f %.6f %.6f\n", r * x, r * y, r * z);
        obj += line;
    };
    vertex(0, 0);
    for (int i = 1; i < kRings; ++i)
        for (int j = 0; j < kSegments; ++j) vertex(kPi * i / kRings, 2 * kPi * j / kSegments);
    vertex(kPi, 0);
    const int south = 1 + (kRings - 1) * kSegments + 1;  // OBJ indices are 1-based
    auto at = [](int ring, int j) { return 2 + (ring - 1) * kSegments + (j % kSegments); };
    auto face = [&](int a, int b, int c) {
        std::snprintf(line, sizeof line, "f %d %d %d\n", a, b, c);
        obj += line;
    };
    for (int j = 0; j < kSegments; ++j) {
        face(1, at(1, j), at(1, j + 1));
        for (int i = 1; i + 1 < kRings; ++i) {
            face(at(i, j), at(i + 1, j), at(i + 1, j + 1));
            face(at(i, j), at(i + 1, j + 1), at(i, j + 1));
        }
        face(south, at(kRings - 1, j + 1), at(kRings - 1, j));
    }
    return obj;
}

api::ThumbnailResult runPipeline(const engine::FileSet& files, const std::string& entry, const std::string& sha256,
                                 const api::ThumbnailOptions& o, const PipelineSettings& settings,
                                 const std::atomic<bool>* cancel, const ProgressFn& progress) {
    auto report = [&](std::string_view stage, float p) {
        if (progress) progress(stage, p);
    };
    const auto start = Clock::now();
    api::ThumbnailResult result;
    result.sha256 = sha256;

    report("load", 0.f);
    auto t = Clock::now();
    engine::LoadLimits load = settings.load;
    // Textures at the resolution the output can show. An atlas of W² texels wrapping a model once
    // shows about half its texels in a view where the model spans S pixels, over about π S²/4
    // pixels: 2 W²/(π S²) texels per pixel. Two texels per pixel along each axis (a filtered
    // texture that a pixel's samples do not blur further) needs W ≥ 2.5 S, and atlases leave a
    // third of their area unused: W ≥ 4 S. DamagedHelmet's 2048² JPEGs are decoded at 1024² for
    // 256² and whole for 512². At 2 S, 256² measured RMSE 0.0156 and SSIM 0.9764 against the
    // reference, at 4 S 0.0148 and 0.9794, whole 0.0144 and 0.9796 (bench/compare_baseline).
    if (load.textureTargetSize == 0) load.textureTargetSize = 4 * std::max(o.width, o.height);
    engine::Scene scene = engine::loadScene(files, entry, load);
    engine::normalizeScale(scene);  // a model at 1e-38 or 1e30 units is framed like any other
    result.format = engine::modelFormatName(scene.format);
    result.warnings = loadWarnings(scene.warnings);
    result.timingsMs.emplace_back("load", msSince(t));
    checkCancel(cancel, "prepare");

    report("prepare", 0.1f);
    t = Clock::now();
    engine::Surface surface = engine::prepare(scene);
    result.vertices = surface.mesh.positions.size();
    result.triangles = surface.mesh.triangles.size();
    result.components = surface.components.count;
    result.timingsMs.emplace_back("prepare", msSince(t));
    checkCancel(cancel, "roi");

    // A point cloud has no surface for the regions of interest: they are skipped, and the
    // views come from the camera prior alone.
    const bool points = surface.isPointCloud();
    if (points)
        result.warnings.push_back("point cloud: " + std::to_string(surface.mesh.positions.size()) +
                                  " points and no surface, so no regions of interest; views from the camera prior");
    report("roi", 0.15f);
    t = Clock::now();
    engine::RoiOptions roiOptions;
    roiOptions.maxWorkingVertices = settings.roiMaxVertices;
    roiOptions.cancel = cancel;
    engine::RoiResult roi =
        points ? engine::RoiResult{} : engine::computeRoi(surface, engine::samplePaint(scene, roiOptions.appearance), roiOptions);
    result.timingsMs.emplace_back("roi", msSince(t));
    checkCancel(cancel, "views");

    report("views", 0.5f);
    t = Clock::now();
    engine::ViewOptions viewOptions;
    viewOptions.maxViews = o.maxViews;
    viewOptions.minElevationDeg = o.minElevationDeg;
    engine::applyUpPolicy(viewOptions, scene.format, engine::parseUpAxis(o.up));
    engine::ViewResult views =
        points ? engine::cameraPriorViews(surface.boundingSphere, viewOptions) : engine::selectViews(surface, roi, viewOptions);
    result.coveredInterest = views.coveredInterest;
    result.up = views.up;
    result.upEstimate = {engine::upSourceName(views.upEstimate.source), views.upEstimate.confidence,
                         views.upEstimate.runnerUp};
    if (!settings.viewDirections.empty()) views.views = givenViews(settings.viewDirections, views);
    result.timingsMs.emplace_back("views", msSince(t));
    checkCancel(cancel, "render");

    render::RenderOptions ro;
    ro.width = o.width, ro.height = o.height;
    ro.samplesPerPixel = o.samplesPerPixel;
    ro.maxPathLength = settings.maxPathLength;
    ro.up = views.up;  // the camera and the studio stand the model the way the views were chosen
    ro.transparentBackground = true;  // composited at encode
    ro.cancel = cancel;
    if (settings.environmentMap) ro.lighting = render::Lighting::Map, ro.environmentMap = settings.environmentMap;
    ro.shadowCatcher = settings.shadowCatcher;
    double renderMs = 0, encodeMs = 0;
    const bool heatmap = o.heatmap && !points;
    if (o.heatmap && points) result.warnings.push_back("heatmap: a point cloud has no regions of interest to paint; none returned");
    const int renders = int(views.views.size()) + (heatmap ? 1 : 0);
    {
        render::Renderer renderer(scene, {surface.pointSpacing});  // a point cloud's spacing, measured once
        for (size_t i = 0; i < views.views.size(); ++i) {
            report("render", 0.6f + 0.38f * float(i) / float(renders));
            const auto& v = views.views[i];
            t = Clock::now();
            render::RenderResult r = renderer.render(renderer.frame(v.direction, ro), ro);
            result.raysTraced += r.stats.rays;
            renderMs += msSince(t);
            t = Clock::now();
            api::ViewImage vi;
            vi.rank = int(i);
            vi.direction = v.direction;
            vi.azimuthDeg = v.azimuthDeg, vi.elevationDeg = v.elevationDeg, vi.interestGain = v.interestGain;
            vi.image = encode(r.image, o);
            encodeMs += msSince(t);
            result.views.push_back(std::move(vi));
        }
    }
    if (heatmap && !views.views.empty()) {
        report("render", 0.6f + 0.38f * float(renders - 1) / float(renders));
        t = Clock::now();
        engine::Scene painted = render::heatmapScene(surface, roi.interest);
        render::Renderer renderer(painted);
        render::RenderResult r = renderer.render(renderer.frame(views.views[0].direction, ro), ro);
        result.raysTraced += r.stats.rays;
        renderMs += msSince(t);
        t = Clock::now();
        result.heatmap = encode(r.image, o);
        encodeMs += msSince(t);
    }
    result.timingsMs.emplace_back("render", renderMs);
    result.timingsMs.emplace_back("encode", encodeMs);
    result.timingsMs.emplace_back("total", msSince(start));
    report("done", 1.f);
    return result;
}

}  // namespace vantage::server
