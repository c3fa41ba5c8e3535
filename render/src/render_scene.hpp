// The engine's scene on Embree for rendering: one scene per mesh (a geometry per primitive:
// triangles, or spheres for a point set), placed by instances; alpha-masked and blended
// materials through intersection filters; and what a hit looks like: its shading frame and
// material inputs from textures and factors.
#pragma once

#include "bsdf.hpp"
#include "render_math.hpp"

#include "vantage/engine/core/scene.hpp"
#include "vantage/render/render.hpp"

#include <embree3/rtcore.h>

#include <array>
#include <vector>

namespace vantage::render {

/// What a ray hit, ready to shade.
struct ShadingPoint {
    Vec3f position;
    Vec3f geometricNormal;  // unit, on the side the ray came from
    Frame shading{Vec3f{0, 0, 1}};
    Material material;
    Vec3f emission;
    // glTF's occlusion texture (1 + strength · (R − 1)): how much of the environment reaches
    // this point past detail the mesh does not model (baked from a finer one).
    float occlusion = 1;
};

/// A pinhole camera's map from world points to continuous pixel coordinates ((0, 0) is the
/// image's top-left corner), the inverse of the renderer's camera rays.
struct PixelProjection {
    Vec3f eye, forward, right, up;  // an orthonormal basis
    float tx = 1, ty = 1;           // tangents of the half fields of view
    int width = 1, height = 1;
    /// False for a point on or behind the eye's plane.
    bool project(Vec3f p, Vec2f& pixel) const;
};

class RenderScene {
  public:
    explicit RenderScene(const engine::Scene&, const SceneFacts& = {});
    ~RenderScene();
    RenderScene(const RenderScene&) = delete;
    RenderScene& operator=(const RenderScene&) = delete;

    /// Closest hit along org + t·dir, t in (0, tmax).
    bool intersect(Vec3f org, Vec3f dir, float tmax, RTCRayHit& hit) const;
    /// Closest hits of 16 rays from one origin (a camera's), t in (0, ∞): as one packet, where
    /// coherent rays share the traversal, or one by one where Embree traces 16-ray packets
    /// natively (AVX-512; see packets_). The same hits either way. Lanes with valid[i] == 0
    /// are ignored.
    void intersect16(Vec3f org, const Vec3f* dirs, const int* valid, RTCRayHit* hits) const;
    /// Overrides the CPU's choice of intersect16's path (tests compare the two).
    void setCameraPackets(bool on) { packets_ = on; }
    bool occluded(Vec3f org, Vec3f dir, float tmax) const;
    /// `footprint`: the width of the ray's cone at the hit (world units), for the texture level.
    ShadingPoint shade(const RTCRayHit&, Vec3f org, Vec3f dir, float footprint = 0) const;

    /// World-space vertices (every instance), for framing; at most about 250k, evenly strided.
    const std::vector<Vec3f>& framingPoints() const { return framingPoints_; }
    /// The largest sphere drawn at a framing point (a point set's), world units; 0 without point sets.
    float framingRadius() const { return framingRadius_; }
    bool empty() const { return top_ == nullptr; }
    /// Which cells (cell × cell pixels, row by row) of the image some triangle may cover: each
    /// triangle marks the cells of its corners' bounding rectangle, widened by a pixel. A camera
    /// ray through an unmarked cell meets nothing. Triangles wholly behind the eye mark nothing;
    /// every cell is marked when a triangle crosses the eye's plane, when the frame is wider
    /// than 160°, when the scene has point sets, or when large triangles would make the marking
    /// cost more than a few passes over the grid.
    std::vector<uint8_t> coveredCells(const PixelProjection&, int cell) const;

    struct InstanceData {
        engine::Mat4f toWorld;
        std::array<Vec3f, 3> normalRows;  // cofactor rows of the upper 3×3: normal transform
        float handedness = 1;             // −1 for a mirroring transform
        bool identity = false;            // toWorld is the identity: shading skips it
        int mesh = -1;
    };
    struct GeometryData {
        const RenderScene* scene;
        const engine::Primitive* primitive;
        const engine::Material* material;
        std::vector<Vec3f> smoothNormals;  // OBJ without normals: computed, as OBJ viewers do
        bool textured = false;             // shading samples a texture: it needs the triangle's corners
        float pointRadius = 0;             // a point set's sphere radius, in the primitive's units
        const std::vector<Vec3f>& normals() const { return primitive->normals.empty() ? smoothNormals : primitive->normals; }
    };

    /// Base colour alpha of a primitive's triangle at barycentric (u, v).
    float alphaAt(const GeometryData&, uint32_t triangle, float u, float v) const;

  private:
    static bool drawable(const engine::Primitive& p) { return !p.positions.empty() && (p.points || !p.triangles.empty()); }
    RTCGeometry geometry(const engine::Primitive&, const engine::Mat4f* toWorld, GeometryData&);
    RTCGeometry pointGeometry(const engine::Primitive&, const engine::Mat4f* toWorld, GeometryData&);
    ShadingPoint shadePoint(const RTCRayHit&, const GeometryData&, const InstanceData&, bool instanced, Vec3f org, Vec3f dir) const;
    RTCGeometry triangleGeometry(const engine::Primitive&, const engine::Mat4f* toWorld, GeometryData&);
    /// Trilinear between mip levels when `footprint` (world units) and `worldArea` (of the
    /// triangle) are given, bilinear on level 0 otherwise.
    Vec4f sampleTexture(const engine::TextureRef&, const engine::Primitive&, const std::array<uint32_t, 3>&,
                        const std::array<float, 3>& w, bool srgb, float footprint = 0, float worldArea = 0) const;
    Vec4f bilinear(const engine::Image&, const engine::Sampler&, Vec2f uv, bool srgb) const;
    Vec2f texcoord(const engine::Primitive&, int set, const std::array<uint32_t, 3>&, const std::array<float, 3>& w) const;

    const engine::Scene& scene_;
    RTCDevice device_ = nullptr;
    RTCScene top_ = nullptr;
    // Camera rays as 16-ray packets, unless Embree traces those natively (its AVX-512 kernels):
    // on a 2-core Xeon (Skylake-SP) bunny frames (256², 16 spp, path length 8) took 553-695 ms
    // with native packets against 521-544 ms with single rays (4 alternating rounds). With
    // Embree restricted to AVX2, where a 16-ray packet is not native, the packets were 0-8 %
    // faster than single rays, as they were on the AMD EPYC they were first measured on.
    bool packets_ = true;
    std::vector<RTCScene> meshScenes_;
    std::vector<InstanceData> instances_;
    // What each geometry of the top scene is: an instance of a shared mesh's scene
    // (primitive −1: the hit's geomID names it) or one primitive of a mesh placed once,
    // flattened into world space.
    struct TopGeometry {
        uint32_t instance;
        int primitive;
    };
    std::vector<TopGeometry> topGeometries_;
    std::vector<std::vector<GeometryData>> geometries_;  // per mesh, per primitive; addresses fixed once built
    std::vector<Vec3f> framingPoints_;
    bool hasPoints_ = false;
    float framingRadius_ = 0;
    // Per scene image: levels 1, 2, … halved by a 2 × 2 box (level 0 is the image itself).
    std::vector<std::vector<engine::Image>> mips_;
    std::array<float, 256> srgbToLinear_{};
    engine::Material defaultMaterial_;
};

}  // namespace vantage::render
