// Framing and the integrator: unidirectional path tracing with next-event estimation of the
// environment, multiple importance sampling (power heuristic) and Russian roulette, in tiles
// in parallel, with a sampler that depends only on (pixel, sample).
#include "bsdf.hpp"
#include "denoise.hpp"
#include "environment.hpp"
#include "render_scene.hpp"

#include "vantage/engine/core/error.hpp"
#include "vantage/engine/mesh/mesh.hpp"
#include "vantage/render/render.hpp"

#include <tbb/parallel_for.h>

#include <atomic>
#include <chrono>
#include <optional>

namespace vantage::render {

using engine::Error;
using engine::ErrorCode;
using engine::isFinite;

struct Renderer::Impl {
    Impl(const engine::Scene& s, const SceneFacts& facts)
        : scene(s, facts), bound(engine::minimalBoundingSphere(scene.framingPoints())) {}
    RenderScene scene;
    const EnergyTables& tables = EnergyTables::shared();
    engine::Sphere bound;
};

Renderer::Renderer(const engine::Scene& s, const SceneFacts& facts) : impl_(std::make_unique<Impl>(s, facts)) {}
Renderer::~Renderer() = default;

namespace {

struct Basis {
    Vec3f forward, right, up;
};

Basis cameraBasis(Vec3f forward, Vec3f upHint) {
    Basis b;
    b.forward = normalize(forward);
    Vec3f r = cross(b.forward, normalize(upHint));
    if (length(r) < 1e-4f) r = cross(b.forward, std::fabs(b.forward.x) < 0.9f ? Vec3f{1, 0, 0} : Vec3f{0, 0, 1});
    b.right = normalize(r);
    b.up = cross(b.right, b.forward);
    return b;
}

void validate(const RenderOptions& o) {
    auto bad = [](const std::string& what) { throw Error(ErrorCode::InvalidInput, "render: " + what); };
    if (o.width < 1 || o.height < 1 || o.width > 8192 || o.height > 8192) bad("width and height must be in 1..8192");
    if (o.samplesPerPixel < 1 || o.samplesPerPixel > 65536) bad("samples per pixel must be in 1..65536");
    if (o.maxPathLength < 1 || o.maxPathLength > 64) bad("path length must be in 1..64");
    if (!(o.silhouetteSampleFactor >= 1 && o.silhouetteSampleFactor <= 16)) bad("silhouette sample factor must be in 1..16");
    if (!(o.edgeSampleBudget >= 0 && o.edgeSampleBudget <= 16)) bad("edge sample budget must be in 0..16");
    const DenoiseOptions& d = o.denoiser;
    if (d.iterations < 0 || d.iterations > 12) bad("denoiser iterations must be in 0..12");
    if (d.regressionRadius < 0 || d.regressionRadius > 8) bad("denoiser regression radius must be in 0..8");
    if (!(d.regressionLuminanceStop >= 0 && d.regressionLuminanceStop < 1e6f) || !(d.regressionNormalPower >= 0 && d.regressionNormalPower <= 1024) ||
        !(d.regressionRidge >= 0 && d.regressionRidge <= 1e6f))
        bad("denoiser regression stops must be finite and >= 0");
    if (!(o.margin >= 0 && o.margin < 0.45f)) bad("margin must be in [0, 0.45)");
    if (!(o.verticalFovDeg >= 1 && o.verticalFovDeg <= 120)) bad("field of view must be in 1..120 degrees");
    if (!(o.lightIntensity >= 0) || !std::isfinite(o.lightIntensity)) bad("light intensity must be finite and >= 0");
}

}  // namespace

CameraView Renderer::frame(Vec3f direction, const RenderOptions& o) const {
    validate(o);
    if (impl_->scene.empty()) throw Error(ErrorCode::Unprocessable, "the model has no triangles to render");
    const auto& pts = impl_->scene.framingPoints();
    const engine::Sphere s = impl_->bound;
    const float radius = s.radius > 0 ? s.radius : 1;
    Vec3f d = normalizedOr(direction, {0, 0, 1});
    Basis b = cameraBasis(d * -1.f, o.up);
    const float ty = std::tan(o.verticalFovDeg * kPi / 360), tx = ty * float(o.width) / float(o.height);
    const float usable = 1 - 2 * o.margin;
    Vec3f target = s.center;
    float dist = radius / std::sin(std::atan(std::min(tx, ty)));
    for (int iter = 0; iter < 8 && !pts.empty(); ++iter) {
        Vec3f eye = target - b.forward * dist;
        float minX = INFINITY, maxX = -INFINITY, minY = INFINITY, maxY = -INFINITY;
        bool behind = false;
        const float sphere = impl_->scene.framingRadius();  // points are spheres: their silhouettes are framed
        for (Vec3f p : pts) {
            Vec3f q = p - eye;
            float z = dot(q, b.forward);
            if (z <= 1e-3f * radius + sphere) {
                behind = true;
                break;
            }
            if (sphere > 0) {  // the eye's tangents to the sphere's outline in the (right, forward) and (up, forward) planes
                const float sx = dot(q, b.right), sy = dot(q, b.up);
                const float hx = std::asin(std::min(1.f, sphere / std::sqrt(sx * sx + z * z))), ax = std::atan2(sx, z);
                const float hy = std::asin(std::min(1.f, sphere / std::sqrt(sy * sy + z * z))), ay = std::atan2(sy, z);
                minX = std::min(minX, std::tan(ax - hx)), maxX = std::max(maxX, std::tan(ax + hx));
                minY = std::min(minY, std::tan(ay - hy)), maxY = std::max(maxY, std::tan(ay + hy));
                continue;
            }
            float x = dot(q, b.right) / z, y = dot(q, b.up) / z;
            minX = std::min(minX, x), maxX = std::max(maxX, x), minY = std::min(minY, y), maxY = std::max(maxY, y);
        }
        if (behind) {
            dist *= 1.5f;
            continue;
        }
        // Centre the silhouette, then scale the distance so it fills the usable frame.
        target = target + b.right * (0.5f * (minX + maxX) * dist) + b.up * (0.5f * (minY + maxY) * dist);
        float scale = std::max((maxX - minX) / (2 * usable * tx), (maxY - minY) / (2 * usable * ty));
        if (!(scale > 0) || !std::isfinite(scale)) break;
        dist *= scale;
    }
    return {target - b.forward * dist, target, b.up, o.verticalFovDeg};
}

namespace {

struct PathResult {
    Vec3f radiance;
    bool hit = false;
    Vec3f emitted;  // the first hit's own emission, part of radiance
    Vec3f albedo, normal;
    Vec3f surface;  // the first hit's roughness, metallic and occlusion: the denoiser's texture guide
    float depth = 0;
    uint32_t rays = 0;
};

struct Tracer {
    const RenderScene& scene;
    const EnergyTables& tables;
    const Environment& env;
    int maxPathLength;
    float epsilon;
    float spread;  // a camera ray cone's widening per unit of distance (one pixel's angle)

    /// `first`: the camera ray's hit when it was traced already (with its block's); `materials`:
    /// the calling thread's.
    /// `log`: where the rays go when a bench records them (null: not recorded).
    PathResult trace(Vec3f org, Vec3f dir, Sampler& sampler, MaterialCache& materials, const RTCRayHit* first = nullptr,
                     std::vector<TracedRay>* log = nullptr) const {
        PathResult r;
        Vec3f throughput{1, 1, 1};
        float bsdfPdf = 0;  // density of the last bounce's direction (0: camera ray)
        // The first hit's occlusion map scales the environment light it receives directly (its
        // shadow rays and the bounce that escapes); light arriving over more bounces already
        // found the mesh's own occlusion. Applied once, so occluded detail is not darkened twice.
        float occlusion = 1;
        float travelled = 0;  // along the path: the cone's width is spread × travelled
        for (int depth = 0; depth < maxPathLength; ++depth) {
            RTCRayHit rh;
            ++r.rays;
            if (log && !(depth == 0 && first)) log->push_back({org, dir, false});
            const bool hit = depth == 0 && first ? (rh = *first).hit.geomID != RTC_INVALID_GEOMETRY_ID : scene.intersect(org, dir, INFINITY, rh);
            if (!hit) {
                if (depth > 0) {
                    float lightPdf = 0;
                    const Vec3f light = env.radiance(dir, lightPdf);
                    r.radiance += mul(throughput, light) * (powerHeuristic(bsdfPdf, lightPdf) * (depth == 1 ? occlusion : 1.f));
                }
                break;
            }
            travelled += rh.ray.tfar * length(dir);
            ShadingPoint sp = scene.shade(rh, org, dir, spread * travelled);
            Vec3f wo = dir * -1.f;
            Bsdf bsdf(materials.terms(sp.material, tables), sp.shading, wo, tables);
            if (depth == 0) {
                r.hit = true;
                r.albedo = bsdf.albedo();
                r.normal = sp.shading.n;
                r.depth = rh.ray.tfar * length(dir);
                r.emitted = sp.emission;
                occlusion = sp.occlusion;
                r.surface = {sp.material.roughness, sp.material.metallic, sp.occlusion};
            }
            r.radiance += mul(throughput, sp.emission);

            // Next-event estimation of the environment.
            // Three pairs per vertex: the light's direction, the two discrete choices (which
            // light, which BSDF lobe) as one pair, and the bounce's direction.
            const Vec2f ul = sampler.next2(), choice = sampler.next2();
            float lightPdf = 0;
            Vec3f light;
            const Vec3f wl = env.sample(choice.x, ul, lightPdf, light);
            float bsdfPdfL = 0;
            Vec3f f = bsdf.evalWithPdf(wl, bsdfPdfL);
            if (lightPdf > 0 && maxComponent(f) > 0) {
                ++r.rays;
                const Vec3f shadowOrg = spawn(sp, wl);
                if (log) log->push_back({shadowOrg, wl, true});
                if (!scene.occluded(shadowOrg, wl, INFINITY)) {
                    // At the last vertex no bounce follows to carry BSDF sampling's share of
                    // the MIS weight, so the light sample takes all of it.
                    float w = depth + 1 >= maxPathLength ? 1.f : powerHeuristic(lightPdf, bsdfPdfL);
                    r.radiance += mul(throughput, mul(f, light)) * (w / lightPdf * (depth == 0 ? occlusion : 1.f));
                }
            }

            // Path length as Embree's pathtracer counts it: 1 = the camera ray and its shadow ray.
            if (depth + 1 >= maxPathLength) break;
            const Vec2f ub = sampler.next2();
            Bsdf::Sample s = bsdf.sample(ub, choice.y);
            if (!s.valid) break;
            throughput = mul(throughput, s.weight);
            bsdfPdf = s.pdf;
            if (depth >= 3) {  // Russian roulette
                float q = std::min(0.95f, maxComponent(throughput));
                if (sampler.next1() >= q) break;
                throughput = throughput * (1 / q);
            }
            org = spawn(sp, s.wi);
            dir = s.wi;
        }
        return r;
    }

    Vec3f spawn(const ShadingPoint& sp, Vec3f wi) const {
        float side = dot(sp.geometricNormal, wi) >= 0 ? 1.f : -1.f;
        float scale = epsilon + 1e-6f * std::max(std::fabs(sp.position.x), std::max(std::fabs(sp.position.y), std::fabs(sp.position.z)));
        return sp.position + sp.geometricNormal * (side * scale);
    }
};

struct PixelSums {
    Vec3f radiance, emitted, albedo, normal, surface;
    float samples = 0, hits = 0, depth = 0, lum = 0, lum2 = 0;
};

/// The pixels the silhouette crosses after the first samples: some of their camera rays hit
/// and some missed, or a 4-neighbour's coverage differs (all against none).
std::vector<uint8_t> silhouettePixels(const engine::LargeVector<PixelSums>& sums, int w, int h, float albedoStep, float minNormalCos) {
    auto state = [&](size_t i) {
        const PixelSums& p = sums[i];
        return p.hits == 0 ? 0 : p.hits < p.samples ? 1 : 2;
    };
    auto albedo = [&](size_t i) { return sums[i].hits > 0 ? sums[i].albedo * (1 / sums[i].hits) : Vec3f{}; };
    auto differ = [&](size_t i, size_t j) {
        const int s = state(i);
        if (s != state(j)) return true;
        if (s == 0) return false;
        if (dot(normalizedOr(sums[i].normal, {0, 0, 1}), normalizedOr(sums[j].normal, {0, 0, 1})) < minNormalCos) return true;
        if (!(albedoStep > 0)) return false;
        const Vec3f d = albedo(i) - albedo(j);
        return std::max(std::fabs(d.x), std::max(std::fabs(d.y), std::fabs(d.z))) > albedoStep;
    };
    std::vector<uint8_t> edge(size_t(w) * size_t(h), 0);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const size_t i = size_t(y) * size_t(w) + size_t(x);
            bool e = state(i) == 1;
            if (x > 0) e = e || differ(i, i - 1);
            if (x + 1 < w) e = e || differ(i, i + 1);
            if (y > 0) e = e || differ(i, i - size_t(w));
            if (y + 1 < h) e = e || differ(i, i + size_t(w));
            edge[i] = e;
        }
    return edge;
}

/// How many more samples an edge pixel gets, as a share of the first pass's: the silhouette
/// factor's, unless the edges together would take more than edgeSampleBudget of the pass's
/// samples over the covered pixels.
float edgeSampleShare(const std::vector<uint8_t>& edges, const engine::LargeVector<PixelSums>& sums, const RenderOptions& o) {
    const float most = o.silhouetteSampleFactor - 1;
    if (!(o.edgeSampleBudget > 0)) return most;
    size_t edgePixels = 0, covered = 0;
    for (size_t i = 0; i < edges.size(); ++i) edgePixels += edges[i], covered += sums[i].hits > 0 ? 1 : 0;
    if (edgePixels == 0) return 0;
    return std::min(most, o.edgeSampleBudget * float(covered) / float(edgePixels));
}

/// The ground plane of the shadow catcher: points p with dot(p, up) = height.
struct GroundPlane {
    Vec3f up;
    float height = 0;
};

/// The shadow is the ground's ambient occlusion under a uniform sky above it (world up, not
/// the studio's camera-relative lights, so every view of a model shows the same shadow, as in
/// a product photo on a light table): the cosine-weighted fraction of the sky the model hides
/// from each point of the plane. It is soft, so it is estimated on a grid of kShadowCell ×
/// kShadowCell pixel cells, kShadowSamples stratified directions each (8 rays per pixel) through
/// each cell's centre, smoothed over 3 × 3 cells and interpolated. 0 where the centre's ray misses the
/// plane or meets it from below.
constexpr int kShadowCell = 4, kShadowSamples = 128;

struct ShadowGrid {
    int width = 0, height = 0;
    std::vector<float> blocked;  // fraction in [0, 1], per cell
    float at(float px, float py) const {  // bilinear, px and py in pixels
        const float gx = std::clamp(px / kShadowCell - 0.5f, 0.f, float(width - 1)), gy = std::clamp(py / kShadowCell - 0.5f, 0.f, float(height - 1));
        const int x0 = int(gx), y0 = int(gy), x1 = std::min(x0 + 1, width - 1), y1 = std::min(y0 + 1, height - 1);
        const float fx = gx - float(x0), fy = gy - float(y0);
        auto v = [&](int x, int y) { return blocked[size_t(y) * size_t(width) + size_t(x)]; };
        return (v(x0, y0) * (1 - fx) + v(x1, y0) * fx) * (1 - fy) + (v(x0, y1) * (1 - fx) + v(x1, y1) * fx) * fy;
    }
};

float blockedFraction(const GroundPlane& g, const RenderScene& scene, Vec3f eye, Vec3f dir, float epsilon, uint32_t cell) {
    const float denom = dot(dir, g.up);
    if (!(denom < -1e-6f)) return 0;
    const float t = (g.height - dot(eye, g.up)) / denom;
    if (!(t > 0) || !std::isfinite(t)) return 0;
    const Vec3f p = eye + dir * t + g.up * epsilon;
    const Frame frame(g.up);
    int blocked = 0;
    for (int k = 0; k < kShadowSamples; ++k) {
        Sampler sampler(cell, uint32_t(k));
        if (scene.occluded(p, frame.toWorld(cosineHemisphere(sampler.next2())), INFINITY)) ++blocked;
    }
    return float(blocked) / float(kShadowSamples);
}

}  // namespace

RenderResult Renderer::render(const CameraView& cam, const RenderOptions& o) const {
    validate(o);
    if (impl_->scene.empty()) throw Error(ErrorCode::Unprocessable, "the model has no triangles to render");
    if (!isFinite(cam.eye) || !isFinite(cam.target) || length(cam.target - cam.eye) == 0 || !(cam.verticalFovDeg > 0 && cam.verticalFovDeg < 180))
        throw Error(ErrorCode::InvalidInput, "render: the camera needs distinct, finite eye and target and a field of view in (0, 180)");
    const auto start = std::chrono::steady_clock::now();
    const Basis b = cameraBasis(cam.target - cam.eye, cam.up);
    const float ty = std::tan(cam.verticalFovDeg * kPi / 360), tx = ty * float(o.width) / float(o.height);
    if (o.lighting == Lighting::Map && (!o.environmentMap || o.environmentMap->width < 2 || o.environmentMap->height < 1))
        throw Error(ErrorCode::InvalidInput, "render: Lighting::Map without an environment map");
    const Environment env = o.lighting == Lighting::Uniform ? Environment::uniform(o.uniformRadiance)
                            : o.lighting == Lighting::Map   ? Environment::map(*o.environmentMap, o.lightIntensity)
                                                            : Environment::studio(b.forward, b.up, b.right, o.lightIntensity);
    const float radius = impl_->bound.radius > 0 ? impl_->bound.radius : 1;
    const Tracer tracer{impl_->scene, impl_->tables, env, o.maxPathLength, 1e-5f * radius, 2 * ty / float(o.height)};

    GroundPlane ground;
    if (o.shadowCatcher) {
        ground.up = normalizedOr(o.up, {0, 1, 0});
        ground.height = INFINITY;
        for (Vec3f p : impl_->scene.framingPoints()) ground.height = std::min(ground.height, dot(p, ground.up));
        ground.height -= impl_->scene.framingRadius();  // under the points' spheres
    }
    const int w = o.width, h = o.height, tile = 16;
    const int tilesX = (w + tile - 1) / tile, tilesY = (h + tile - 1) / tile;
    engine::LargeVector<PixelSums> sums(size_t(w) * size_t(h));  // huge pages: see GuideBuffers
    std::atomic<uint64_t> rays{0};
    // 4 × 4 blocks that no triangle's image reaches: every camera ray misses (background).
    const std::vector<uint8_t> covered = impl_->scene.coveredCells({cam.eye, b.forward, b.right, b.up, tx, ty, w, h}, 4);
    const int blocksX = (w + 3) / 4;
    std::vector<std::vector<TracedRay>> tileRays(o.rayLog ? size_t(tilesX) * size_t(tilesY) : 0);
    // Samples first .. last - 1 of every pixel, or of the pixels `mask` marks.
    auto tracePass = [&](int first, int last, const std::vector<uint8_t>* mask) {
        tbb::parallel_for(0, tilesX * tilesY, [&](int t) {
            if (o.cancel && o.cancel->load(std::memory_order_relaxed)) return;
            uint64_t local = 0;
            std::vector<TracedRay>* log = o.rayLog ? &tileRays[size_t(t)] : nullptr;
            MaterialCache materials;
            const int x0 = (t % tilesX) * tile, y0 = (t / tilesX) * tile;
            // 4 × 4 pixel blocks: each sample's camera rays go together (intersect16), then
            // each path goes on alone. Per pixel the samples are still summed in order.
            for (int by = y0; by < std::min(h, y0 + tile); by += 4)
                for (int bx = x0; bx < std::min(w, x0 + tile); bx += 4) {
                    if (!covered[size_t(by / 4) * size_t(blocksX) + size_t(bx / 4)]) continue;
                    std::optional<PixelSeeds> seeds[16];  // shared by the pass's samples of each pixel
                    int inside[16];
                    bool any = false;
                    for (int k = 0; k < 16; ++k) {
                        const int x = bx + (k & 3), y = by + (k >> 2);
                        const size_t i = size_t(y) * size_t(w) + size_t(x);
                        inside[k] = x < w && y < h && (!mask || (*mask)[i]);
                        if (inside[k]) seeds[k].emplace(uint32_t(i)), any = true;
                    }
                    if (!any) continue;
                    for (int s = first; s < last; ++s) {
                        Vec3f dirs[16];
                        int valid[16];
                        std::optional<Sampler> samplers[16];
                        for (int k = 0; k < 16; ++k) {
                            const int x = bx + (k & 3), y = by + (k >> 2);
                            valid[k] = inside[k];
                            dirs[k] = b.forward;
                            if (!valid[k]) continue;
                            Sampler& sampler = samplers[k].emplace(*seeds[k], uint32_t(s));
                            Vec2f j = sampler.next2();
                            float sx = (2 * (float(x) + j.x) / float(w) - 1) * tx, sy = (1 - 2 * (float(y) + j.y) / float(h)) * ty;
                            dirs[k] = normalize(b.forward + b.right * sx + b.up * sy);
                        }
                        RTCRayHit hits[16];
                        impl_->scene.intersect16(cam.eye, dirs, valid, hits);
                        if (log)
                            for (int k = 0; k < 16; ++k)
                                if (valid[k]) log->push_back({cam.eye, dirs[k], false});
                        for (int k = 0; k < 16; ++k) {
                            if (!valid[k]) continue;
                            const int x = bx + (k & 3), y = by + (k >> 2);
                            PixelSums& px = sums[size_t(y) * size_t(w) + size_t(x)];
                            px.samples += 1;
                            PathResult r = tracer.trace(cam.eye, dirs[k], *samplers[k], materials, &hits[k], log);
                            local += r.rays;
                            if (!r.hit) continue;
                            Vec3f l = r.radiance, e = r.emitted;
                            if (!std::isfinite(l.x + l.y + l.z)) l = {}, e = {};
                            px.radiance += l, px.emitted += e, px.albedo += r.albedo, px.normal += r.normal, px.surface += r.surface;
                            px.hits += 1, px.depth += r.depth;
                            float lum = luminance(l);
                            px.lum += lum, px.lum2 += lum * lum;
                        }
                    }
                }
            rays += local;
        });
        for (auto& tileLog : tileRays) {
            o.rayLog->insert(o.rayLog->end(), tileLog.begin(), tileLog.end());
            tileLog.clear();
        }
        if (o.cancel && o.cancel->load()) throw Error(ErrorCode::Cancelled, "render cancelled");
    };
    auto overBudget = [&] {
        const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
        return o.timeBudgetMs > 0 && ms > o.timeBudgetMs;
    };
    const int pass = std::min(o.samplesPerPixel, 8);
    int done = 0;
    for (int first = 0; first < o.samplesPerPixel; first += pass) {
        const int last = std::min(o.samplesPerPixel, first + pass);
        tracePass(first, last, nullptr);
        done = last;
        if (overBudget()) break;
    }
    // The silhouette, albedo edges and creases: their pixels' coverage (the alpha, which no
    // denoiser smooths), mean albedo and mean normal are fractions of their samples, so they
    // get more of them, continuing their own sequences; within edgeSampleBudget of the pass's
    // samples in all (a frame of edges, a many-part engine, gets fewer per edge pixel).
    if (done == o.samplesPerPixel && o.silhouetteSampleFactor > 1 && !overBudget()) {
        const std::vector<uint8_t> edges = silhouettePixels(sums, w, h, o.edgeAlbedoStep, std::cos(o.edgeNormalDeg * kPi / 180));
        const int edgeSamples = int(std::lround(float(done) * edgeSampleShare(edges, sums, o)));
        for (int first = done; first < done + edgeSamples; first += pass) tracePass(first, std::min(done + edgeSamples, first + pass), &edges);
    }

    GuideBuffers g;
    g.width = w, g.height = h;
    const size_t n = sums.size();
    g.color.resize(n), g.emission.resize(n), g.albedo.resize(n), g.surface.resize(n), g.normal.resize(n), g.depth.resize(n), g.coverage.resize(n), g.variance.resize(n);
    for (size_t i = 0; i < n; ++i) {
        const PixelSums& p = sums[i];
        float inv = p.hits > 0 ? 1 / p.hits : 0;
        g.color[i] = p.radiance * inv, g.emission[i] = p.emitted * inv, g.albedo[i] = p.albedo * inv, g.surface[i] = p.surface * inv;
        g.normal[i] = normalizedOr(p.normal, {0, 0, 1});
        g.depth[i] = p.depth * inv;
        g.coverage[i] = p.samples > 0 ? p.hits / p.samples : 0;
        float mean = p.lum * inv;
        g.variance[i] = p.hits > 1 ? std::max(0.f, p.lum2 * inv - mean * mean) / (p.hits - 1) : 1e4f;
    }
    if (o.denoise && done <= o.denoiseMaxSpp) denoise(g, o.denoiser);

    ShadowGrid shadow;
    if (o.shadowCatcher && !(o.cancel && o.cancel->load())) {
        shadow.width = (w + kShadowCell - 1) / kShadowCell, shadow.height = (h + kShadowCell - 1) / kShadowCell;
        shadow.blocked.assign(size_t(shadow.width) * size_t(shadow.height), 0.f);
        tbb::parallel_for(0, shadow.height, [&](int gy) {
            for (int gx = 0; gx < shadow.width; ++gx) {
                const float px = (float(gx) + 0.5f) * kShadowCell, py = (float(gy) + 0.5f) * kShadowCell;
                const float sx = (2 * px / float(w) - 1) * tx, sy = (1 - 2 * py / float(h)) * ty;
                const uint32_t cell = uint32_t(gy) * uint32_t(shadow.width) + uint32_t(gx);
                shadow.blocked[cell] = blockedFraction(ground, impl_->scene, cam.eye, normalize(b.forward + b.right * sx + b.up * sy), tracer.epsilon, cell);
            }
        });
        std::vector<float> smoothed(shadow.blocked.size());
        for (int gy = 0; gy < shadow.height; ++gy)
            for (int gx = 0; gx < shadow.width; ++gx) {
                float sum = 0, weight = 0;
                for (int dy = -1; dy <= 1; ++dy)
                    for (int dx = -1; dx <= 1; ++dx) {
                        const int x = gx + dx, y = gy + dy;
                        if (x < 0 || y < 0 || x >= shadow.width || y >= shadow.height) continue;
                        const float k = float((2 - std::abs(dx)) * (2 - std::abs(dy)));  // 1 2 1 binomial
                        sum += k * shadow.blocked[size_t(y) * size_t(shadow.width) + size_t(x)], weight += k;
                    }
                smoothed[size_t(gy) * size_t(shadow.width) + size_t(gx)] = sum / weight;
            }
        shadow.blocked.swap(smoothed);
    }
    const float opacity = std::clamp(o.shadowOpacity, 0.f, 1.f);
    RenderResult result;
    result.camera = cam;
    result.image.width = w, result.image.height = h;
    result.image.rgba.resize(n * 4);
    for (size_t i = 0; i < n; ++i) {
        float a = g.coverage[i];
        Vec3f c = g.color[i];
        // The shadow is black behind the model's coverage: straight alpha over it, or the
        // background colour darkened.
        const float s = shadow.blocked.empty() ? 0.f : opacity * shadow.at(float(i % size_t(w)) + 0.5f, float(i / size_t(w)) + 0.5f);
        if (!o.transparentBackground) c = c * a + o.backgroundColor * ((1 - a) * (1 - s)), a = 1;
        else if (s > 0) {
            const float total = a + (1 - a) * s;
            c = total > 0 ? c * (a / total) : c;
            a = total;
        }
        result.image.rgba[4 * i] = c.x, result.image.rgba[4 * i + 1] = c.y, result.image.rgba[4 * i + 2] = c.z;
        result.image.rgba[4 * i + 3] = a;
    }
    result.stats.rays = rays.load();
    result.stats.samplesPerPixel = done;
    result.stats.milliseconds = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    return result;
}

}  // namespace vantage::render
