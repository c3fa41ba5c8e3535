// Point clouds: the spacing estimate on grids of known spacing, faceless PLY/OBJ/OFF files as
// point sets (with their colours), prepare's point surface and its refusals, unused vertices of
// a mesh, and the camera prior's views.
#include "vantage/engine/core/error.hpp"
#include "vantage/engine/load/load.hpp"
#include "vantage/engine/mesh/point_spacing.hpp"
#include "vantage/engine/mesh/prepare.hpp"
#include "vantage/engine/views/views.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

using namespace vantage::engine;

namespace {

Scene loadText(const std::string& name, const std::string& text) {
    MemoryFileSet files;
    files.add(name, std::vector<uint8_t>(text.begin(), text.end()));
    return loadScene(files, name);
}

/// A square grid of n × n points `h` apart in a plane tilted out of every axis.
std::vector<Vec3f> tiltedGrid(int n, float h) {
    const Vec3f u = normalizedOr(Vec3f{1, 0.3f, -0.2f}, {}), v = normalizedOr(cross(u, Vec3f{0.1f, 1, 0.4f}), {});
    std::vector<Vec3f> points;
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) points.push_back(Vec3f{5, -2, 1} + u * (h * float(i)) + v * (h * float(j)));
    return points;
}

std::string plyPoints(const std::vector<Vec3f>& points, bool colors) {
    std::string s = "ply\nformat ascii 1.0\nelement vertex " + std::to_string(points.size()) +
                    "\nproperty float x\nproperty float y\nproperty float z\n";
    if (colors) s += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
    s += "element face 0\nproperty list uchar int vertex_indices\nend_header\n";
    for (size_t i = 0; i < points.size(); ++i) {
        char line[128];
        std::snprintf(line, sizeof line, "%.6f %.6f %.6f", points[i].x, points[i].y, points[i].z);
        s += line;
        if (colors) s += i % 2 ? " 0 0 255" : " 255 0 0";
        s += "\n";
    }
    return s;
}

}  // namespace

TEST(PointSpacing, ASquareGridGivesItsSpacing) {
    // Small (every pair) and large (the cell grid) clouds alike.
    for (int n : {12, 40, 300}) {
        SCOPED_TRACE(n);
        EXPECT_NEAR(pointSpacing(tiltedGrid(n, 0.25f)), 0.25f, 1e-4f);
    }
    // A cubic grid: 6 neighbours at the spacing.
    std::vector<Vec3f> cube;
    for (int i = 0; i < 30; ++i)
        for (int j = 0; j < 30; ++j)
            for (int k = 0; k < 30; ++k) cube.push_back({0.1f * float(i), 0.1f * float(j), 0.1f * float(k)});
    EXPECT_NEAR(pointSpacing(cube), 0.1f, 1e-5f);
}

TEST(PointSpacing, DuplicatesCountOnceAndDegenerateCloudsHaveNone) {
    std::vector<Vec3f> grid = tiltedGrid(100, 0.5f), twice = grid;
    twice.insert(twice.end(), grid.begin(), grid.end());
    EXPECT_NEAR(pointSpacing(twice), 0.5f, 1e-4f);
    EXPECT_EQ(pointSpacing({}), 0.f);
    EXPECT_EQ(pointSpacing({{1, 2, 3}}), 0.f);
    EXPECT_EQ(pointSpacing(std::vector<Vec3f>(5000, Vec3f{1, 2, 3})), 0.f);
    // Two distinct points: their distance; a NaN among them is left out.
    EXPECT_NEAR(pointSpacing({{0, 0, 0}, {3, 4, 0}, {NAN, 0, 0}, {0, 0, 0}}), 5.f, 1e-5f);
}

TEST(PointSpacing, IsTheSameForAnyOrderAndScales) {
    std::vector<Vec3f> grid = tiltedGrid(200, 1.f), reversed(grid.rbegin(), grid.rend()), scaled;
    for (Vec3f p : grid) scaled.push_back(p * 1e-3f);
    EXPECT_NEAR(pointSpacing(reversed), 1.f, 1e-4f);
    EXPECT_NEAR(pointSpacing(scaled), 1e-3f, 1e-7f);
    EXPECT_EQ(pointSpacing(grid), pointSpacing(grid));
}

TEST(PointClouds, FacelessPlyObjAndOffAreColouredPointSets) {
    Scene ply = loadText("m.ply", plyPoints({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, true));
    ASSERT_EQ(ply.meshes.size(), 1u);
    const Primitive& p = ply.meshes[0].primitives.at(0);
    EXPECT_TRUE(p.points);
    EXPECT_TRUE(p.triangles.empty());
    EXPECT_EQ(p.positions.size(), 3u);
    ASSERT_EQ(p.colors.size(), 3u);
    EXPECT_FLOAT_EQ(p.colors[0].x, 1.f);
    EXPECT_FLOAT_EQ(p.colors[1].z, 1.f);
    EXPECT_EQ(ply.worldPointCount(), 3u);
    EXPECT_TRUE(ply.warnings.empty());

    Scene obj = loadText("m.obj", "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nv 0 0 1 1 1 1\n");
    EXPECT_EQ(obj.worldPointCount(), 4u);
    EXPECT_EQ(obj.storedTriangleCount(), 0u);
    ASSERT_EQ(obj.meshes.at(0).primitives.at(0).colors.size(), 4u);
    EXPECT_FLOAT_EQ(obj.meshes[0].primitives[0].colors[1].y, 1.f);

    Scene off = loadText("m.off", "OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n");
    EXPECT_EQ(off.worldPointCount(), 3u);
}

TEST(PointClouds, PrepareGivesTheDistinctPointsAndRefusesOnePlace) {
    Surface s = prepare(loadText("m.ply", plyPoints({{0, 0, 0}, {2, 0, 0}, {0, 2, 0}, {2, 0, 0}}, false)));
    EXPECT_TRUE(s.isPointCloud());
    EXPECT_EQ(s.mesh.positions.size(), 3u);
    EXPECT_EQ(s.inputVertices, 4u);
    EXPECT_EQ(s.components.count, 0u);
    EXPECT_FLOAT_EQ(s.bounds.max.x, 2.f);
    EXPECT_NEAR(s.boundingSphere.radius, std::sqrt(2.f), 1e-5f);
    for (const std::string& text : {plyPoints({{1, 1, 1}}, false), plyPoints({{1, 1, 1}, {1, 1, 1}, {1, 1, 1}}, false),
                                    std::string("v 3 3 3\n")}) {
        try {
            prepare(loadText(text[0] == 'v' ? "m.obj" : "m.ply", text));
            ADD_FAILURE() << "a point cloud at one place was prepared";
        } catch (const Error& e) {
            EXPECT_EQ(e.code(), ErrorCode::Unprocessable);
            EXPECT_NE(std::string(e.what()).find("same place"), std::string::npos) << e.what();
        }
    }
    // Not finite: the loader says which vertex.
    for (const auto& [name, text] : std::vector<std::pair<std::string, std::string>>{
             {"m.ply", plyPoints({{0, 0, 0}, {NAN, 0, 0}}, false)}, {"m.obj", "v 0 0 0\nv 1e999 0 0\n"}}) {  // tinyobjloader reads "nan" as 0, 1e999 as infinity
        try {
            loadText(name, text);
            ADD_FAILURE() << name << ": a NaN point was loaded";
        } catch (const Error& e) {
            EXPECT_EQ(e.code(), ErrorCode::InvalidInput) << e.what();
        }
    }
}

namespace {

Scene pointScene(std::vector<Vec3f> points, const Mat4f& place = Mat4f::identity()) {
    Scene scene;
    Primitive p;
    p.points = true;
    p.positions = std::move(points);
    scene.meshes.push_back({"points", {std::move(p)}});
    scene.instances.push_back({0, place, false});
    return scene;
}

/// The tolerance pointSpacing welds at: 1e-6 of the finite points' box diagonal, in double.
float spacingTolerance(const std::vector<Vec3f>& points) {
    Bounds3f box;
    for (const Vec3f& q : points)
        if (isFinite(q)) box.add(q);
    const Vec3f d = box.diagonal();
    return float(1e-6 * std::sqrt(double(d.x) * d.x + double(d.y) * d.y + double(d.z) * d.z));
}

}  // namespace

TEST(PointClouds, PrepareMeasuresTheSpacingTheRendererMeasuredBefore) {
    // The renderer sized its spheres by pointSpacing of the primitive's positions; prepare now
    // measures it once, from its own welded points, and must give the same value: exactly
    // for a cloud placed by the identity (every PLY, OFF and OBJ), with duplicates, −0 and
    // both code paths (every pair, the cell grid).
    std::vector<Vec3f> dense = tiltedGrid(120, 0.25f);
    for (size_t i = 0; i < dense.size(); i += 7) dense.push_back(dense[i]);
    for (auto& q : dense)
        if (std::fabs(q.z) < 0.3f) q.z = -0.f;
    for (const auto& points : {tiltedGrid(30, 0.5f), tiltedGrid(300, 0.25f), dense}) {
        SCOPED_TRACE(points.size());
        const Surface s = prepare(pointScene(points));
        EXPECT_EQ(s.pointSpacing, pointSpacing(points));
        EXPECT_GT(s.pointSpacing, 0.f);
    }
    EXPECT_NEAR(prepare(pointScene(tiltedGrid(300, 0.25f))).pointSpacing, 0.25f, 1e-4f);
    // Scaled by its instance (normalizeScale does this to a cloud at 1e-6 units): in world
    // units, as pointSpacing of the world points; the renderer divides by the scale again.
    Mat4f tiny = Mat4f::identity();
    for (int k = 0; k < 3; ++k) tiny(k, k) = 1e-3f;
    const Surface scaled = prepare(pointScene(tiltedGrid(300, 0.25f), tiny));
    std::vector<Vec3f> world;
    for (const Vec3f& q : tiltedGrid(300, 0.25f)) world.push_back(transformPoint(tiny, q));
    EXPECT_EQ(scaled.pointSpacing, pointSpacing(world));
    EXPECT_NEAR(scaled.pointSpacing, 1e-3f * pointSpacing(tiltedGrid(300, 0.25f)), 1e-9f);
    // Another weld tolerance: the spacing welds at its own, as before.
    PrepareOptions coarse;
    coarse.weldTolerance = 1e-3f;
    EXPECT_EQ(prepare(pointScene(dense), coarse).pointSpacing, pointSpacing(dense));
    // And pointSpacing given welded points at another tolerance, or with a point not finite,
    // welds them itself.
    std::vector<Vec3f> welded;
    weldPositions(dense, 0.3f, welded);
    EXPECT_EQ(pointSpacing(dense, welded, 0.3f), pointSpacing(dense));
    std::vector<Vec3f> withNan = dense;
    withNan.push_back({NAN, 0, 0});
    weldPositions(withNan, spacingTolerance(dense), welded);
    EXPECT_EQ(pointSpacing(withNan, welded, spacingTolerance(dense)), pointSpacing(dense));
    // A mesh has none.
    EXPECT_EQ(prepare(loadText("m.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")).pointSpacing, 0.f);
}

TEST(PointClouds, AMeshDropsTheVerticesNoFaceUsesWithAWarning) {
    Scene obj = loadText("m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 7 7 7\nv 8 8 8\nf 1 2 3\n");
    EXPECT_EQ(obj.storedVertexCount(), 3u);
    EXPECT_EQ(obj.worldPointCount(), 0u);
    ASSERT_EQ(obj.warnings.size(), 1u);
    EXPECT_NE(obj.warnings[0].find("2 vertices that no face uses were dropped"), std::string::npos) << obj.warnings[0];
    EXPECT_EQ(prepare(obj).mesh.positions.size(), 3u);
    EXPECT_TRUE(loadText("m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").warnings.empty());
}

TEST(PointClouds, TheCameraPriorGivesAThreeQuarterViewAndItsOpposite) {
    const Sphere bound{{1, 2, 3}, 2};
    ViewResult r = cameraPriorViews(bound);
    ASSERT_EQ(r.views.size(), 2u);
    EXPECT_NEAR(r.views[0].elevationDeg, 25.f, 1e-3f);
    EXPECT_NEAR(r.views[0].azimuthDeg, 45.f, 1e-3f);
    EXPECT_NEAR(r.views[1].elevationDeg, 25.f, 1e-3f);
    EXPECT_NEAR(r.views[1].azimuthDeg, -135.f, 1e-3f);
    EXPECT_NEAR(length(r.views[0].position - bound.center), 4.f, 1e-4f);  // distanceFactor × radius
    EXPECT_EQ(r.upEstimate.source, UpSource::Format);
    EXPECT_EQ(r.coveredInterest, 0.f);
    // One view asked for; a floor above the preferred height; a request's up.
    ViewOptions o;
    o.maxViews = 1;
    o.minElevationDeg = 40;
    applyUpPolicy(o, ModelFormat::Ply, Vec3f{0, 0, 1});
    r = cameraPriorViews(bound, o);
    ASSERT_EQ(r.views.size(), 1u);
    EXPECT_NEAR(r.views[0].elevationDeg, 40.f, 1e-3f);
    EXPECT_NEAR(dot(r.up, Vec3f{0, 0, 1}), 1.f, 1e-6f);
    EXPECT_EQ(r.upEstimate.source, UpSource::Request);
    EXPECT_NEAR(std::asin(dot(r.views[0].direction, Vec3f{0, 0, 1})) * 180 / 3.14159265f, 40.f, 1e-3f);
}
