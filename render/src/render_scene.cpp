#include "render_scene.hpp"

#include "vantage/engine/core/error.hpp"
#include "vantage/engine/mesh/mesh.hpp"
#include "vantage/engine/mesh/point_spacing.hpp"
#include "vantage/engine/mesh/prepare.hpp"
#include "vantage/render/render.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <cstring>

namespace vantage::render {
namespace {

using engine::Error;
using engine::ErrorCode;

using engine::transformPoint;
using engine::transformVector;

/// Stochastic transparency for blended materials: a hash of the hit, so that the same ray
/// always makes the same choice (deterministic), and different rays average to the alpha.
float blendThreshold(uint32_t prim, float u, float v, float dx) {
    uint32_t bits[3];
    std::memcpy(&bits[0], &u, 4), std::memcpy(&bits[1], &v, 4), std::memcpy(&bits[2], &dx, 4);
    return Sampler::unit(Sampler::hash(prim * 0x9E3779B9u ^ Sampler::hash(bits[0] ^ Sampler::hash(bits[1] ^ Sampler::hash(bits[2])))));
}

void alphaFilter(const RTCFilterFunctionNArguments* args) {
    const auto& g = *static_cast<const RenderScene::GeometryData*>(args->geometryUserPtr);
    for (unsigned i = 0; i < args->N; ++i) {
        if (args->valid[i] != -1) continue;
        uint32_t prim = RTCHitN_primID(args->hit, args->N, i);
        float u = RTCHitN_u(args->hit, args->N, i), v = RTCHitN_v(args->hit, args->N, i);
        float alpha = g.scene->alphaAt(g, prim, u, v);
        bool pass = g.material->alphaMode == engine::AlphaMode::Mask
                        ? alpha < g.material->alphaCutoff
                        : alpha < blendThreshold(prim, u, v, RTCRayN_dir_x(args->ray, args->N, i));
        if (pass) args->valid[i] = 0;
    }
}

/// Area-weighted normals over positions welded across texture seams (glTF without normals is
/// flat by its specification; an OBJ without `vn` is shown smooth by convention).
std::vector<Vec3f> smoothNormals(const engine::Primitive& p) {
    engine::Bounds3f box;
    for (Vec3f v : p.positions) box.add(v);
    std::vector<Vec3f> welded;
    std::vector<uint32_t> of = engine::weldPositions(p.positions, 1e-6f * length(box.diagonal()), welded);
    engine::TriangleMesh m{welded, {}};
    m.triangles.reserve(p.triangles.size());
    for (const auto& t : p.triangles) m.triangles.push_back({of[t[0]], of[t[1]], of[t[2]]});
    std::vector<Vec3f> n = engine::areaWeightedNormals(m), out(p.positions.size());
    for (size_t v = 0; v < out.size(); ++v) out[v] = n[of[v]];
    return out;
}

/// Levels 1, 2, … down to 1 × 1, each a 2 × 2 box of the one above (an odd last row or column
/// folds into its neighbour). Colour textures (`srgb`) are averaged in linear light and encoded
/// again, so a fine black-and-white pattern becomes the grey it looks like, not a darker one.
std::vector<engine::Image> mipLevels(const engine::Image& base, bool srgb, const std::array<float, 256>& toLinear) {
    std::vector<engine::Image> levels;
    if (base.width <= 0 || base.height <= 0 || base.channels <= 0 || base.pixels.size() < size_t(base.width) * size_t(base.height) * size_t(base.channels))
        return levels;
    const engine::Image* prev = &base;
    while (prev->width > 1 || prev->height > 1) {
        engine::Image next;
        next.width = std::max(1, prev->width / 2), next.height = std::max(1, prev->height / 2), next.channels = prev->channels;
        next.pixels.resize(size_t(next.width) * size_t(next.height) * size_t(next.channels));
        const int ch = prev->channels;
        for (int y = 0; y < next.height; ++y)
            for (int x = 0; x < next.width; ++x)
                for (int k = 0; k < ch; ++k) {
                    const bool linearize = srgb && k < 3 && ch >= 3;  // alpha and data channels stay as stored
                    float sum = 0;
                    for (int dy = 0; dy < 2; ++dy)
                        for (int dx = 0; dx < 2; ++dx) {
                            int sx = std::min(prev->width - 1, 2 * x + dx), sy = std::min(prev->height - 1, 2 * y + dy);
                            uint8_t v = prev->pixels[(size_t(sy) * size_t(prev->width) + size_t(sx)) * size_t(ch) + size_t(k)];
                            sum += linearize ? toLinear[v] : float(v) / 255;
                        }
                    float mean = sum / 4;
                    if (linearize) mean = linearToSrgb(mean);
                    next.pixels[(size_t(y) * size_t(next.width) + size_t(x)) * size_t(ch) + size_t(k)] = uint8_t(std::lround(std::clamp(mean, 0.f, 1.f) * 255));
                }
        levels.push_back(std::move(next));
        prev = &levels.back();
    }
    return levels;
}

float wrapCoord(float t, engine::Wrap mode) {
    switch (mode) {
        case engine::Wrap::ClampToEdge: return std::clamp(t, 0.f, 1.f);
        case engine::Wrap::MirroredRepeat: {
            float f = t - 2 * std::floor(t / 2);
            return f > 1 ? 2 - f : f;
        }
        case engine::Wrap::Repeat: break;
    }
    return t - std::floor(t);
}

/// An Embree device whose triangles sit in 8-wide BVHs where the CPU has AVX2. On AVX-512 CPUs
/// Embree's default is a 4-wide BVH, chosen for 16-ray packets; the path tracer's secondary
/// rays go one at a time, and single rays traversed the 8-wide one faster (2-core Xeon,
/// Stanford bunny: 500-560 against 660-690 ns per diffuse bounce ray, frames 3-9 % faster,
/// the same images). A configuration Embree refuses falls back to its defaults.
RTCDevice newDevice() {
#if defined(__x86_64__)
    if (__builtin_cpu_supports("avx2")) {
        if (RTCDevice device = rtcNewDevice("tri_accel=bvh8.triangle4")) {
            RTCScene probe = rtcNewScene(device);
            RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
            auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), 3));
            auto* i = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), 1));
            if (v && i) {
                const float corners[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
                std::memcpy(v, corners, sizeof corners);
                i[0] = 0, i[1] = 1, i[2] = 2;
            }
            rtcCommitGeometry(g);
            rtcAttachGeometry(probe, g);
            rtcReleaseGeometry(g);
            rtcCommitScene(probe);
            rtcReleaseScene(probe);
            if (v && i && rtcGetDeviceError(device) == RTC_ERROR_NONE) return device;
            rtcReleaseDevice(device);
        }
    }
#endif
    return rtcNewDevice(nullptr);
}

}  // namespace

RTCGeometry RenderScene::triangleGeometry(const engine::Primitive& prim, const engine::Mat4f* toWorld, GeometryData& data) {
    RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
    // Embree allocates these with the padding its SIMD loads read past the end (16 bytes).
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                          3 * sizeof(float), prim.positions.size()));
    auto* idx = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                               3 * sizeof(uint32_t), prim.triangles.size()));
    if (!v || !idx) {
        rtcReleaseGeometry(geom);
        throw Error(ErrorCode::Internal, "Embree: cannot allocate geometry buffers");
    }
    for (size_t k = 0; k < prim.positions.size(); ++k) {
        Vec3f p = toWorld ? transformPoint(*toWorld, prim.positions[k]) : prim.positions[k];
        v[3 * k] = p.x, v[3 * k + 1] = p.y, v[3 * k + 2] = p.z;
    }
    std::memcpy(idx, prim.triangles.data(), prim.triangles.size() * 3 * sizeof(uint32_t));
    rtcSetGeometryUserData(geom, &data);
    if (data.material->alphaMode != engine::AlphaMode::Opaque) {
        rtcSetGeometryIntersectFilterFunction(geom, alphaFilter);
        rtcSetGeometryOccludedFilterFunction(geom, alphaFilter);
    }
    rtcCommitGeometry(geom);
    return geom;
}

/// The uniform scale of a transform (the cube root of its determinant's size): what a point's
/// radius is multiplied by in the world.
float uniformScale(const engine::Mat4f& t) {
    const Vec3f c0{t(0, 0), t(1, 0), t(2, 0)}, c1{t(0, 1), t(1, 1), t(2, 1)}, c2{t(0, 2), t(1, 2), t(2, 2)};
    return std::cbrt(std::fabs(dot(c0, cross(c1, c2))));
}

/// Sphere radius / the point cloud's spacing (the median distance to the 4th nearest point,
/// pointSpacing): above 1/√2 the spheres of a square grid cover it without gaps, so a scanned
/// surface reads as a surface; at 0.75 a sparse cloud still shows its points as points.
constexpr float kPointRadiusPerSpacing = 0.75f;

RTCGeometry RenderScene::pointGeometry(const engine::Primitive& prim, const engine::Mat4f* toWorld, GeometryData& data) {
    // Embree's spheres: (x, y, z, radius) per point, the radius in the space of the positions.
    const float radius = data.pointRadius * (toWorld ? uniformScale(*toWorld) : 1.f);
    RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_SPHERE_POINT);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4,
                                                          4 * sizeof(float), prim.positions.size()));
    if (!v) {
        rtcReleaseGeometry(geom);
        throw Error(ErrorCode::Internal, "Embree: cannot allocate geometry buffers");
    }
    for (size_t k = 0; k < prim.positions.size(); ++k) {
        Vec3f p = toWorld ? transformPoint(*toWorld, prim.positions[k]) : prim.positions[k];
        v[4 * k] = p.x, v[4 * k + 1] = p.y, v[4 * k + 2] = p.z, v[4 * k + 3] = radius;
    }
    rtcSetGeometryUserData(geom, &data);
    rtcCommitGeometry(geom);
    return geom;
}

RTCGeometry RenderScene::geometry(const engine::Primitive& prim, const engine::Mat4f* toWorld, GeometryData& data) {
    return prim.points ? pointGeometry(prim, toWorld, data) : triangleGeometry(prim, toWorld, data);
}

namespace {

/// The one point set of the scene when it is placed by one instance: its primitive and the
/// instance's transform; none for a scene without points or with several placements of them.
std::pair<const engine::Primitive*, const engine::Mat4f*> onlyPointSet(const engine::Scene& scene) {
    std::pair<const engine::Primitive*, const engine::Mat4f*> found{nullptr, nullptr};
    for (const auto& inst : scene.instances) {
        if (inst.mesh < 0 || size_t(inst.mesh) >= scene.meshes.size()) continue;
        for (const auto& prim : scene.meshes[size_t(inst.mesh)].primitives)
            if (prim.points) {
                if (found.first) return {nullptr, nullptr};
                found = {&prim, &inst.transform};
            }
    }
    return found;
}

}  // namespace

RenderScene::RenderScene(const engine::Scene& scene, const SceneFacts& facts) : scene_(scene) {
    for (int i = 0; i < 256; ++i) srgbToLinear_[size_t(i)] = srgbToLinear(float(i) / 255);
    // Which images hold colour (sRGB) and which data (normals, roughness), for their mip levels.
    std::vector<int> use(scene.images.size(), 0);  // bit 1: colour, bit 2: data
    auto mark = [&](const engine::TextureRef& r, int bit) {
        if (r.present() && size_t(r.texture) < scene.textures.size()) {
            int image = scene.textures[size_t(r.texture)].image;
            if (image >= 0 && size_t(image) < use.size()) use[size_t(image)] |= bit;
        }
    };
    for (const auto& m : scene.materials) {
        mark(m.baseColorTexture, 1), mark(m.emissiveTexture, 1);
        mark(m.metallicRoughnessTexture, 2), mark(m.normalTexture, 2), mark(m.occlusionTexture, 2);
        mark(m.roughnessTexture, 2), mark(m.metallicTexture, 2), mark(m.bumpTexture, 2);
    }
    mips_.resize(scene.images.size());
    for (size_t i = 0; i < scene.images.size(); ++i)
        if (use[i]) mips_[i] = mipLevels(scene.images[i], use[i] == 1, srgbToLinear_);
    device_ = newDevice();
    if (!device_) throw Error(ErrorCode::Internal, "Embree: cannot create a device");
    packets_ = rtcGetDeviceProperty(device_, RTC_DEVICE_PROPERTY_NATIVE_RAY16_SUPPORTED) == 0;
    // Embree's default (medium) build: a thumbnail renders a few small views of each model, and
    // the high-quality build (spatial splits) cost more than it saved. Stanford bunny, 2-core
    // Xeon: the renderer's set-up took 270-306 ms with it and 83-102 ms without, while 256² frames
    // (16 spp, path length 8) took the same time either way within this machine's noise.
    const RTCBuildQuality quality = RTC_BUILD_QUALITY_MEDIUM;
    std::vector<int> uses(scene.meshes.size(), 0);
    for (const auto& inst : scene.instances)
        if (inst.mesh >= 0 && size_t(inst.mesh) < scene.meshes.size()) ++uses[size_t(inst.mesh)];

    const auto onlyPoints = onlyPointSet(scene);
    const float onlyPointsScale = onlyPoints.second ? uniformScale(*onlyPoints.second) : 0.f;
    meshScenes_.assign(scene.meshes.size(), nullptr);
    geometries_.resize(scene.meshes.size());
    for (size_t m = 0; m < scene.meshes.size(); ++m) {
        auto& geoms = geometries_[m];
        for (const auto& prim : scene.meshes[m].primitives) {
            const engine::Material* mat = prim.material >= 0 && size_t(prim.material) < scene.materials.size()
                                              ? &scene.materials[size_t(prim.material)]
                                              : &defaultMaterial_;
            geoms.push_back({this, &prim, mat, {}});
            geoms.back().textured = mat->baseColorTexture.present() || mat->metallicRoughnessTexture.present() || mat->normalTexture.present() ||
                                    mat->occlusionTexture.present() || mat->emissiveTexture.present() || mat->roughnessTexture.present() ||
                                    mat->metallicTexture.present();
            if (prim.points) {
                // The caller's world spacing, in the primitive's units (the instance scales
                // them back); else measured here.
                const float spacing = onlyPoints.first == &prim && facts.pointSpacing > 0 && onlyPointsScale > 0
                                          ? facts.pointSpacing / onlyPointsScale
                                          : engine::pointSpacing(prim.positions);
                if (!(spacing > 0))
                    throw Error(ErrorCode::Unprocessable, "every point of the point cloud is at the same place: nothing to frame");
                geoms.back().pointRadius = kPointRadiusPerSpacing * spacing;
                hasPoints_ = true;
            } else if (prim.normals.empty() && scene.format == engine::ModelFormat::Obj) {
                geoms.back().smoothNormals = smoothNormals(prim);
            }
        }
        if (uses[m] < 2) continue;  // placed once: flattened into the top scene below
        RTCScene ms = nullptr;
        for (size_t p = 0; p < geoms.size(); ++p) {
            const auto& prim = *geoms[p].primitive;
            if (!drawable(prim)) continue;
            if (!ms) ms = rtcNewScene(device_), rtcSetSceneBuildQuality(ms, quality);
            RTCGeometry geom = geometry(prim, nullptr, geoms[p]);
            rtcAttachGeometryByID(ms, geom, unsigned(p));
            rtcReleaseGeometry(geom);
        }
        if (ms) rtcCommitScene(ms);
        meshScenes_[m] = ms;
    }

    size_t worldVertices = 0;
    for (const auto& inst : scene.instances)
        if (inst.mesh >= 0 && size_t(inst.mesh) < scene.meshes.size())
            for (const auto& prim : scene.meshes[size_t(inst.mesh)].primitives) worldVertices += prim.positions.size();
    const size_t stride = std::max<size_t>(1, worldVertices / 250000);
    size_t counter = 0;
    for (const auto& inst : scene.instances) {
        if (inst.mesh < 0 || size_t(inst.mesh) >= scene.meshes.size()) continue;
        const size_t m = size_t(inst.mesh);
        InstanceData d;
        d.toWorld = inst.transform;
        d.mesh = inst.mesh;
        const auto& t = inst.transform;
        Vec3f c0{t(0, 0), t(1, 0), t(2, 0)}, c1{t(0, 1), t(1, 1), t(2, 1)}, c2{t(0, 2), t(1, 2), t(2, 2)};
        // Rows of the cofactor matrix = det · M^-T: normals transform by it (then normalise).
        Vec3f r0 = cross(c1, c2), r1 = cross(c2, c0), r2 = cross(c0, c1);
        d.normalRows = {Vec3f{r0.x, r1.x, r2.x}, Vec3f{r0.y, r1.y, r2.y}, Vec3f{r0.z, r1.z, r2.z}};
        d.handedness = dot(c0, r0) < 0 ? -1.f : 1.f;
        d.identity = inst.transform.m == engine::Mat4f::identity().m;
        const auto instance = uint32_t(instances_.size());
        bool attached = false;
        if (meshScenes_[m]) {  // shared mesh: an Embree instance of its scene
            if (!top_) top_ = rtcNewScene(device_), rtcSetSceneBuildQuality(top_, quality);
            RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_INSTANCE);
            rtcSetGeometryInstancedScene(geom, meshScenes_[m]);
            rtcSetGeometryTransform(geom, 0, RTC_FORMAT_FLOAT4X4_COLUMN_MAJOR, inst.transform.m.data());
            rtcCommitGeometry(geom);
            rtcAttachGeometryByID(top_, geom, unsigned(topGeometries_.size()));
            rtcReleaseGeometry(geom);
            topGeometries_.push_back({instance, -1});
            attached = true;
        } else if (uses[m] == 1) {  // placed once: its triangles in world space, one level less to traverse
            for (size_t p = 0; p < geometries_[m].size(); ++p) {
                const auto& prim = *geometries_[m][p].primitive;
                if (!drawable(prim)) continue;
                if (!top_) top_ = rtcNewScene(device_), rtcSetSceneBuildQuality(top_, quality);
                RTCGeometry geom = geometry(prim, &inst.transform, geometries_[m][p]);
                rtcAttachGeometryByID(top_, geom, unsigned(topGeometries_.size()));
                rtcReleaseGeometry(geom);
                topGeometries_.push_back({instance, int(p)});
                attached = true;
            }
        }
        if (!attached) continue;
        instances_.push_back(d);
        const float scale = uniformScale(inst.transform);
        for (const GeometryData& g : geometries_[m])
            for (const auto& p : g.primitive->positions) {
                if (counter++ % stride != 0) continue;
                framingPoints_.push_back(transformPoint(inst.transform, p));
                if (g.primitive->points) framingRadius_ = std::max(framingRadius_, g.pointRadius * scale);
            }
    }
    if (top_) rtcCommitScene(top_);
}

RenderScene::~RenderScene() {
    if (top_) rtcReleaseScene(top_);
    for (RTCScene s : meshScenes_)
        if (s) rtcReleaseScene(s);
    if (device_) rtcReleaseDevice(device_);
}

bool RenderScene::intersect(Vec3f org, Vec3f dir, float tmax, RTCRayHit& rh) const {
    if (!top_) return false;
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    rh = {};
    rh.ray.org_x = org.x, rh.ray.org_y = org.y, rh.ray.org_z = org.z;
    rh.ray.dir_x = dir.x, rh.ray.dir_y = dir.y, rh.ray.dir_z = dir.z;
    rh.ray.tnear = 0, rh.ray.tfar = tmax, rh.ray.mask = ~0u;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(top_, &context, &rh);
    return rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
}

void RenderScene::intersect16(Vec3f org, const Vec3f* dirs, const int* valid, RTCRayHit* hits) const {
    for (int i = 0; i < 16; ++i) hits[i] = {}, hits[i].hit.geomID = RTC_INVALID_GEOMETRY_ID;
    if (!top_) return;
    if (!packets_) {
        for (int i = 0; i < 16; ++i)
            if (valid[i]) intersect(org, dirs[i], INFINITY, hits[i]);
        return;
    }
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    alignas(64) RTCRayHit16 packet;
    alignas(64) int lanes[16];
    for (int i = 0; i < 16; ++i) {
        lanes[i] = valid[i] ? -1 : 0;
        packet.ray.org_x[i] = org.x, packet.ray.org_y[i] = org.y, packet.ray.org_z[i] = org.z;
        packet.ray.dir_x[i] = dirs[i].x, packet.ray.dir_y[i] = dirs[i].y, packet.ray.dir_z[i] = dirs[i].z;
        packet.ray.tnear[i] = 0, packet.ray.tfar[i] = INFINITY, packet.ray.time[i] = 0;
        packet.ray.mask[i] = ~0u, packet.ray.id[i] = unsigned(i), packet.ray.flags[i] = 0;
        packet.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID, packet.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
    }
    rtcIntersect16(lanes, top_, &context, &packet);
    for (int i = 0; i < 16; ++i) {
        if (!valid[i]) continue;
        RTCRayHit& h = hits[i];
        h.ray.org_x = org.x, h.ray.org_y = org.y, h.ray.org_z = org.z;
        h.ray.dir_x = dirs[i].x, h.ray.dir_y = dirs[i].y, h.ray.dir_z = dirs[i].z;
        h.ray.tnear = 0, h.ray.tfar = packet.ray.tfar[i], h.ray.mask = ~0u;
        h.hit.geomID = packet.hit.geomID[i], h.hit.primID = packet.hit.primID[i], h.hit.instID[0] = packet.hit.instID[0][i];
        h.hit.u = packet.hit.u[i], h.hit.v = packet.hit.v[i];
        h.hit.Ng_x = packet.hit.Ng_x[i], h.hit.Ng_y = packet.hit.Ng_y[i], h.hit.Ng_z = packet.hit.Ng_z[i];
    }
}

bool RenderScene::occluded(Vec3f org, Vec3f dir, float tmax) const {
    if (!top_) return false;
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRay ray{};
    ray.org_x = org.x, ray.org_y = org.y, ray.org_z = org.z;
    ray.dir_x = dir.x, ray.dir_y = dir.y, ray.dir_z = dir.z;
    ray.tnear = 0, ray.tfar = tmax, ray.mask = ~0u;
    rtcOccluded1(top_, &context, &ray);
    return ray.tfar < 0;
}

namespace {
constexpr float kMaxCullingTangent = 5.6712818f;  // tan 80°
}  // namespace

bool PixelProjection::project(Vec3f p, Vec2f& pixel) const {
    const Vec3f q = p - eye;
    const float z = dot(q, forward);
    if (!(z > 0)) return false;
    // The inverse of the camera ray's pixel → direction map (Renderer::render).
    const float inv = 1 / z;
    pixel = {(dot(q, right) * inv / tx + 1) * 0.5f * float(width), (1 - dot(q, up) * inv / ty) * 0.5f * float(height)};
    return std::isfinite(pixel.x) && std::isfinite(pixel.y);
}

std::vector<uint8_t> RenderScene::coveredCells(const PixelProjection& camera, int cell) const {
    const int cellsX = (camera.width + cell - 1) / cell, cellsY = (camera.height + cell - 1) / cell;
    const size_t cells = size_t(cellsX) * size_t(cellsY);
    // Beyond 160° across, a pixel's angle near the frame's edges is finer than the rounding of
    // the camera's rays and of this projection: no culling.
    if (!(std::max(camera.tx, camera.ty) < kMaxCullingTangent)) return std::vector<uint8_t>(cells, 1);
    if (hasPoints_) return std::vector<uint8_t>(cells, 1);  // only triangles are projected here
    std::vector<uint8_t> covered(cells, 0);
    // Bounded work: beyond a few passes over the grid (many large triangles), mark everything.
    // The total is the same whatever the order, so the outcome does not depend on threads.
    const size_t budget = 16 * cells + 4 * scene_.worldTriangleCount();
    std::atomic<size_t> work{0};
    std::atomic<bool> unbounded{false};  // a triangle crosses the eye's plane or cannot be projected
    const float perCell = 1 / float(cell), slack = 1;  // pixels, for rounding (see the wide-camera test)
    enum : uint8_t { kBehind, kProjected, kUnprojectable };  // kUnprojectable: ahead, not finite
    std::vector<Vec2f> pixels;
    std::vector<uint8_t> state;
    for (const InstanceData& inst : instances_)
        for (const GeometryData& g : geometries_[size_t(inst.mesh)]) {
            const auto& prim = *g.primitive;
            pixels.resize(prim.positions.size()), state.resize(prim.positions.size());
            tbb::parallel_for(tbb::blocked_range<size_t>(0, prim.positions.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
                for (size_t v = r.begin(); v < r.end(); ++v) {
                    const Vec3f world = inst.identity ? prim.positions[v] : transformPoint(inst.toWorld, prim.positions[v]);
                    state[v] = !(dot(world - camera.eye, camera.forward) > 0) ? kBehind : camera.project(world, pixels[v]) ? kProjected : kUnprojectable;
                }
            });
            tbb::parallel_for(tbb::blocked_range<size_t>(0, prim.triangles.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
                for (size_t i = r.begin(); i < r.end(); ++i) {
                    if (unbounded.load(std::memory_order_relaxed) || work.load(std::memory_order_relaxed) > budget) return;
                    const auto& t = prim.triangles[i];
                    // Wholly behind the eye's plane: no camera ray reaches it (their directions
                    // all point forward). Partly behind: its image is unbounded.
                    const uint8_t s0 = state[t[0]], s1 = state[t[1]], s2 = state[t[2]];
                    if (s0 == kBehind && s1 == kBehind && s2 == kBehind) continue;
                    if (s0 != kProjected || s1 != kProjected || s2 != kProjected) {
                        unbounded = true;
                        return;
                    }
                    const Vec2f a = pixels[t[0]], b = pixels[t[1]], c = pixels[t[2]];
                    // The corners' rectangle holds the triangle's image, widened for rounding.
                    const float x0 = std::min({a.x, b.x, c.x}) - slack, x1 = std::max({a.x, b.x, c.x}) + slack;
                    const float y0 = std::min({a.y, b.y, c.y}) - slack, y1 = std::max({a.y, b.y, c.y}) + slack;
                    if (x1 < 0 || y1 < 0 || x0 >= float(camera.width) || y0 >= float(camera.height)) continue;
                    // Clamped to the image before the conversions (a corner near the eye's plane
                    // projects far outside it); scaled, not divided (integer division was most
                    // of the time), which the pixel of slack absorbs.
                    const int cx0 = int(std::max(x0, 0.f) * perCell), cx1 = std::min(cellsX - 1, int(std::min(x1, float(camera.width)) * perCell));
                    const int cy0 = int(std::max(y0, 0.f) * perCell), cy1 = std::min(cellsY - 1, int(std::min(y1, float(camera.height)) * perCell));
                    const size_t n = size_t(cx1 - cx0 + 1) * size_t(cy1 - cy0 + 1);
                    if (work.fetch_add(n, std::memory_order_relaxed) + n > budget) return;
                    // Several threads may mark one cell; they all write 1.
                    for (int cy = cy0; cy <= cy1; ++cy)
                        for (int cx = cx0; cx <= cx1; ++cx)
                            std::atomic_ref<uint8_t>(covered[size_t(cy) * size_t(cellsX) + size_t(cx)]).store(1, std::memory_order_relaxed);
                }
            });
            if (unbounded || work > budget) return std::vector<uint8_t>(cells, 1);
        }
    return covered;
}

Vec2f RenderScene::texcoord(const engine::Primitive& p, int set, const std::array<uint32_t, 3>& t,
                            const std::array<float, 3>& w) const {
    const auto& uv = set == 1 && !p.texcoords1.empty() ? p.texcoords1 : p.texcoords0;
    if (uv.empty()) return {0, 0};
    return {uv[t[0]].x * w[0] + uv[t[1]].x * w[1] + uv[t[2]].x * w[2], uv[t[0]].y * w[0] + uv[t[1]].y * w[1] + uv[t[2]].y * w[2]};
}

Vec4f RenderScene::bilinear(const engine::Image& img, const engine::Sampler& sampler, Vec2f uv, bool srgb) const {
    float fu = wrapCoord(uv.x, sampler.wrapS) * float(img.width) - 0.5f;
    float fv = wrapCoord(uv.y, sampler.wrapT) * float(img.height) - 0.5f;
    auto texel = [&](int xi, int yi) {
        auto wrapIndex = [](int i, int n, engine::Wrap mode) {
            if (mode == engine::Wrap::ClampToEdge) return std::clamp(i, 0, n - 1);
            i %= n;
            return i < 0 ? i + n : i;
        };
        xi = wrapIndex(xi, img.width, sampler.wrapS);
        yi = wrapIndex(yi, img.height, sampler.wrapT);
        const uint8_t* px = &img.pixels[(size_t(yi) * size_t(img.width) + size_t(xi)) * size_t(img.channels)];
        Vec4f out{1, 1, 1, 1};
        float* o = &out.x;
        if (img.channels <= 2) {  // grey (+ alpha)
            float g = srgb ? srgbToLinear_[px[0]] : float(px[0]) / 255;
            out = {g, g, g, img.channels == 2 ? float(px[1]) / 255 : 1.f};
        } else {
            for (int k = 0; k < 3; ++k) o[k] = srgb ? srgbToLinear_[px[k]] : float(px[k]) / 255;
            if (img.channels >= 4) out.w = float(px[3]) / 255;
        }
        return out;
    };
    if (sampler.magFilter == engine::Filter::Nearest) return texel(int(std::floor(fu + 0.5f)), int(std::floor(fv + 0.5f)));
    int x0 = int(std::floor(fu)), y0 = int(std::floor(fv));
    float ax = fu - float(x0), ay = fv - float(y0);
    Vec4f a = texel(x0, y0), b = texel(x0 + 1, y0), cc = texel(x0, y0 + 1), d = texel(x0 + 1, y0 + 1);
    auto mix = [](Vec4f p, Vec4f q, float f) {
        return Vec4f{p.x + (q.x - p.x) * f, p.y + (q.y - p.y) * f, p.z + (q.z - p.z) * f, p.w + (q.w - p.w) * f};
    };
    return mix(mix(a, b, ax), mix(cc, d, ax), ay);
}

Vec4f RenderScene::sampleTexture(const engine::TextureRef& ref, const engine::Primitive& p, const std::array<uint32_t, 3>& t,
                                 const std::array<float, 3>& w, bool srgb, float footprint, float worldArea) const {
    if (!ref.present() || size_t(ref.texture) >= scene_.textures.size()) return {1, 1, 1, 1};
    const auto& tex = scene_.textures[size_t(ref.texture)];
    if (tex.image < 0 || size_t(tex.image) >= scene_.images.size()) return {1, 1, 1, 1};
    const auto& img = scene_.images[size_t(tex.image)];
    if (img.width <= 0 || img.height <= 0 || img.channels <= 0) return {1, 1, 1, 1};
    Vec2f uv = texcoord(p, ref.texCoord, t, w);
    // KHR_texture_transform: scale, then rotate, then offset.
    const auto& x = ref.transform;
    float su = uv.x * x.scale.x, sv = uv.y * x.scale.y, c = std::cos(x.rotation), s = std::sin(x.rotation);
    uv = {c * su + s * sv + x.offset.x, -s * su + c * sv + x.offset.y};
    // The level of detail of a ray cone (Akenine-Möller et al. 2019): the cone's width in
    // texels, from the triangle's texel area per world area.
    float lod = 0;
    const auto& levels = mips_[size_t(tex.image)];
    if (footprint > 0 && worldArea > 0 && !levels.empty() && tex.sampler.mipmaps) {
        Vec2f a = texcoord(p, ref.texCoord, t, {1, 0, 0}), b = texcoord(p, ref.texCoord, t, {0, 1, 0}), d = texcoord(p, ref.texCoord, t, {0, 0, 1});
        float uvArea = 0.5f * std::fabs((b.x - a.x) * (d.y - a.y) - (d.x - a.x) * (b.y - a.y)) * std::fabs(x.scale.x * x.scale.y);
        float texelsPerUnit = std::sqrt(uvArea * float(img.width) * float(img.height) / worldArea);
        lod = std::log2(std::max(footprint * texelsPerUnit, 1e-6f));
    }
    if (!(lod > 0)) return bilinear(img, tex.sampler, uv, srgb);
    lod = std::min(lod, float(levels.size()));
    const int l0 = int(lod);
    const float f = lod - float(l0);
    auto level = [&](int l) -> const engine::Image& { return l == 0 ? img : levels[size_t(l - 1)]; };
    Vec4f p0 = bilinear(level(l0), tex.sampler, uv, srgb);
    if (f <= 0 || size_t(l0) >= levels.size()) return p0;
    Vec4f p1 = bilinear(level(l0 + 1), tex.sampler, uv, srgb);
    return {p0.x + (p1.x - p0.x) * f, p0.y + (p1.y - p0.y) * f, p0.z + (p1.z - p0.z) * f, p0.w + (p1.w - p0.w) * f};
}

float RenderScene::alphaAt(const GeometryData& g, uint32_t triangle, float u, float v) const {
    const auto& p = *g.primitive;
    const auto& t = p.triangles[triangle];
    std::array<float, 3> w{1 - u - v, u, v};
    float a = g.material->baseColorFactor.w * sampleTexture(g.material->baseColorTexture, p, t, w, true).w;
    if (!p.colors.empty()) a *= p.colors[t[0]].w * w[0] + p.colors[t[1]].w * w[1] + p.colors[t[2]].w * w[2];
    return a;
}

ShadingPoint RenderScene::shadePoint(const RTCRayHit& rh, const GeometryData& g, const InstanceData& inst, bool instanced,
                                     Vec3f org, Vec3f dir) const {
    // A sphere: its normal is the hit's, its colour the point's; a point set has no texture
    // coordinates, so only the material's factors and the vertex colour apply.
    const auto& p = *g.primitive;
    const auto& m = *g.material;
    ShadingPoint sp;
    sp.position = org + dir * rh.ray.tfar;
    const Vec3f hitNormal{rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z};
    Vec3f ng = normalizedOr(instanced && !inst.identity ? Vec3f{dot(inst.normalRows[0], hitNormal), dot(inst.normalRows[1], hitNormal),
                                                               dot(inst.normalRows[2], hitNormal)}
                                                        : hitNormal,
                            dir * -1.f);
    if (dot(ng, dir) > 0) ng = ng * -1.f;  // from inside an overlapping sphere: the side the ray sees
    sp.geometricNormal = ng;
    sp.shading = Frame(ng);
    Vec3f color{m.baseColorFactor.x, m.baseColorFactor.y, m.baseColorFactor.z};
    if (rh.hit.primID < p.colors.size()) {
        const Vec4f c = p.colors[rh.hit.primID];
        color = mul(color, Vec3f{c.x, c.y, c.z});
    }
    auto unit = [](float x) { return std::isfinite(x) ? std::clamp(x, 0.f, 1.f) : 0.f; };
    sp.material.baseColor = {unit(color.x), unit(color.y), unit(color.z)};
    sp.material.metallic = unit(m.metallicFactor);
    sp.material.roughness = unit(m.roughnessFactor);
    sp.emission = m.emissiveFactor * m.emissiveStrength;
    return sp;
}

ShadingPoint RenderScene::shade(const RTCRayHit& rh, Vec3f org, Vec3f dir, float footprint) const {
    const bool instanced = rh.hit.instID[0] != RTC_INVALID_GEOMETRY_ID;
    const TopGeometry& top = topGeometries_[instanced ? rh.hit.instID[0] : rh.hit.geomID];
    const InstanceData& inst = instances_[top.instance];
    const GeometryData& g = geometries_[size_t(inst.mesh)][instanced ? rh.hit.geomID : unsigned(top.primitive)];
    if (g.primitive->points) return shadePoint(rh, g, inst, instanced, org, dir);
    const auto& p = *g.primitive;
    const auto& m = *g.material;
    const auto& t = p.triangles[rh.hit.primID];
    const std::array<float, 3> w{1 - rh.hit.u - rh.hit.v, rh.hit.u, rh.hit.v};
    ShadingPoint sp;
    sp.position = org + dir * rh.ray.tfar;
    auto toWorldNormal = [&](Vec3f n) {
        return normalize(inst.identity ? n : Vec3f{dot(inst.normalRows[0], n), dot(inst.normalRows[1], n), dot(inst.normalRows[2], n)});
    };
    // Only textures need the triangle's corners (their level of detail, a normal map's tangent).
    // Without them the geometric normal is the hit's: Embree's (v1 − v0) × (v2 − v0), in the
    // mesh's space for an instance and in world space for flattened geometry. Fetching the
    // corners was a cache miss per vertex, a tenth of the shading's time.
    Vec3f a, b, c, ng;
    float worldArea = 0;
    if (g.textured) {
        auto toWorld = [&](Vec3f v) { return inst.identity ? v : transformPoint(inst.toWorld, v); };
        a = toWorld(p.positions[t[0]]), b = toWorld(p.positions[t[1]]), c = toWorld(p.positions[t[2]]);
        const Vec3f crossed = cross(b - a, c - a);
        worldArea = 0.5f * length(crossed);
        ng = normalize(crossed);
    } else {
        const Vec3f hitNormal{rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z};
        ng = instanced ? toWorldNormal(hitNormal) : normalize(hitNormal);
    }
    Vec3f n = ng;
    const auto& normals = g.normals();
    if (!normals.empty()) {
        Vec3f local = normals[t[0]] * w[0] + normals[t[1]] * w[1] + normals[t[2]] * w[2];
        if (length(local) > 1e-8f) n = toWorldNormal(local);
        if (dot(n, ng) < 0) n = n * -1.f;  // shading normals on the winding's side
    }
    const bool back = dot(ng, dir) > 0;  // two-sided: shade the side the ray sees
    if (m.normalTexture.present()) {
        Vec3f tangent;
        float sign = 1;
        if (!p.tangents.empty()) {
            Vec4f t4 = p.tangents[t[0]];
            Vec3f tl = Vec3f{p.tangents[t[0]].x, p.tangents[t[0]].y, p.tangents[t[0]].z} * w[0] +
                       Vec3f{p.tangents[t[1]].x, p.tangents[t[1]].y, p.tangents[t[1]].z} * w[1] +
                       Vec3f{p.tangents[t[2]].x, p.tangents[t[2]].y, p.tangents[t[2]].z} * w[2];
            tangent = transformVector(inst.toWorld, tl);
            sign = t4.w < 0 ? -1.f : 1.f;
        } else {  // from the triangle's texture-space derivatives
            Vec2f u0 = texcoord(p, m.normalTexture.texCoord, t, {1, 0, 0}), u1 = texcoord(p, m.normalTexture.texCoord, t, {0, 1, 0}),
                  u2 = texcoord(p, m.normalTexture.texCoord, t, {0, 0, 1});
            float du1 = u1.x - u0.x, dv1 = u1.y - u0.y, du2 = u2.x - u0.x, dv2 = u2.y - u0.y;
            float det = du1 * dv2 - du2 * dv1;
            if (std::fabs(det) > 1e-12f) {
                tangent = ((b - a) * dv2 - (c - a) * dv1) * (1 / det);
                Vec3f bit = ((c - a) * du1 - (b - a) * du2) * (1 / det);
                sign = dot(cross(ng, tangent), bit) < 0 ? -1.f : 1.f;
            }
        }
        tangent = tangent - n * dot(n, tangent);
        if (length(tangent) > 1e-8f) {
            tangent = normalize(tangent);
            Vec3f bitangent = cross(n, tangent) * (sign * inst.handedness);
            Vec4f tn = sampleTexture(m.normalTexture, p, t, w, false, footprint, worldArea);
            Vec3f ts{(tn.x * 2 - 1) * m.normalScale, (tn.y * 2 - 1) * m.normalScale, tn.z * 2 - 1};
            Vec3f mapped = normalize(tangent * ts.x + bitangent * ts.y + n * std::max(ts.z, 1e-3f));
            if (dot(mapped, ng) > 0) n = mapped;
        }
    }
    if (back) ng = ng * -1.f, n = n * -1.f;
    // A shading normal facing away from the viewer would shade black: bend it back.
    Vec3f wo = dir * -1.f;
    if (dot(n, wo) <= 1e-3f) n = normalize(n + ng * (1e-3f - dot(n, wo) + 0.01f));
    sp.geometricNormal = ng;
    sp.shading = Frame(n);

    // Most materials have few textures: an absent one costs no call.
    auto texture = [&](const engine::TextureRef& ref, bool srgb) {
        return ref.present() ? sampleTexture(ref, p, t, w, srgb, footprint, worldArea) : Vec4f{1, 1, 1, 1};
    };
    Vec4f base = m.baseColorFactor;
    Vec4f bt = texture(m.baseColorTexture, true);
    Vec3f color{base.x * bt.x, base.y * bt.y, base.z * bt.z};
    if (!p.colors.empty()) {
        Vec4f c0 = p.colors[t[0]], c1 = p.colors[t[1]], c2 = p.colors[t[2]];
        color = mul(color, Vec3f{c0.x, c0.y, c0.z} * w[0] + Vec3f{c1.x, c1.y, c1.z} * w[1] + Vec3f{c2.x, c2.y, c2.z} * w[2]);
    }
    sp.material.baseColor = {std::clamp(color.x, 0.f, 1.f), std::clamp(color.y, 0.f, 1.f), std::clamp(color.z, 0.f, 1.f)};
    Vec4f mr = texture(m.metallicRoughnessTexture, false);
    float metallic = m.metallicFactor * mr.z, roughness = m.roughnessFactor * mr.y;
    metallic *= texture(m.metallicTexture, false).x;
    roughness *= texture(m.roughnessTexture, false).x;
    sp.material.metallic = std::clamp(metallic, 0.f, 1.f);
    sp.material.roughness = std::clamp(roughness, 0.f, 1.f);
    Vec4f e = texture(m.emissiveTexture, true);
    sp.emission = mul(m.emissiveFactor, Vec3f{e.x, e.y, e.z}) * m.emissiveStrength;
    if (m.occlusionTexture.present()) {
        const float r = texture(m.occlusionTexture, false).x;
        sp.occlusion = std::clamp(1 + m.occlusionStrength * (r - 1), 0.f, 1.f);
    }
    return sp;
}

}  // namespace vantage::render
