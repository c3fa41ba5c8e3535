// Point clouds rendered as Embree spheres: points on a sphere cover the pixels where the sphere
// projects and leave the rest background; their colours survive; the image is deterministic;
// a cloud at one place is refused; the shared point clouds all render. Skips the shared part
// with a message when ../shared is absent.
#include "mesh_builders.hpp"

#include "vantage/engine/core/error.hpp"
#include "vantage/engine/load/load.hpp"
#include "vantage/engine/mesh/prepare.hpp"
#include "vantage/engine/views/views.hpp"
#include "vantage/render/render.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

using namespace vantage;
using engine::Vec3f;
namespace fs = std::filesystem;

namespace {

/// `n` points on the unit sphere about `centre` (Fibonacci), coloured red where x > centre.x
/// and blue elsewhere when `colors`.
engine::Scene spherePoints(int n, Vec3f centre, bool colors) {
    engine::Scene scene;
    scene.format = engine::ModelFormat::Ply;
    engine::Primitive p;
    p.points = true;
    for (Vec3f d : engine::fibonacciDirections(n, {0, 1, 0})) {
        p.positions.push_back(centre + d);
        if (colors) p.colors.push_back(d.x > 0 ? engine::Vec4f{1, 0, 0, 1} : engine::Vec4f{0, 0, 1, 1});
    }
    p.material = 0;
    engine::Material m;
    m.metallicFactor = 0, m.roughnessFactor = 0.6f;
    scene.materials.push_back(m);
    scene.meshes.push_back({"points", {std::move(p)}});
    scene.instances.push_back({0, engine::Mat4f::identity(), false});
    return scene;
}

render::RenderOptions uniformSky(int size) {
    render::RenderOptions o;
    o.width = o.height = size;
    o.samplesPerPixel = 4;
    o.lighting = render::Lighting::Uniform;
    o.uniformRadiance = {1, 1, 1};
    return o;
}

/// Whether the camera ray through pixel (x, y)'s centre meets the sphere (centre, radius): the
/// renderer's pinhole (PixelProjection's inverse).
bool rayMeetsSphere(const render::CameraView& cam, int w, int h, int x, int y, Vec3f centre, float radius) {
    const Vec3f forward = engine::normalizedOr(cam.target - cam.eye, {0, 0, -1});
    const Vec3f right = engine::normalizedOr(engine::cross(forward, cam.up), {1, 0, 0});
    const Vec3f up = engine::cross(right, forward);
    const float ty = std::tan(cam.verticalFovDeg * 3.14159265f / 360), tx = ty * float(w) / float(h);
    const float px = (2 * (float(x) + 0.5f) / float(w) - 1) * tx, py = (1 - 2 * (float(y) + 0.5f) / float(h)) * ty;
    const Vec3f d = engine::normalizedOr(forward + right * px + up * py, forward);
    const Vec3f oc = cam.eye - centre;
    const float b = engine::dot(oc, d), c = engine::dot(oc, oc) - radius * radius;
    return b * b - c >= 0 && -b > 0;
}

float alphaAt(const render::FloatImage& img, int x, int y) { return img.rgba[4 * (size_t(y) * size_t(img.width) + size_t(x)) + 3]; }

fs::path sharedModels() {
    if (const char* env = std::getenv("VANTAGE_SHARED_MODELS")) return env;
    return fs::path(VANTAGE_SOURCE_DIR) / ".." / "shared" / "models";
}

}  // namespace

TEST(RenderPoints, PointsOnASphereCoverWhereTheSphereProjects) {
    const Vec3f centre{0.5f, -1, 2};
    engine::Scene scene = spherePoints(6000, centre, false);
    render::Renderer r(scene);
    render::RenderOptions o = uniformSky(64);
    render::RenderResult result = r.render(r.frame({0.2f, 0.3f, 1}, o), o);
    // Well inside the silhouette (a sphere of 0.97, past the points' gaps at the rim) every pixel
    // is covered; well outside (1.08: beyond the spheres drawn at the points) none is.
    size_t inside = 0, insideCovered = 0, outside = 0, outsideCovered = 0;
    for (int y = 0; y < o.height; ++y)
        for (int x = 0; x < o.width; ++x) {
            const float a = alphaAt(result.image, x, y);
            if (rayMeetsSphere(result.camera, o.width, o.height, x, y, centre, 0.97f)) ++inside, insideCovered += a > 0.5f;
            if (!rayMeetsSphere(result.camera, o.width, o.height, x, y, centre, 1.08f)) ++outside, outsideCovered += a > 0.01f;
        }
    EXPECT_GT(inside, 1000u);
    EXPECT_GT(outside, 500u);
    EXPECT_EQ(insideCovered, inside);
    EXPECT_EQ(outsideCovered, 0u);
    // Lit like a surface: the covered pixels are neither black nor blown out.
    double sum = 0;
    for (size_t i = 0; i < size_t(o.width) * size_t(o.height); ++i)
        if (result.image.rgba[4 * i + 3] > 0.99f) sum += result.image.rgba[4 * i];
    EXPECT_GT(sum / double(inside), 0.2);
    EXPECT_LT(sum / double(inside), 1.2);
}

TEST(RenderPoints, ACloudSampledFromASurfaceCoversWhatTheSurfaceDoes) {
    // The vertices of a bumpy sphere (2,562, about one edge apart) as a point cloud, against the
    // mesh itself, from the same camera: the covered pixels agree but for the rim.
    const engine::TriangleMesh mesh =
        vantage::test::displacedSphere(4, [](Vec3f p) { return 1 + 0.25f * vantage::test::bump(p, {0, 1, 0}, 1, 0.5f); });
    engine::Scene surface;
    engine::Primitive tri;
    tri.positions = mesh.positions, tri.triangles = mesh.triangles;
    surface.meshes.push_back({"mesh", {tri}});
    surface.instances.push_back({0, engine::Mat4f::identity(), false});
    engine::Scene cloud = surface;
    cloud.meshes[0].primitives[0].triangles.clear();
    cloud.meshes[0].primitives[0].points = true;
    render::RenderOptions o = uniformSky(64);
    render::Renderer meshRenderer(surface), cloudRenderer(cloud);
    const render::CameraView cam = meshRenderer.frame({0.3f, 0.5f, 1}, o);
    const render::FloatImage a = meshRenderer.render(cam, o).image, b = cloudRenderer.render(cam, o).image;
    size_t both = 0, either = 0, meshCovered = 0, cloudCovered = 0;
    for (int y = 0; y < o.height; ++y)
        for (int x = 0; x < o.width; ++x) {
            const bool m = alphaAt(a, x, y) > 0.5f, c = alphaAt(b, x, y) > 0.5f;
            both += m && c, either += m || c, meshCovered += m, cloudCovered += c;
        }
    // The disagreement is a band about a pixel wide at the silhouette: the spheres reach 0.75
    // spacing past it (when written: 2276 pixels covered by the mesh, 2534 by the cloud and
    // 2276 by both, 11 % more), and the cloud leaves no hole inside it.
    EXPECT_GT(meshCovered, 1000u);
    EXPECT_GE(cloudCovered, meshCovered) << cloudCovered << " against " << meshCovered;
    EXPECT_LT(double(cloudCovered) / double(meshCovered), 1.2) << cloudCovered << " against " << meshCovered;
    EXPECT_GT(double(both) / double(either), 0.85) << both << " of " << either << " pixels covered by both";
}

TEST(RenderPoints, ColoursOfThePointsReachTheImage) {
    engine::Scene scene = spherePoints(4000, {0, 0, 0}, true);
    render::Renderer r(scene);
    render::RenderOptions o = uniformSky(48);
    render::RenderResult result = r.render(r.frame({0, 0, 1}, o), o);  // +X is the image's right
    double left[3] = {0, 0, 0}, right[3] = {0, 0, 0};
    for (int y = 0; y < o.height; ++y)
        for (int x = 0; x < o.width; ++x) {
            const float* px = &result.image.rgba[4 * (size_t(y) * size_t(o.width) + size_t(x))];
            if (px[3] < 0.99f || std::abs(2 * x + 1 - o.width) < 8) continue;  // the seam between the halves
            double* side = 2 * x + 1 < o.width ? left : right;
            for (int c = 0; c < 3; ++c) side[c] += px[c];
        }
    EXPECT_GT(right[0], 4 * right[2]);
    EXPECT_GT(right[0], 4 * right[1]);
    EXPECT_GT(left[2], 4 * left[0]);
    EXPECT_GT(left[2], 4 * left[1]);
}

TEST(RenderPoints, TheSameCloudRendersTheSameBytes) {
    engine::Scene scene = spherePoints(3000, {0, 0, 0}, true);
    render::RenderOptions o = uniformSky(32);
    render::Renderer a(scene), b(scene);
    EXPECT_EQ(a.render(a.frame({1, 1, 1}, o), o).image.rgba, b.render(b.frame({1, 1, 1}, o), o).image.rgba);
}

TEST(RenderPoints, TheSpacingPrepareCarriesGivesTheRadiusMeasuredBefore) {
    // The pipeline hands the renderer prepare's spacing instead of having it measured again:
    // the same radius, so the same bytes as the renderer measuring it itself.
    engine::Scene scene = spherePoints(3000, {0.5f, -1, 2}, true);
    const engine::Surface surface = engine::prepare(scene);
    ASSERT_GT(surface.pointSpacing, 0.f);
    render::RenderOptions o = uniformSky(32);
    auto image = [&](const engine::Scene& sc, const render::SceneFacts& facts) {
        render::Renderer r(sc, facts);
        return r.render(r.frame({0.2f, 0.3f, 1}, o), o).image.rgba;
    };
    const auto measured = image(scene, {});
    EXPECT_TRUE(image(scene, {surface.pointSpacing}) == measured);
    // The facts are used: twice the spacing draws larger spheres.
    EXPECT_FALSE(image(scene, {2 * surface.pointSpacing}) == measured);
    // Two point sets: each one's own spacing is measured, whatever the facts say.
    engine::Scene two = scene;
    two.meshes[0].primitives.push_back(two.meshes[0].primitives[0]);
    for (auto& q : two.meshes[0].primitives[1].positions) q = q + Vec3f{3, 0, 0};
    EXPECT_TRUE(image(two, {10 * surface.pointSpacing}) == image(two, {}));
}

TEST(RenderPoints, ACloudAtOnePlaceIsRefusedNotDrawn) {
    engine::Scene scene = spherePoints(1, {0, 0, 0}, false);
    try {
        render::Renderer r(scene);
        ADD_FAILURE() << "one point was rendered";
    } catch (const engine::Error& e) {
        EXPECT_EQ(e.code(), engine::ErrorCode::Unprocessable);
    }
    // Two points: both spheres are framed whole (nothing touches the border).
    scene.meshes[0].primitives[0].positions = {{0, 0, 0}, {1, 0, 0}};
    render::Renderer r(scene);
    render::RenderOptions o = uniformSky(32);
    render::RenderResult result = r.render(r.frame({0, 0, 1}, o), o);
    float border = 0, covered = 0;
    for (int y = 0; y < o.height; ++y)
        for (int x = 0; x < o.width; ++x) {
            const float a = alphaAt(result.image, x, y);
            covered += a;
            if (x == 0 || y == 0 || x == o.width - 1 || y == o.height - 1) border += a;
        }
    EXPECT_EQ(border, 0.f);
    EXPECT_GT(covered, 0.2f * float(o.width * o.height));
}

TEST(RenderPoints, EverySharedPointCloudRendersFramed) {
    const std::vector<std::string> clouds = {
        "assimp-test-models/misc-obj/point_cloud.obj", "trimesh-models/points_ascii.ply",
        "trimesh-models/points_ascii_with_lists.ply",  "trimesh-models/points_bin.ply",
        "trimesh-models/points_emptyascii.ply",        "trimesh-models/points_emptyface.ply",
        "trimesh-models/emptyIO/ply_points_ascii.ply", "trimesh-models/emptyIO/ply_points_bin.ply"};
    if (!fs::exists(sharedModels() / clouds[0])) GTEST_SKIP() << sharedModels() << " is absent: shared point clouds skipped";
    for (const auto& name : clouds) {
        SCOPED_TRACE(name);
        std::ifstream in(sharedModels() / name, std::ios::binary);
        engine::MemoryFileSet files;
        files.add(fs::path(name).filename().string(), std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), {}));
        engine::Scene scene = engine::loadScene(files, fs::path(name).filename().string());
        ASSERT_GT(scene.worldPointCount(), 0u);
        engine::normalizeScale(scene);
        engine::Surface s = engine::prepare(scene);
        EXPECT_TRUE(s.isPointCloud());
        EXPECT_TRUE(std::isfinite(s.boundingSphere.radius) && s.boundingSphere.radius > 0);
        engine::ViewResult views = engine::cameraPriorViews(s.boundingSphere);
        ASSERT_FALSE(views.views.empty());
        render::Renderer r(scene);
        render::RenderOptions o = uniformSky(32);
        {  // the spacing prepare carries gives the radius the renderer measures (the same bytes)
            render::Renderer carried(scene, {s.pointSpacing});
            const render::CameraView cam = r.frame(views.views[0].direction, o);
            EXPECT_TRUE(carried.render(cam, o).image.rgba == r.render(cam, o).image.rgba);
        }
        for (const auto& v : views.views) {
            render::RenderResult result = r.render(r.frame(v.direction, o), o);
            float covered = 0, border = 0;
            bool finite = true;
            for (int y = 0; y < o.height; ++y)
                for (int x = 0; x < o.width; ++x) {
                    const float a = alphaAt(result.image, x, y);
                    covered += a;
                    if (x == 0 || y == 0 || x == o.width - 1 || y == o.height - 1) border += a;
                    for (int c = 0; c < 4; ++c) finite &= std::isfinite(result.image.rgba[4 * (size_t(y) * 32 + size_t(x)) + size_t(c)]);
                }
            EXPECT_TRUE(finite);
            EXPECT_GT(covered, 4.f) << "something is drawn";
            EXPECT_LT(border, 1.f) << "and framed inside the image";
        }
    }
}
