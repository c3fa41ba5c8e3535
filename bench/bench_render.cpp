// Path tracing speed: our renderer on the shared OBJ scans at 256² and 512² with the default
// options (rays/s, samples/s), and the peer, Embree's own `pathtracer` (embree-tools), on the
// same OBJ with the same camera, resolution, samples per pixel and path length, in the same run.
// bench_render [--spp N] [--path-length N] [--quality [--reference-spp N]] [--rays] [MODEL_NAME...]
// --rays: the render's rays per second against Embree alone on the same rays (one frame's
// rays recorded through RenderOptions::rayLog, replayed with rtcIntersect1/rtcOccluded1 and no
// shading) for the five models at 256².
// --quality: error of 4-64 spp, with and without the denoiser, against a 1024-spp reference at
// 256², in display values (tone-mapped sRGB, alpha-weighted): RMSE, and SSIM (the detail
// measure: local means, contrasts and structure, Wang et al. 2004) over the model's pixels,
// for a scan (stanford-bunny, armadillo), a textured metal-and-glass glTF with normal maps
// (DamagedHelmet) and a glTF of many coloured parts (2CylinderEngine); MODEL_NAME picks among
// them. The file uses only the public render API, so it builds against an older tree too
// (a side-by-side of two versions).
// bench_render --cycles-side MODEL_FILE X,Y,Z SIZE SPP OUT_PREFIX [--base V]: ours for
// bench/cycles_compare.py: the view framed from direction X,Y,Z, raw (no denoiser) under a
// uniform white environment of radiance 1, written as OUT_PREFIX-ours.exr (linear), and the
// camera as OUT_PREFIX-camera.json for Cycles. --base V: every base colour a flat V (no
// texture, no vertex colour): 0.5 tells texture decoding from the BSDF, 0 leaves the specular
// lobe alone.
#include "image_quality.hpp"
#include "shared_models.hpp"

#include "vantage/engine/mesh/embree_scene.hpp"
#include "vantage/render/render.hpp"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace vantage;

namespace {

/// Milliseconds per frame of `pathtracer --benchmark 1 3` (its average of 3), or a negative number.
double peerMilliseconds(const fs::path& obj, const render::CameraView& cam, int size, int spp, int pathLength) {
    char cmd[2048];
    std::snprintf(cmd, sizeof cmd,
                  "pathtracer -i '%s' --size %d %d --spp %d --max-path-length %d --vp %g %g %g --vi %g %g %g "
                  "--vu %g %g %g --fov %g --ambientlight 0.3 0.3 0.3 --distantlight -1 -1 -1 3 3 3 20 "
                  "--benchmark 1 3 -o /dev/null 2>&1",
                  obj.c_str(), size, size, spp, pathLength, cam.eye.x, cam.eye.y, cam.eye.z, cam.target.x, cam.target.y,
                  cam.target.z, cam.up.x, cam.up.y, cam.up.z, cam.verticalFovDeg);
    FILE* p = popen(cmd, "r");
    if (!p) return -1;
    char line[512];
    double fps = -1;
    while (std::fgets(line, sizeof line, p))
        if (std::strncmp(line, "BENCHMARK_RENDER_AVG ", 21) == 0) fps = std::atof(line + 21);
    pclose(p);
    return fps > 0 ? 1000 / fps : -1;
}

/// An image as displayed: PBR Neutral, sRGB, premultiplied by its alpha (over black).
vantage::bench::DisplayImage shown(const render::FloatImage& img) {
    vantage::bench::DisplayImage d;
    d.width = img.width, d.height = img.height;
    const size_t n = size_t(img.width) * size_t(img.height);
    d.rgb.resize(n), d.alpha.resize(n);
    for (size_t i = 0; i < n; ++i) {
        engine::Vec3f c = render::toneMap({img.rgba[4 * i], img.rgba[4 * i + 1], img.rgba[4 * i + 2]}, render::ToneMap::PbrNeutral);
        const float alpha = img.rgba[4 * i + 3];
        d.rgb[i] = {render::linearToSrgb(c.x) * alpha, render::linearToSrgb(c.y) * alpha, render::linearToSrgb(c.z) * alpha};
        d.alpha[i] = alpha;
    }
    return d;
}

double displayRmse(const render::FloatImage& a, const render::FloatImage& b) { return vantage::bench::displayRmse(shown(a), shown(b)); }
double displaySsim(const render::FloatImage& a, const render::FloatImage& b) { return vantage::bench::displaySsim(shown(a), shown(b)); }

struct NamedModel {
    std::string name, path;  // path under ../shared/models
};

/// The peer loads OBJ only: the speed table's models.
const std::vector<NamedModel> kSpeedModels = {{"stanford-bunny", "common-3d-test-models/stanford-bunny.obj"},
                                              {"armadillo", "odedstein-meshes/armadillo.obj"},
                                              {"truck", "libigl-tutorial-data/truck.obj"}};
const std::vector<NamedModel> kQualityModels = {{"stanford-bunny", "common-3d-test-models/stanford-bunny.obj"},
                                                {"armadillo", "odedstein-meshes/armadillo.obj"},
                                                {"DamagedHelmet", "gltf-sample-assets/DamagedHelmet/glTF-Binary/DamagedHelmet.glb"},
                                                {"2CylinderEngine", "assimp-test-models/2CylinderEngine/2CylinderEngine.glb"}};

bool wanted(const std::vector<std::string>& only, const std::string& name) {
    return only.empty() || std::find(only.begin(), only.end(), name) != only.end();
}

/// False, with a message, when a name asked for is not one of `models`.
bool knownNames(const std::vector<std::string>& only, const std::vector<NamedModel>& models) {
    bool ok = true;
    for (const auto& name : only)
        if (std::none_of(models.begin(), models.end(), [&](const NamedModel& m) { return m.name == name; })) {
            std::fprintf(stderr, "bench_render: unknown model %s; known:", name.c_str());
            for (const auto& m : models) std::fprintf(stderr, " %s", m.name.c_str());
            std::fprintf(stderr, "\n");
            ok = false;
        }
    return ok;
}

void qualityTable(const fs::path& root, const std::vector<std::string>& only, const std::vector<NamedModel>& models, int referenceSpp) {
    std::printf("256², RMSE of the displayed 8-bit-range values (0..1) and SSIM of their luminance against %d spp without the denoiser\n",
                referenceSpp);
    std::printf("%-16s %5s %10s %10s %9s %9s %9s\n", "model", "spp", "raw RMSE", "den. RMSE", "raw SSIM", "den. SSIM", "ms");
    for (const auto& [name, rel] : models) {
        if (!wanted(only, name)) continue;
        if (!fs::exists(root / rel)) {
            std::printf("%-16s missing (%s)\n", name.c_str(), (root / rel).c_str());
            continue;
        }
        engine::Scene scene = vantage::bench::loadScene(root / rel);
        render::Renderer renderer(scene);
        render::RenderOptions o;
        o.width = o.height = 256;
        render::CameraView cam = renderer.frame(engine::Vec3f{0.3f, 0.35f, 1}, o);
        o.samplesPerPixel = referenceSpp;
        o.denoise = false;
        render::RenderResult reference = renderer.render(cam, o);
        std::printf("%-16s %5d %41s %9.0f\n", name.c_str(), referenceSpp, "(reference)", reference.stats.milliseconds);
        for (int spp : {4, 8, 16, 32, 64}) {
            o.samplesPerPixel = spp;
            o.denoise = false;
            render::RenderResult raw = renderer.render(cam, o);
            o.denoise = true;
            render::RenderResult den = renderer.render(cam, o);
            std::printf("%-16s %5d %10.4f %10.4f %9.4f %9.4f %9.0f\n", name.c_str(), spp, displayRmse(raw.image, reference.image),
                        displayRmse(den.image, reference.image), displaySsim(reference.image, raw.image),
                        displaySsim(reference.image, den.image), den.stats.milliseconds);
        }
        std::fflush(stdout);
    }
    std::printf("%s\n", vantage::bench::machine().c_str());
}

/// The five models, for the --rays mode.
const std::vector<NamedModel> kRayModels = {{"Duck", "gltf-sample-assets/Duck/glTF-Binary/Duck.glb"},
                                            {"DamagedHelmet", "gltf-sample-assets/DamagedHelmet/glTF-Binary/DamagedHelmet.glb"},
                                            {"stanford-bunny", "common-3d-test-models/stanford-bunny.obj"},
                                            {"2CylinderEngine", "assimp-test-models/2CylinderEngine/2CylinderEngine.glb"},
                                            {"armadillo", "odedstein-meshes/armadillo.obj"}};

/// Milliseconds to trace `rays` through Embree alone: rtcIntersect1 or rtcOccluded1 each, no
/// shading, in chunks of 1024 in parallel (TBB, as the renderer's tiles). Returns the hits seen.
double replayMilliseconds(RTCScene scene, const std::vector<render::TracedRay>& rays, size_t& hits) {
    std::atomic<size_t> seen{0};
    const auto start = std::chrono::steady_clock::now();
    tbb::parallel_for(tbb::blocked_range<size_t>(0, rays.size(), 1024), [&](const tbb::blocked_range<size_t>& range) {
        RTCIntersectContext context;
        rtcInitIntersectContext(&context);
        size_t local = 0;
        for (size_t i = range.begin(); i != range.end(); ++i) {
            const render::TracedRay& r = rays[i];
            if (r.shadow) {
                RTCRay ray{};
                ray.org_x = r.org.x, ray.org_y = r.org.y, ray.org_z = r.org.z, ray.dir_x = r.dir.x, ray.dir_y = r.dir.y, ray.dir_z = r.dir.z;
                ray.tnear = 0, ray.tfar = INFINITY, ray.mask = ~0u;
                rtcOccluded1(scene, &context, &ray);
                local += ray.tfar < 0;
            } else {
                RTCRayHit rh{};
                rh.ray.org_x = r.org.x, rh.ray.org_y = r.org.y, rh.ray.org_z = r.org.z;
                rh.ray.dir_x = r.dir.x, rh.ray.dir_y = r.dir.y, rh.ray.dir_z = r.dir.z;
                rh.ray.tnear = 0, rh.ray.tfar = INFINITY, rh.ray.mask = ~0u;
                rh.hit.geomID = rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
                rtcIntersect1(scene, &context, &rh);
                local += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
            }
        }
        seen += local;
    });
    hits = seen.load();
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

/// The --rays mode: one frame's rays (256², the default spp) recorded, then replayed through
/// Embree alone on a flat scene of the model's world triangles (engine::EmbreeScene of the
/// prepared surface, the renderer's build quality); the render's rays/s (with and without the
/// denoiser) against Embree's on the same rays, alternating, medians of 5 rounds.
void raysTable(const fs::path& root, const std::vector<std::string>& only, int spp, int pathLength) {
    std::printf("256², %d spp, path length %d: one frame's rays, traced by the render and replayed by Embree alone\n", spp, pathLength);
    std::printf("%-16s %9s %7s %9s %9s %9s %11s %11s %9s %9s\n", "model", "rays", "shadow", "render ms", "raw ms", "embree ms", "render Mr/s",
                "embree Mr/s", "ratio", "raw ratio");
    for (const auto& [name, rel] : kRayModels) {
        if (!wanted(only, name)) continue;
        if (!fs::exists(root / rel)) {
            std::printf("%-16s missing (%s)\n", name.c_str(), (root / rel).c_str());
            continue;
        }
        const engine::Scene scene = vantage::bench::loadScene(root / rel);
        const engine::Surface surface = engine::prepare(scene);
        const engine::EmbreeScene flat(surface.mesh);
        render::Renderer renderer(scene);
        render::RenderOptions o;
        o.width = o.height = 256;
        o.samplesPerPixel = spp, o.maxPathLength = pathLength;
        const render::CameraView cam = renderer.frame(engine::Vec3f{0.3f, 0.35f, 1}, o);
        std::vector<render::TracedRay> rays;
        render::RenderOptions recording = o;
        recording.rayLog = &rays;
        const render::RenderStats stats = renderer.render(cam, recording).stats;
        const size_t shadow = size_t(std::count_if(rays.begin(), rays.end(), [](const render::TracedRay& r) { return r.shadow; }));
        render::RenderOptions raw = o;
        raw.denoise = false;
        std::vector<double> renderMs, rawMs, embreeMs, ratio, rawRatio;
        size_t hits = 0;
        for (int round = 0; round < 5; ++round) {
            renderMs.push_back(renderer.render(cam, o).stats.milliseconds);
            rawMs.push_back(renderer.render(cam, raw).stats.milliseconds);
            embreeMs.push_back(replayMilliseconds(flat.scene, rays, hits));
            // rays/s of the render over Embree's on the same rays = embree ms / render ms
            ratio.push_back(embreeMs.back() / renderMs.back()), rawRatio.push_back(embreeMs.back() / rawMs.back());
        }
        auto median = [](std::vector<double> v) {
            std::sort(v.begin(), v.end());
            return v[v.size() / 2];
        };
        const double n = double(rays.size());
        std::printf("%-16s %9zu %6.0f%% %9.0f %9.0f %9.0f %11.2f %11.2f %8.0f%% %8.0f%%", name.c_str(), rays.size(), 100.0 * double(shadow) / n,
                    median(renderMs), median(rawMs), median(embreeMs), n / (median(rawMs) * 1e3), n / (median(embreeMs) * 1e3),
                    100 * median(ratio), 100 * median(rawRatio));
        if (stats.rays != rays.size()) std::printf("  (the render counted %llu rays)", static_cast<unsigned long long>(stats.rays));
        std::printf("\n");
        std::fflush(stdout);
    }
    std::printf("ratio = the render's rays/s over Embree's alone on the same rays (the issue's target: >= 70 %%); render Mr/s without "
                "the denoiser (raw); %s\n",
                vantage::bench::machine().c_str());
}

/// The --cycles-side mode (see the file's header).
int cyclesSide(int argc, char** argv) {
    if (argc < 7) {
        std::fprintf(stderr, "bench_render --cycles-side MODEL_FILE X,Y,Z SIZE SPP OUT_PREFIX [--base V]\n");
        return 2;
    }
    engine::Vec3f dir;
    if (std::sscanf(argv[3], "%f,%f,%f", &dir.x, &dir.y, &dir.z) != 3) return 2;
    const int size = std::atoi(argv[4]), spp = std::atoi(argv[5]);
    const std::string prefix = argv[6];
    const bool flat = argc > 8 && !std::strcmp(argv[7], "--base");
    const float base = flat ? float(std::atof(argv[8])) : 0;
    engine::Scene scene = vantage::bench::loadScene(argv[2]);
    if (flat) {
        for (auto& m : scene.materials) m.baseColorFactor = {base, base, base, m.baseColorFactor.w}, m.baseColorTexture = {};
        for (auto& mesh : scene.meshes)
            for (auto& p : mesh.primitives) p.colors.clear();
    }
    render::Renderer renderer(scene);
    render::RenderOptions o;
    o.width = o.height = size;
    o.samplesPerPixel = spp;
    o.denoise = false;
    o.lighting = render::Lighting::Uniform;
    o.uniformRadiance = {1, 1, 1};
    const render::CameraView cam = renderer.frame(dir, o);
    const render::RenderResult r = renderer.render(cam, o);
    const std::vector<uint8_t> exr = render::encodeImage(r.image, render::ImageFormat::Exr);
    std::ofstream(prefix + "-ours.exr", std::ios::binary).write(reinterpret_cast<const char*>(exr.data()), std::streamsize(exr.size()));
    std::ofstream json(prefix + "-camera.json");
    char text[512];
    std::snprintf(text, sizeof text, "{\"eye\": [%.9g, %.9g, %.9g], \"target\": [%.9g, %.9g, %.9g], \"up\": [%.9g, %.9g, %.9g], \"vertical_fov_deg\": %.9g, \"size\": %d, \"spp\": %d, \"path_length\": %d, \"ms\": %.0f}\n",
                  cam.eye.x, cam.eye.y, cam.eye.z, cam.target.x, cam.target.y, cam.target.z, cam.up.x, cam.up.y, cam.up.z, cam.verticalFovDeg,
                  size, spp, o.maxPathLength, r.stats.milliseconds);
    json << text;
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc > 1 && !std::strcmp(argv[1], "--cycles-side")) return cyclesSide(argc, argv);
    render::RenderOptions defaults;
    int spp = defaults.samplesPerPixel, pathLength = defaults.maxPathLength;
    std::vector<std::string> only;
    bool quality = false, rays = false;
    int referenceSpp = 1024;
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--quality")) quality = true;
        else if (!std::strcmp(argv[i], "--rays")) rays = true;
        else if (!std::strcmp(argv[i], "--spp") && i + 1 < argc) spp = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--path-length") && i + 1 < argc) pathLength = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--reference-spp") && i + 1 < argc) referenceSpp = std::max(1, std::atoi(argv[++i]));
        else only.push_back(argv[i]);
    }
    if (!knownNames(only, rays ? kRayModels : quality ? kQualityModels : kSpeedModels)) return 2;
    if (rays) {
        raysTable(vantage::bench::sharedModels(), only, spp, pathLength);
        return 0;
    }
    if (quality) {
        qualityTable(vantage::bench::sharedModels(), only, kQualityModels, referenceSpp);
        return 0;
    }
    const bool peer = std::system("command -v pathtracer > /dev/null 2>&1") == 0;
    const fs::path root = vantage::bench::sharedModels();
    std::printf("%-16s %5s %4s %9s %9s %10s %9s %11s %9s %9s\n", "model", "size", "spp", "ours ms", "Mrays/s", "Msamples/s",
                "raw ms", "embree ms", "ratio", "raw ratio");
    for (const auto& [name, rel] : kSpeedModels) {
        if (!wanted(only, name)) continue;
        const fs::path path = root / rel;
        if (!fs::exists(path)) {
            std::printf("%-16s missing (%s)\n", name.c_str(), path.c_str());
            continue;
        }
        engine::Scene scene = vantage::bench::loadScene(path);
        render::Renderer renderer(scene);
        for (int size : {256, 512}) {
            render::RenderOptions o;
            o.width = o.height = size;
            o.samplesPerPixel = spp;
            o.maxPathLength = pathLength;
            render::CameraView cam = renderer.frame(engine::Vec3f{0.3f, 0.35f, 1}, o);
            // Five rounds, each: ours as shipped (with the denoiser), ours raw (without it, the
            // peer's settings exactly: it has none), then the peer. Ratios are taken within a
            // round, so the shared machine's drifting speed cancels; medians are printed.
            render::RenderOptions raw = o;
            raw.denoise = false;
            std::vector<double> ours, rawMs, peerMs, ratio, rawRatio;
            render::RenderStats stats;
            for (int round = 0; round < 5; ++round) {
                auto r = renderer.render(cam, o);
                stats = r.stats;
                ours.push_back(r.stats.milliseconds);
                rawMs.push_back(renderer.render(cam, raw).stats.milliseconds);
                if (!peer) continue;
                peerMs.push_back(peerMilliseconds(path, cam, size, spp, pathLength));
                ratio.push_back(ours.back() / peerMs.back()), rawRatio.push_back(rawMs.back() / peerMs.back());
            }
            auto median = [](std::vector<double> v) {
                std::sort(v.begin(), v.end());
                return v.empty() ? -1.0 : v[v.size() / 2];
            };
            const double oursMedian = median(ours);
            std::printf("%-16s %5d %4d %9.0f %9.2f %10.2f %9.0f", name.c_str(), size, spp, oursMedian,
                        double(stats.rays) / (oursMedian * 1e3), double(size) * size * spp / (oursMedian * 1e3), median(rawMs));
            if (peer && median(peerMs) > 0) std::printf(" %11.0f %9.2f %9.2f\n", median(peerMs), median(ratio), median(rawRatio));
            else std::printf(" %11s %9s %9s\n", "-", "-", "-");
            std::fflush(stdout);
        }
    }
    std::printf("ratio = ours / embree pathtracer (lower is better; raw: without our denoiser); medians of 5 rounds, ratios within a round; %s\n",
                vantage::bench::machine().c_str());
    return 0;
}
