// Every model of ../shared/models loads as its MANIFEST.md says (or fails as stated here), and
// prepare gives a sane surface. Skips with a message when ../shared is absent.
#include "vantage/engine/core/error.hpp"
#include "vantage/engine/load/load.hpp"
#include "vantage/engine/mesh/prepare.hpp"
#include "vantage/engine/roi/roi.hpp"
#include "vantage/engine/views/views.hpp"

#include "upright_trials.hpp"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

using namespace vantage::engine;
namespace fs = std::filesystem;

namespace {

fs::path modelsDir() {
    if (const char* env = std::getenv("VANTAGE_SHARED_MODELS")) return env;
    return fs::path(VANTAGE_SOURCE_DIR) / ".." / "shared" / "models";
}

struct ManifestRow {
    std::string path;
    size_t vertices = 0, faces = 0, comps = 0;
    size_t objTriangles = 0;  // Σ count × (arity − 2), from the arity histogram
    bool obj = false;
};

std::vector<ManifestRow> readManifest(const fs::path& file) {
    std::vector<ManifestRow> rows;
    std::ifstream in(file);
    std::regex row(R"(^\| `([^`]+)` \| (\d+) \| (\d+) \| (.*)\|\s*$)");
    std::regex comps(R"(comps=(\d+))"), arity(R"('(\d+)': (\d+))");
    for (std::string line; std::getline(in, line);) {
        std::smatch m;
        if (!std::regex_match(line, m, row)) continue;
        ManifestRow r;
        r.path = m[1];
        r.vertices = std::stoul(m[2]);
        r.faces = std::stoul(m[3]);
        std::string props = m[4];
        std::smatch c;
        if (std::regex_search(props, c, comps)) r.comps = std::stoul(c[1]);
        r.obj = props.rfind("obj;", 0) == 0;
        for (auto it = std::sregex_iterator(props.begin(), props.end(), arity); it != std::sregex_iterator(); ++it)
            r.objTriangles += std::stoul((*it)[2]) * (std::stoul((*it)[1]) - 2);
        rows.push_back(r);
    }
    return rows;
}

/// The model's folder as its file set, read into memory as an upload would be.
MemoryFileSet folderAsUpload(const fs::path& dir) {
    MemoryFileSet files;
    for (const auto& e : fs::directory_iterator(dir)) {
        if (!e.is_regular_file() || e.file_size() > (64u << 20)) continue;
        std::ifstream in(e.path(), std::ios::binary);
        std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), {});
        files.add(e.path().filename().string(), std::move(bytes));
    }
    return files;
}

Scene loadShared(const std::string& relative) {
    fs::path p = modelsDir() / relative;
    MemoryFileSet files = folderAsUpload(p.parent_path());
    return loadScene(files, p.filename().string());
}

/// The manifest's component count: per stored primitive, positions welded when exactly equal.
size_t manifestStyleComponents(const Scene& s) {
    size_t total = 0;
    for (const auto& mesh : s.meshes)
        for (const auto& prim : mesh.primitives) {
            TriangleMesh m;
            auto of = weldPositions(prim.positions, 0, m.positions);
            std::vector<char> used(m.positions.size(), 0);
            for (auto t : prim.triangles) {
                m.triangles.push_back({of[t[0]], of[t[1]], of[t[2]]});
                for (uint32_t v : m.triangles.back()) used[v] = 1;
            }
            Components c = connectedComponents(m);
            std::vector<char> seen(c.count, 0);
            for (size_t v = 0; v < used.size(); ++v)
                if (used[v] && !seen[c.label[v]]) seen[c.label[v]] = 1, ++total;
        }
    return total;
}

// Where this loader is right to differ from the manifest, and why.
const std::map<std::string, size_t> kObjWeldedComponents = {
    // The manifest counts OBJ components by face-index connectivity; welding equal positions
    // joins pieces that touch (the teapot's lid knob, one spider part).
    {"common-3d-test-models/teapot.obj", 3},
    {"assimp-test-models/spider/spider.obj", 18},
};

class SharedModels : public ::testing::Test {
  protected:
    void SetUp() override {
        if (!fs::exists(modelsDir() / "MANIFEST.md"))
            GTEST_SKIP() << "../shared/models is absent (" << modelsDir() << "); shared-model tests skipped";
    }
};

}  // namespace

TEST_F(SharedModels, EveryManifestModelLoadsAsStated) {
    auto rows = readManifest(modelsDir() / "MANIFEST.md");
    ASSERT_GE(rows.size(), 30u);
    for (const auto& row : rows) {
        SCOPED_TRACE(row.path);
        Scene s;
        ASSERT_NO_THROW(s = loadShared(row.path));
        if (row.obj) {
            EXPECT_EQ(s.storedTriangleCount(), row.objTriangles);
            auto known = kObjWeldedComponents.find(row.path);
            EXPECT_EQ(manifestStyleComponents(s), known != kObjWeldedComponents.end() ? known->second : row.comps);
        } else {
            EXPECT_EQ(s.storedTriangleCount(), row.faces);
            EXPECT_EQ(manifestStyleComponents(s), row.comps);
            if (row.path.find("MeshPrimitiveModes") == std::string::npos) {
                EXPECT_EQ(s.storedVertexCount(), row.vertices);  // there, points and lines are skipped
            }
        }
        if (row.faces == 0) {
            // point_cloud.obj: a point cloud, each vertex a point; prepare keeps them, no surface.
            EXPECT_EQ(s.worldPointCount(), row.vertices);
            Surface points = prepare(s);
            EXPECT_TRUE(points.isPointCloud());
            EXPECT_EQ(points.mesh.positions.size(), row.vertices);
            continue;
        }
        Surface surf = prepare(s);
        EXPECT_GT(surf.mesh.triangles.size(), 0u);
        EXPECT_LE(surf.mesh.positions.size(), surf.inputVertices);
        EXPECT_GE(surf.components.count, 1u);
        EXPECT_EQ(surf.normals.size(), surf.mesh.positions.size());
        EXPECT_GT(surf.boundingSphere.radius, 0.f);
        float r = surf.boundingSphere.radius;
        for (const auto& p : surf.mesh.positions) ASSERT_LE(length(p - surf.boundingSphere.center), r);
        // The tight sphere is no larger than the box's circumscribed sphere.
        EXPECT_LE(r, length(surf.bounds.diagonal()) / 2 * 1.0001f);
        for (const auto& w : surf.weldedOf) ASSERT_TRUE(w == UINT32_MAX || w < surf.mesh.positions.size());
    }
}

TEST_F(SharedModels, TexturedModelsDecodeTheirTextures) {
    for (const char* path : {"gltf-sample-assets/BoxTextured/glTF-Binary/BoxTextured.glb",
                             "gltf-sample-assets/DamagedHelmet/glTF-Binary/DamagedHelmet.glb",
                             "gltf-sample-assets/Avocado/glTF/Avocado.gltf", "assimp-test-models/spider/spider.obj"}) {
        SCOPED_TRACE(path);
        Scene s = loadShared(path);
        ASSERT_FALSE(s.textures.empty());
        for (const auto& t : s.textures) {
            ASSERT_GE(t.image, 0);
            const Image& im = s.images[size_t(t.image)];
            EXPECT_GT(im.width, 0);
            EXPECT_EQ(im.pixels.size(), size_t(im.width) * size_t(im.height) * size_t(im.channels));
        }
    }
}

TEST_F(SharedModels, DuckInItsThreeFormsIsOneScene) {
    Scene glb = loadShared("gltf-sample-assets/Duck/glTF-Binary/Duck.glb");
    Scene embedded = loadShared("gltf-sample-assets/Duck/glTF-Embedded/Duck.gltf");
    Scene separate = loadShared("gltf-sample-assets/Duck/glTF/Duck.gltf");
    for (const Scene* s : {&embedded, &separate}) {
        ASSERT_EQ(s->meshes.size(), glb.meshes.size());
        EXPECT_EQ(s->storedTriangleCount(), glb.storedTriangleCount());
        const auto &a = s->meshes[0].primitives[0], &b = glb.meshes[0].primitives[0];
        ASSERT_EQ(a.positions.size(), b.positions.size());
        for (size_t i = 0; i < a.positions.size(); ++i) ASSERT_EQ(a.positions[i], b.positions[i]);
        EXPECT_EQ(a.triangles, b.triangles);
        ASSERT_EQ(s->instances.size(), glb.instances.size());
        EXPECT_EQ(s->instances[0].transform.m, glb.instances[0].transform.m);
        ASSERT_EQ(s->images.size(), 1u);
        EXPECT_EQ(s->images[0].pixels, glb.images[0].pixels);
        EXPECT_EQ(s->materials[0].baseColorTexture.texture, glb.materials[0].baseColorTexture.texture);
    }
}

TEST_F(SharedModels, LoadingIsDeterministic) {
    for (const char* path : {"assimp-test-models/2CylinderEngine/2CylinderEngine.glb", "libigl-tutorial-data/truck.obj"}) {
        Surface a = prepare(loadShared(path)), b = prepare(loadShared(path));
        ASSERT_EQ(a.mesh.positions.size(), b.mesh.positions.size());
        for (size_t i = 0; i < a.mesh.positions.size(); ++i) ASSERT_EQ(a.mesh.positions[i], b.mesh.positions[i]);
        EXPECT_EQ(a.mesh.triangles, b.mesh.triangles);
        EXPECT_EQ(a.boundingSphere.radius, b.boundingSphere.radius);
    }
}

TEST_F(SharedModels, NegativeScaleInstancesAreMarked) {
    Scene s = loadShared("gltf-sample-assets/NegativeScaleTest/glTF-Binary/NegativeScaleTest.glb");
    size_t flipped = 0;
    for (const auto& inst : s.instances) flipped += inst.flipsWinding;
    EXPECT_EQ(flipped, 4u);  // the manifest's neg-det instances
}

TEST_F(SharedModels, SkinnedFoxIsPosedByItsSkeleton) {
    Scene s = loadShared("gltf-sample-assets/Fox/glTF-Binary/Fox.glb");
    ASSERT_EQ(s.instances.size(), 1u);
    Surface surf = prepare(s);
    // Posed, the fox stands on the ground plane (y ≥ 0) and is longer (z) than it is wide (x).
    EXPECT_GT(surf.bounds.min.y, -1.f);
    Vec3f d = surf.bounds.diagonal();
    EXPECT_GT(d.z, d.x);
}

TEST_F(SharedModels, InterestAndViewsAreSaneAndDeterministicOnEveryModel) {
    // A small working size keeps the suite fast; the default size is measured in bench/.
    RoiOptions o;
    o.maxWorkingVertices = 600;
    for (const auto& row : readManifest(modelsDir() / "MANIFEST.md")) {
        if (row.faces == 0) continue;
        SCOPED_TRACE(row.path);
        Surface surf = prepare(loadShared(row.path));
        RoiResult r = computeRoi(surf, o);
        ASSERT_EQ(r.interest.size(), surf.mesh.positions.size());
        for (float v : r.interest) ASSERT_TRUE(std::isfinite(v) && v >= 0 && v <= 1) << v;
        for (uint32_t e : r.extremeVertices) ASSERT_LT(e, surf.mesh.positions.size());
        ViewResult views = selectViews(surf, r);
        ASSERT_GE(views.views.size(), 1u);
        ASSERT_LE(views.views.size(), 4u);
        for (const View& v : views.views) {
            ASSERT_TRUE(isFinite(v.direction) && isFinite(v.position));
            EXPECT_NEAR(length(v.direction), 1.f, 1e-4f);
            EXPECT_GE(v.elevationDeg, -10.01f);
            EXPECT_TRUE(v.interestGain > 0 && v.interestGain <= 1) << v.interestGain;
        }
        EXPECT_LE(views.coveredInterest, 1.0001f);
    }
    for (const char* path : {"libigl-tutorial-data/truck.obj", "common-3d-test-models/teapot.obj"}) {
        Surface surf = prepare(loadShared(path));
        RoiResult a = computeRoi(surf, o), b = computeRoi(surf, o);
        EXPECT_EQ(a.interest, b.interest) << path;
        ViewResult va = selectViews(surf, a), vb = selectViews(surf, b);
        ASSERT_EQ(va.views.size(), vb.views.size()) << path;
        for (size_t i = 0; i < va.views.size(); ++i) EXPECT_EQ(va.views[i].direction, vb.views[i].direction) << path;
    }
}

TEST_F(SharedModels, PaintedInterestAndViewsAreTheSameBitsAtOneThread) {
    // Duck at the default working size (2,108 vertices: anchored geodesics, the K-nearest fast
    // path) with its paint: distinctness, extremities and appearance run side by side, the
    // symmetry search beside the visibility; one thread must give the same bits as all.
    const Scene scene = loadShared("gltf-sample-assets/Duck/glTF-Binary/Duck.glb");
    const Surface surf = prepare(scene);
    const PaintSamples paint = samplePaint(scene);
    auto run = [&](RoiResult& roi, ViewResult& views) {
        roi = computeRoi(surf, paint);
        views = selectViews(surf, roi);
    };
    RoiResult many, one;
    ViewResult manyViews, oneViews;
    run(many, manyViews);
    {
        tbb::global_control single(tbb::global_control::max_allowed_parallelism, 1);
        run(one, oneViews);
    }
    ASSERT_FALSE(many.appearance.empty());
    EXPECT_EQ(many.interest, one.interest);
    EXPECT_EQ(many.distinctness, one.distinctness);
    EXPECT_EQ(many.appearance, one.appearance);
    EXPECT_EQ(many.extremity, one.extremity);
    ASSERT_EQ(manyViews.views.size(), oneViews.views.size());
    for (size_t i = 0; i < manyViews.views.size(); ++i) {
        EXPECT_EQ(manyViews.views[i].direction, oneViews.views[i].direction);
        EXPECT_EQ(manyViews.views[i].score, oneViews.views[i].score);
    }
}

TEST_F(SharedModels, UprightUnderRandomRotationsDoesNotRegress) {
    // The spider turned by 10 random rotations: its +Y convention then lies at random, mostly
    // where it would fall over, and the estimate stands it on its legs. When this landed,
    // bench_upright measured 18/20 (it was 0/20 before the convention could topple); 6/10 here,
    // on the smaller working mesh.
    RoiOptions o;
    o.maxWorkingVertices = 1500;
    Surface s = prepare(loadShared("assimp-test-models/spider/spider.obj"));
    RoiResult roi = computeRoi(s, o);
    uint64_t seed = 1;
    int right = 0;
    for (int k = 0; k < 10; ++k)
        right += dot(vantage::test::viewsTurned(s, roi, vantage::test::randomRotation(seed)).up, Vec3f{0, 1, 0}) >=
                 std::cos(10 * 3.14159265f / 180);
    EXPECT_GE(right, 5) << "of 10";
}

namespace {

/// The 24 axis-aligned rotations reduced to one per place the model's up goes (six), then
/// `random` random ones.
std::vector<vantage::test::Rotation> sixAxesAndRandom(int random) {
    std::vector<vantage::test::Rotation> turns;
    std::vector<Vec3f> upsSeen;
    for (const auto& turn : vantage::test::axisAlignedRotations()) {
        const Vec3f up = turn.apply({0, 1, 0});
        if (std::none_of(upsSeen.begin(), upsSeen.end(), [&](Vec3f u) { return dot(u, up) > 0.5f; }))
            upsSeen.push_back(up), turns.push_back(turn);
    }
    uint64_t seed = 7;
    for (int k = 0; k < random; ++k) turns.push_back(vantage::test::randomRotation(seed));
    return turns;
}

/// How many of `turns` the up estimate gets within 10° of +Y (the model's natural up), with
/// interest on a working mesh of `workingVertices` (smaller than the pipeline's, for speed).
int uprightUnder(const char* model, const std::vector<vantage::test::Rotation>& turns, size_t workingVertices = 1500) {
    RoiOptions o;
    o.maxWorkingVertices = workingVertices;
    Surface s = prepare(loadShared(model));
    RoiResult roi = computeRoi(s, o);
    int right = 0;
    for (const auto& turn : turns) {
        const Vec3f up = vantage::test::viewsTurned(s, roi, turn).up;
        const bool ok = dot(up, Vec3f{0, 1, 0}) >= std::cos(10 * 3.14159265f / 180);
        right += ok;
    }
    return right;
}

}  // namespace

TEST_F(SharedModels, ABustStandsOnItsCutHoweverItIsTurned) {
    // The camel's head, cut flat and open at the neck: turned so that its up is each of the six
    // file axes, and by four random rotations, it stands on its cut. When the cut rule landed,
    // bench_upright measured 24/24 and 20/20 (it was 4/24 and 0/20).
    const auto turns = sixAxesAndRandom(4);
    ASSERT_EQ(turns.size(), 10u);
    EXPECT_EQ(uprightUnder("libigl-tutorial-data/camelhead.obj", turns), 10);
}

TEST_F(SharedModels, AHorseStandsOnItsFeetWhereverTheFileHasItsUp) {
    // The horse (its head turned, so no symmetry plane is found) stored with its up on each of
    // the six file axes: lying on its side it rocks steadily, and only its four hooves on the
    // ground say it stands. When the feet rule landed, bench_upright measured 24/24 (was 12/24).
    EXPECT_EQ(uprightUnder("libigl-tutorial-data/horse_quad.obj", sixAxesAndRandom(0)), 6);
}

TEST_F(SharedModels, ATruckWhoseWheelsAreNotLevelStandsOnThemWhereverTheFileHasItsUp) {
    // The SUV's rear wheel hangs lowest in the file: on its lowest points it would tip, but it
    // rocks 10° onto the face under its wheels and stands there steadier than any other way.
    // When every candidate could rock, bench_upright measured 24/24 (was 4/24).
    EXPECT_EQ(uprightUnder("libigl-tutorial-data/truck.obj", sixAxesAndRandom(0)), 6);
}

TEST_F(SharedModels, AStockyFigureStandsOnItsFeetUnderRandomRotations) {
    // Spot the cartoon cow is not limb-like (§2.2: its hull holds little more than it does), but
    // its four hooves are still its tips and put it on its feet. When the tips were found on
    // every model, bench_upright measured 19/20 random rotations (was 1/20).
    EXPECT_GE(uprightUnder("common-3d-test-models/spot/spot_triangulated.obj", sixAxesAndRandom(4)), 9) << "of 10";
}

TEST_F(SharedModels, AFigureOnTwoFeetIsStoodUpNotLaidDownUnderRandomRotations) {
    // The armadillo stands on its two feet with its centre 0.09 R inside them, and lies steadier
    // on its side or back: ranked by the margin alone it was laid down under every random
    // rotation (bench_upright 0/20). Its height and its feet on the ground stand it up: 13/20
    // when the rule landed. Here, at 1,500 working vertices, 8 of these 16 (6 without the height).
    EXPECT_GE(uprightUnder("odedstein-meshes/armadillo.obj", sixAxesAndRandom(10)), 8) << "of 16";
}

TEST_F(SharedModels, UprightUnderTheAxisAlignedRotationsDoesNotRegress) {
    // The up estimate on two judged models (natural up +Y) turned by the 24 rotations that keep
    // the file's axes: each is read as an OBJ (+Y convention, the geometry may overturn it).
    // When this landed, bench_upright measured 24/24 on both (RoiOptions as in the pipeline; a
    // smaller working mesh here for speed, measured at 24/24 too).
    RoiOptions o;
    o.maxWorkingVertices = 1500;
    for (const char* model : {"common-3d-test-models/cow.obj", "npm-bunny/bunny.obj"}) {
        SCOPED_TRACE(model);
        Surface s = prepare(loadShared(model));
        RoiResult roi = computeRoi(s, o);
        int right = 0;
        for (const auto& turn : vantage::test::axisAlignedRotations())
            right += dot(vantage::test::viewsTurned(s, roi, turn).up, Vec3f{0, 1, 0}) >= std::cos(10 * 3.14159265f / 180);
        EXPECT_GE(right, 23) << "of 24";
    }
}

TEST_F(SharedModels, ATeapotStoredUpsideDownIsTurnedOverOntoItsBottom) {
    // Upside down the teapot stands on its lid's knob, but its spout, handle and lid face the
    // floor: the photographer's band sees under half of what the best view does. With its up on
    // each of the six file axes it is stood on its bottom. When the floor rule landed,
    // bench_upright measured 24/24 axis-aligned (was 20/24). At the pipeline's working
    // resolution (the band stored upside down sees 0.39 of the best there, 0.52 at 1,500
    // vertices: the rule is near its threshold on this model).
    EXPECT_EQ(uprightUnder("common-3d-test-models/teapot.obj", sixAxesAndRandom(0), RoiOptions{}.maxWorkingVertices), 6);
}
