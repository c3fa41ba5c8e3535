// prepare and the mesh tools: known answers.
#include "vantage/engine/core/error.hpp"
#include "vantage/engine/mesh/mesh.hpp"
#include "vantage/engine/mesh/prepare.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace vantage::engine;

namespace {

/// A unit cube as 6 faces of 4 unshared vertices each (24 vertices), like glTF's Box.
Scene splitCube() {
    Scene s;
    Mesh mesh;
    Primitive p;
    for (int axis = 0; axis < 3; ++axis)
        for (int side = 0; side < 2; ++side) {
            uint32_t base = uint32_t(p.positions.size());
            for (int k = 0; k < 4; ++k) {
                float u = (k == 1 || k == 2) ? 1.f : 0.f, v = k >= 2 ? 1.f : 0.f;
                Vec3f q;
                q[axis] = float(side);
                q[(axis + 1) % 3] = u;
                q[(axis + 2) % 3] = v;
                p.positions.push_back(q - Vec3f{0.5f, 0.5f, 0.5f});
            }
            if (side) p.triangles.push_back({base, base + 1, base + 2}), p.triangles.push_back({base, base + 2, base + 3});
            else p.triangles.push_back({base, base + 2, base + 1}), p.triangles.push_back({base, base + 3, base + 2});
        }
    p.material = 0;
    mesh.primitives.push_back(p);
    s.meshes.push_back(mesh);
    s.materials.emplace_back();
    s.instances.push_back({0, Mat4f::identity(), false});
    return s;
}

}  // namespace

TEST(Prepare, WeldsASplitCubeToEightVerticesAndOneComponent) {
    Surface s = prepare(splitCube());
    EXPECT_EQ(s.inputVertices, 24u);
    EXPECT_EQ(s.mesh.positions.size(), 8u);
    EXPECT_EQ(s.mesh.triangles.size(), 12u);
    EXPECT_EQ(s.components.count, 1u);
    // Area-weighted normals of a cube's corner point outwards into the corner's octant (not
    // exactly along the diagonal: a corner touches one or two triangles of each face).
    for (size_t v = 0; v < 8; ++v) {
        Vec3f p = s.mesh.positions[v], n = s.normals[v];
        EXPECT_GT(dot(n, normalizedOr(p, {})), 0.9);
        for (int k = 0; k < 3; ++k) EXPECT_GT(n[k] * p[k], 0.f);
        EXPECT_NEAR(length(n), 1.f, 1e-6);
    }
    EXPECT_NEAR(s.boundingSphere.radius, std::sqrt(3.f) / 2, 1e-5);
    EXPECT_NEAR(length(s.boundingSphere.center), 0, 1e-5);
    EXPECT_EQ(s.bounds.min, (Vec3f{-0.5f, -0.5f, -0.5f}));
}

TEST(Prepare, InstancesAreExpandedAndSeparateComponents) {
    Scene scene = splitCube();
    Mat4f shifted = composeTrs({3, 0, 0}, {0, 0, 0, 1}, {1, 1, 1});
    scene.instances.push_back({0, shifted, false});
    Surface s = prepare(scene);
    EXPECT_EQ(s.mesh.positions.size(), 16u);
    EXPECT_EQ(s.components.count, 2u);
    // The two cubes span x ∈ [-0.5, 3.5]: the smallest sphere touches both far corners.
    EXPECT_NEAR(s.boundingSphere.center.x, 1.5, 1e-5);
    EXPECT_NEAR(s.boundingSphere.radius, std::sqrt(4.f * 4.f + 1.f + 1.f) / 2, 1e-4);
}

TEST(Prepare, WeldingIsRelativeToTheModelSize) {
    for (float scale : {1e-3f, 1.f, 1e4f}) {
        Scene scene = splitCube();
        for (auto& p : scene.meshes[0].primitives[0].positions) p = p * scale;
        scene.meshes[0].primitives[0].positions[0].x += 1e-8f * scale;  // below the tolerance
        EXPECT_EQ(prepare(scene).mesh.positions.size(), 8u) << scale;
    }
}

TEST(Prepare, NoTrianglesIsUnprocessable) {
    Scene scene;
    EXPECT_THROW(prepare(scene), Error);
}

TEST(BoundingSphere, PointsOnASphereGiveThatSphere) {
    std::mt19937 rng(7);
    std::normal_distribution<float> g;
    std::vector<Vec3f> pts;
    for (int i = 0; i < 20000; ++i) pts.push_back(Vec3f{2, -1, 5} + 3.f * normalizedOr({g(rng), g(rng), g(rng)}, {1, 0, 0}));
    Sphere s = minimalBoundingSphere(pts);
    EXPECT_NEAR(s.radius, 3.f, 1e-3);
    EXPECT_NEAR(length(s.center - Vec3f{2, -1, 5}), 0, 2e-3);
    for (const auto& p : pts) EXPECT_LE(length(p - s.center), s.radius);
}

TEST(BoundingSphere, DegenerateSetsAreHandled) {
    EXPECT_EQ(minimalBoundingSphere({}).radius, 0.f);
    Sphere one = minimalBoundingSphere({{1, 2, 3}});
    EXPECT_EQ(one.center, (Vec3f{1, 2, 3}));
    Sphere line = minimalBoundingSphere({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {4, 0, 0}});
    EXPECT_NEAR(line.radius, 2, 1e-6);
    EXPECT_NEAR(line.center.x, 2, 1e-6);
    Sphere plane = minimalBoundingSphere({{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0.5f, 0.5f, 0}});
    EXPECT_NEAR(plane.radius, 1, 1e-6);
}

TEST(Components, CountsDisjointPieces) {
    TriangleMesh m;
    m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {5, 0, 0}, {6, 0, 0}, {5, 1, 0}, {6, 1, 0}};
    m.triangles = {{0, 1, 2}, {3, 4, 5}, {4, 6, 5}};
    Components c = connectedComponents(m);
    EXPECT_EQ(c.count, 2u);
    EXPECT_EQ(c.label[0], 0u);
    EXPECT_EQ(c.label[6], 1u);
}

TEST(Prepare, TheIdentityGivesTheBitsItsProductWould) {
    // prepare copies positions under an identity instead of multiplying; the product turns −0
    // into +0, and so must the copy (welded vertices with the same bits as before).
    Scene s = splitCube();
    for (auto& p : s.meshes[0].primitives[0].positions)
        for (int k = 0; k < 3; ++k)
            if (p[k] < 0) p[k] = -0.f;  // the cube's −0.5 corners become −0
    const Surface a = prepare(s);
    ASSERT_EQ(a.mesh.positions.size(), 8u);
    for (const auto& p : a.mesh.positions)
        for (int k = 0; k < 3; ++k) EXPECT_FALSE(std::signbit(p[k])) << "a −0 survived the identity";
}
