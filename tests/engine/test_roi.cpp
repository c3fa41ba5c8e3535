// Regions of interest: known answers for each building block and for interest itself.
#include "mesh_builders.hpp"

#include "vantage/engine/roi/extremity.hpp"
#include "vantage/engine/roi/geodesic.hpp"
#include "vantage/engine/roi/roi.hpp"
#include "vantage/engine/mesh/simplify.hpp"
#include "vantage/engine/roi/spin_image.hpp"
#include "vantage/engine/roi/surface_map.hpp"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <map>
#include <numeric>
#include <random>

using namespace vantage::engine;
using namespace vantage::test;

namespace {

std::vector<float> randomHistogram(std::mt19937& rng, int bins) {
    std::uniform_real_distribution<float> u(0, 1);
    std::vector<float> h(size_t(bins * bins));
    float sum = 0;
    for (float& v : h) sum += v = u(rng) < 0.3f ? u(rng) : 0.f;
    for (float& v : h) v /= std::max(sum, 1e-6f);
    return h;
}

float embeddedDistance(const std::vector<float>& a, const std::vector<float>& b) {
    auto ea = diffusionEmbedding(a.data(), 16), eb = diffusionEmbedding(b.data(), 16);
    return l1Distance(ea.data(), eb.data(), ea.size());
}

double meanWhere(const TriangleMesh& m, const std::vector<float>& v, const std::function<bool(Vec3f)>& inside) {
    double s = 0;
    size_t n = 0;
    for (size_t i = 0; i < v.size(); ++i)
        if (inside(m.positions[i])) s += v[i], ++n;
    return n ? s / double(n) : 0;
}

}  // namespace

TEST(RoiDiffusion, EmbeddingEqualsTheDirectDefinition) {
    std::mt19937 rng(3);
    for (int trial = 0; trial < 50; ++trial) {
        auto a = randomHistogram(rng, 16), b = randomHistogram(rng, 16);
        float direct = diffusionDistanceDirect(a.data(), b.data(), 16);
        EXPECT_NEAR(embeddedDistance(a, b), direct, 1e-5f);
        EXPECT_GT(direct, 0.f);
    }
    EXPECT_EQ(diffusionEmbeddingSize(16), size_t(256 + 64 + 16 + 4 + 1 + 1));
}

TEST(RoiDiffusion, IsAMetricOnSamples) {
    std::mt19937 rng(5);
    std::vector<std::vector<float>> h;
    for (int i = 0; i < 12; ++i) h.push_back(randomHistogram(rng, 16));
    for (size_t i = 0; i < h.size(); ++i) {
        EXPECT_EQ(embeddedDistance(h[i], h[i]), 0.f);
        for (size_t j = 0; j < h.size(); ++j) {
            EXPECT_FLOAT_EQ(embeddedDistance(h[i], h[j]), embeddedDistance(h[j], h[i]));
            for (size_t k = 0; k < h.size(); ++k)
                EXPECT_LE(embeddedDistance(h[i], h[k]), embeddedDistance(h[i], h[j]) + embeddedDistance(h[j], h[k]) + 1e-5f);
        }
    }
}

TEST(RoiDiffusion, CrossBinShiftsCostLessThanFarMoves) {
    // The point of a cross-bin distance: moving mass one bin is cheaper than moving it far.
    std::vector<float> a(256, 0), near(256, 0), far(256, 0);
    a[5 * 16 + 5] = near[5 * 16 + 6] = far[12 * 16 + 13] = 1;
    EXPECT_LT(embeddedDistance(a, near), embeddedDistance(a, far));
}

TEST(RoiGeodesic, IcosphereMatchesGreatCircles) {
    TriangleMesh s = icosphere(3);  // 642 vertices
    DistanceMatrix g = allPairsGeodesics(s);
    double err = 0;
    size_t n = 0;
    for (size_t i = 0; i < g.n; i += 7)
        for (size_t j = 0; j < g.n; ++j) {
            double exact = std::acos(std::clamp(double(dot(s.positions[i], s.positions[j])), -1.0, 1.0));
            if (exact < 0.2) continue;
            err += std::fabs(double(g(i, j)) * g.largest - exact) / exact;
            ++n;
        }
    EXPECT_LE(err / double(n), 0.05);
    EXPECT_NEAR(g.largest, M_PI, 0.05 * M_PI);
}

TEST(RoiGeodesic, AnchoredMarchingMatchesMarchingFromEveryVertex) {
    // 2,562 vertices: above exactUpTo, so only anchors march over the whole sphere.
    TriangleMesh s = icosphere(4);
    GeodesicOptions everyVertex;
    everyVertex.exactUpTo = s.positions.size();
    DistanceMatrix exact = allPairsGeodesics(s, nullptr, everyVertex), anchored = allPairsGeodesics(s);
    ASSERT_EQ(anchored.n, exact.n);
    double err = 0, worst = 0, greatCircleErr = 0;
    size_t far = 0;
    for (size_t i = 0; i < exact.n; ++i)
        for (size_t j = 0; j < exact.n; ++j) {
            const double a = double(anchored(i, j)) * anchored.largest, e = double(exact(i, j)) * exact.largest;
            ASSERT_GE(a, e - 1e-4) << "the detour through an anchor is never shorter";
            ASSERT_FLOAT_EQ(anchored(i, j), anchored(j, i));
            err += a - e;
            worst = std::max(worst, a - e);
            const double arc = std::acos(std::clamp(double(dot(s.positions[i], s.positions[j])), -1.0, 1.0));
            if (arc > 0.2) greatCircleErr += std::fabs(a - arc) / arc, ++far;
        }
    const double edge = 0.08;  // icosphere(4)'s edges are 0.07–0.09 long
    EXPECT_LE(err / double(exact.n * exact.n), 0.1 * edge);
    EXPECT_LE(worst, 2 * edge);
    EXPECT_LE(greatCircleErr / double(far), 0.05);
}

TEST(RoiGeodesic, FlatGridIsEuclideanWithinOneEdge) {
    TriangleMesh m = grid(20);
    DistanceMatrix g = allPairsGeodesics(m);
    for (size_t i = 0; i < g.n; i += 3)
        for (size_t j = 0; j < g.n; ++j)
            ASSERT_LE(std::fabs(g(i, j) * g.largest - length(m.positions[i] - m.positions[j])), 1.0f) << i << " " << j;
}

TEST(RoiGeodesic, DisconnectedPartsAreBridged) {
    TriangleMesh a = grid(5), b = grid(5);
    for (auto& p : b.positions) p = p + Vec3f{10, 0, 0};
    TriangleMesh both = a;
    for (auto t : b.triangles) both.triangles.push_back({t[0] + 25, t[1] + 25, t[2] + 25});
    both.positions.insert(both.positions.end(), b.positions.begin(), b.positions.end());
    DistanceMatrix g = allPairsGeodesics(both);
    for (float v : g.d) ASSERT_TRUE(std::isfinite(v));
    // The parts are 6 apart: a path between them is at least that long, and the bridged pair
    // (the nearest, (4,0) – (10,0)) is exactly that far.
    for (size_t i = 0; i < 25; ++i)
        for (size_t j = 25; j < 50; ++j) ASSERT_GE(g(i, j) * g.largest, 6.f - 1e-4f);
    EXPECT_NEAR(g(4, 25) * g.largest, 6.f, 1e-4f);
}

TEST(RoiSpinImage, InvariantUnderRigidMotionScaleAndPermutation) {
    TriangleMesh m = displacedSphere(3, [](Vec3f p) { return 1 + bump(p, {0, 0, 1}, 0.3f, 0.25f); });
    auto base = spinImages(m, areaWeightedNormals(m));
    // Rotate, scale by 7, translate, and reverse the vertex order.
    Mat4f t = composeTrs({3, -2, 5}, {0.2f, 0.5f, -0.1f, 0.84f}, {7, 7, 7});
    const size_t n = m.positions.size();
    TriangleMesh moved;
    for (size_t v = 0; v < n; ++v) moved.positions.push_back(transformPoint(t, m.positions[n - 1 - v]));
    for (auto tri : m.triangles) moved.triangles.push_back({uint32_t(n - 1 - tri[0]), uint32_t(n - 1 - tri[1]), uint32_t(n - 1 - tri[2])});
    auto other = spinImages(moved, areaWeightedNormals(moved));
    std::vector<float> a, b;
    for (size_t v = 0; v < n; v += 5)
        for (size_t k = 0; k < 256; ++k) a.push_back(base[v * 256 + k]), b.push_back(other[(n - 1 - v) * 256 + k]);
    EXPECT_GE(pearson(a, b), 0.99);

    RoiOptions o;
    auto ra = computeRoiOnMesh(m, o), rb = computeRoiOnMesh(moved, o);
    std::vector<float> ia = ra.interest, ib(n);
    for (size_t v = 0; v < n; ++v) ib[v] = rb.interest[n - 1 - v];
    EXPECT_GE(pearson(ia, ib), 0.99);
}

TEST(RoiInterest, TheBumpOnASphereIsTheMostInteresting) {
    const Vec3f axis{0.3f, 0.2f, 0.93f};
    TriangleMesh m = displacedSphere(4, [&](Vec3f p) { return 1 + bump(p, axis, 0.35f, 0.2f); });
    RoiResult r = computeRoiOnMesh(m);
    size_t best = size_t(std::max_element(r.interest.begin(), r.interest.end()) - r.interest.begin());
    EXPECT_LT(angleTo(axis, m.positions[best]), 0.5f);
    double onBump = meanWhere(m, r.interest, [&](Vec3f p) { return angleTo(axis, p) < 0.4f; });
    double elsewhere = meanWhere(m, r.interest, [&](Vec3f p) { return angleTo(axis, p) > 1.2f; });
    EXPECT_GT(onBump, 1.5 * elsewhere);
    for (float v : r.interest) ASSERT_TRUE(v >= 0 && v <= 1);
    EXPECT_FALSE(r.limbLike);
}

TEST(RoiInterest, ADifferentBumpBeatsARepeatedTexture) {
    // Twelve identical small bumps (the icosahedron's directions) and one larger, wider bump
    // between them: a 3D texture is less interesting than the odd one out (§2.1).
    TriangleMesh ico = icosphere(0);
    const Vec3f odd = normalizedOr(ico.positions[0] + ico.positions[11] + ico.positions[5], {});
    TriangleMesh m = displacedSphere(4, [&](Vec3f p) {
        float r = 1;
        for (const auto& d : ico.positions) r += bump(p, d, 0.12f, 0.12f);
        return r + bump(p, odd, 0.3f, 0.2f);
    });
    RoiResult r = computeRoiOnMesh(m);
    double oddMean = meanWhere(m, r.interest, [&](Vec3f p) { return angleTo(odd, p) < 0.25f; });
    for (const auto& d : ico.positions) {
        double texture = meanWhere(m, r.interest, [&](Vec3f p) { return angleTo(d, p) < 0.15f; });
        EXPECT_GT(oddMean, texture) << "bump at " << d.x << "," << d.y << "," << d.z;
    }
}

TEST(RoiExtremities, FourLimbsAreLimbLikeWithTipsAsExtremes) {
    const std::vector<Vec3f> limbs = {{1, 0, 0}, {-1, 0, 0}, {0, 0, 1}, {0, 0, -1}};
    TriangleMesh m = displacedSphere(4, [&](Vec3f p) {
        float r = 0.6f;
        for (const auto& d : limbs) r += 2.5f * std::pow(std::max(0.f, dot(p, d)), 40.f);
        return r;
    });
    RoiResult r = computeRoiOnMesh(m);
    EXPECT_TRUE(r.limbLike) << r.hullVolume << " / " << r.objectVolume;
    ASSERT_FALSE(r.extremeVertices.empty());
    std::vector<bool> tipFound(limbs.size(), false);
    for (uint32_t v : r.extremeVertices) {
        float bestAngle = 10;
        size_t which = 0;
        for (size_t k = 0; k < limbs.size(); ++k)
            if (angleTo(limbs[k], m.positions[v]) < bestAngle) bestAngle = angleTo(limbs[k], m.positions[v]), which = k;
        EXPECT_LT(bestAngle, 0.2f) << "extreme vertex " << v << " is not at a limb tip";
        tipFound[which] = true;
    }
    for (size_t k = 0; k < limbs.size(); ++k) EXPECT_TRUE(tipFound[k]) << "no extreme vertex at limb " << k;
}

TEST(RoiExtremities, AStockyShapeHasItsTipsFoundButNoInterestFromThem) {
    // A ball on four short stubs: its hull holds little more than it does (not limb-like, §2.2),
    // so the stubs' tips get no extremity interest; they are still found, for the up estimate
    // to stand it on them.
    const std::vector<Vec3f> stubs = {{0.5f, -0.7f, 0.5f}, {-0.5f, -0.7f, 0.5f}, {0.5f, -0.7f, -0.5f}, {-0.5f, -0.7f, -0.5f}};
    TriangleMesh m = displacedSphere(4, [&](Vec3f p) {
        float r = 1;
        for (const auto& d : stubs) r += 0.45f * std::pow(std::max(0.f, dot(p, normalizedOr(d, {}))), 60.f);
        return r;
    });
    RoiResult r = computeRoiOnMesh(m);
    EXPECT_FALSE(r.limbLike) << r.hullVolume << " / " << r.objectVolume;
    for (float e : r.extremity) ASSERT_EQ(e, 0.f);
    std::vector<bool> tipFound(stubs.size(), false);
    for (uint32_t v : r.extremeVertices)
        for (size_t k = 0; k < stubs.size(); ++k)
            if (angleTo(normalizedOr(stubs[k], {}), m.positions[v]) < 0.2f) tipFound[k] = true;
    for (size_t k = 0; k < stubs.size(); ++k) EXPECT_TRUE(tipFound[k]) << "no extreme vertex at stub " << k;
}

TEST(RoiExtremities, SphereAndCubeAreNotLimbLike) {
    EXPECT_FALSE(computeRoiOnMesh(icosphere(3)).limbLike);
    EXPECT_FALSE(computeRoiOnMesh(cube(12)).limbLike);
}

TEST(RoiExtremities, EnclosedVolumeOfClosedAndOpenShapes) {
    // A unit cube encloses 1; with one face removed its watertight shell still does (nearly).
    TriangleMesh c = cube(8);
    EXPECT_NEAR(enclosedVolume(c, 64), 1.0, 0.05);
    TriangleMesh open = c;
    std::erase_if(open.triangles, [&](const auto& t) { return open.positions[t[0]].z > 0.49f && open.positions[t[1]].z > 0.49f && open.positions[t[2]].z > 0.49f; });
    ASSERT_LT(open.triangles.size(), c.triangles.size());
    double v = enclosedVolume(open, 64);
    EXPECT_LT(v, 1.05);  // an open box is not inflated beyond its shell
    EXPECT_NEAR(enclosedVolume(icosphere(3), 64), 4.0 / 3.0 * M_PI, 0.06 * 4.0 / 3.0 * M_PI);
    // A sphere with a small hole (a few triangles at a pole) still encloses the ball: the
    // closing seals the hole instead of letting the outside in.
    TriangleMesh holed = icosphere(4);
    std::erase_if(holed.triangles, [&](const auto& t) { return holed.positions[t[0]].z > 0.99f; });
    ASSERT_LT(holed.triangles.size(), icosphere(4).triangles.size());
    EXPECT_NEAR(enclosedVolume(holed, 64), 4.0 / 3.0 * M_PI, 0.06 * 4.0 / 3.0 * M_PI);
    EXPECT_LT(enclosedVolume(holed, 64, 0), 0.5);  // without closing only the shell is left
}

TEST(RoiSimplify, ReachesTheWorkingSizeAndKeepsPositions) {
    TriangleMesh m = icosphere(5);  // 10242 vertices
    Simplified s = simplify(m, 2000);
    EXPECT_LE(s.mesh.positions.size(), 2500u);
    EXPECT_GE(s.mesh.positions.size(), 1000u);
    for (size_t v = 0; v < s.mesh.positions.size(); ++v) ASSERT_EQ(s.mesh.positions[v], m.positions[s.sourceVertex[v]]);
}

TEST(RoiSimplify, LongEdgesAreSplitOnTheSameSurface) {
    // The 8-vertex cube refined to edges of at most 0.2: the same closed, consistently wound
    // surface (every directed edge once, its reverse once), the same area and volume, every new
    // vertex on a face of the cube, every edge within the bound.
    Simplified in = simplify(cube(1), 100);
    ASSERT_EQ(in.mesh.positions.size(), 8u);
    const Simplified r = refineLongEdges(in, 0.2f, 100000);
    EXPECT_GT(r.mesh.positions.size(), 100u);
    ASSERT_EQ(r.sourceVertex.size(), r.mesh.positions.size());
    double area = 0, volume = 0;
    std::map<std::pair<uint32_t, uint32_t>, int> directed;
    for (const auto& t : r.mesh.triangles) {
        const Vec3f a = r.mesh.positions[t[0]], b = r.mesh.positions[t[1]], c = r.mesh.positions[t[2]];
        area += 0.5 * double(length(cross(b - a, c - a)));
        volume += double(dot(a, cross(b, c))) / 6;
        for (int k = 0; k < 3; ++k) {
            ++directed[{t[size_t(k)], t[size_t((k + 1) % 3)]}];
            EXPECT_LE(length(r.mesh.positions[t[size_t(k)]] - r.mesh.positions[t[size_t((k + 1) % 3)]]), 0.2f + 1e-6f);
        }
    }
    EXPECT_NEAR(area, 6.0, 1e-4);
    EXPECT_NEAR(volume, 1.0, 1e-4);
    for (const auto& [e, count] : directed) {
        EXPECT_EQ(count, 1);
        EXPECT_EQ(directed.count({e.second, e.first}), 1u);
    }
    for (Vec3f p : r.mesh.positions)
        EXPECT_NEAR(std::max({std::fabs(p.x), std::fabs(p.y), std::fabs(p.z)}), 0.5f, 1e-6f);
    // A budget stops it at the vertex count; a mesh already fine enough is left as it is.
    EXPECT_EQ(refineLongEdges(in, 0.01f, 50).mesh.positions.size(), 50u);
    EXPECT_EQ(refineLongEdges(in, 2.f, 100000).mesh.triangles, in.mesh.triangles);
    EXPECT_NEAR(evenEdgeLength(cube(1), 1000), std::sqrt(12 / (std::sqrt(3.0) * 1000)), 1e-6);
}

TEST(RoiInterest, TheSameSurfaceTriangulatedTwiceGetsTheSameInterest) {
    // A cube's eight corners are alike: whether the file has 8 vertices or a 16 × 16 grid on
    // each face, their interest is the same within a small spread (it was 0.03 to 1.0 on the
    // 8-vertex cube before the working mesh's long edges were split).
    auto cornerInterest = [](const TriangleMesh& m) {
        Primitive prim;
        prim.positions = m.positions;
        prim.triangles = m.triangles;
        Scene scene;
        scene.format = ModelFormat::Obj;
        scene.materials.emplace_back();
        scene.meshes.push_back({"cube", {prim}});
        scene.instances.push_back({0, Mat4f{}, false});
        const Surface surface = prepare(scene);
        const RoiResult r = computeRoi(surface);
        std::vector<float> corners;
        for (size_t v = 0; v < surface.mesh.positions.size(); ++v) {
            const Vec3f p = surface.mesh.positions[v];
            if (std::fabs(p.x) > 0.499f && std::fabs(p.y) > 0.499f && std::fabs(p.z) > 0.499f) corners.push_back(r.interest[v]);
        }
        return corners;
    };
    const std::vector<float> coarse = cornerInterest(cube(1)), fine = cornerInterest(cube(16));
    ASSERT_EQ(coarse.size(), 8u);
    ASSERT_EQ(fine.size(), 8u);
    const auto [lo, hi] = std::minmax_element(coarse.begin(), coarse.end());
    EXPECT_LT(*hi - *lo, 0.25f) << "corners of the 8-vertex cube";
    float meanCoarse = 0, meanFine = 0;
    for (size_t i = 0; i < 8; ++i) meanCoarse += coarse[i] / 8, meanFine += fine[i] / 8;
    EXPECT_NEAR(meanCoarse, meanFine, 0.25f);
}

TEST(RoiSurfaceMap, ClosestPointIsBarycentricOnTheSurface) {
    TriangleMesh m = grid(4);
    SurfaceLocator loc(m);
    std::vector<float> x(m.positions.size());
    for (size_t v = 0; v < x.size(); ++v) x[v] = m.positions[v].x;
    auto mapped = loc.transfer(x, {{1.25f, 2.5f, 3}, {0, 0, 0}, {-5, 1, 0}});
    EXPECT_NEAR(mapped[0], 1.25f, 1e-5);  // a linear function is reproduced exactly
    EXPECT_NEAR(mapped[1], 0.f, 1e-6);
    EXPECT_NEAR(mapped[2], 0.f, 1e-6);  // outside: the nearest border point
}

TEST(RoiInterest, IndependentOfTheThreadCount) {
    TriangleMesh m = displacedSphere(3, [](Vec3f p) { return 1 + bump(p, {0, 1, 0}, 0.3f, 0.3f); });
    RoiResult many = computeRoiOnMesh(m);
    RoiResult one;
    {
        tbb::global_control single(tbb::global_control::max_allowed_parallelism, 1);
        one = computeRoiOnMesh(m);
    }
    EXPECT_EQ(many.interest, one.interest);
    EXPECT_EQ(many.distinctness, one.distinctness);
    EXPECT_EQ(many.extremeVertices, one.extremeVertices);
}

TEST(RoiDiffusion, L1KernelSumsInOneFixedOrder) {
    // Lane k of each 8-float block into accumulator k, lanes k and k+4 paired, then
    // (0+1)+(2+3), then the tail: whichever SIMD path the processor takes gives these bits.
    std::mt19937 rng(9);
    std::uniform_real_distribution<float> u(-1, 1);
    for (size_t n : {size_t(342), size_t(13), size_t(7), size_t(64)}) {
        std::vector<float> a(n), b(n);
        for (size_t i = 0; i < n; ++i) a[i] = u(rng), b[i] = u(rng);
        float acc[8] = {};
        size_t i = 0;
        for (; i + 8 <= n; i += 8)
            for (int k = 0; k < 8; ++k) acc[k] += std::fabs(a[i + size_t(k)] - b[i + size_t(k)]);
        float lanes[4];
        for (int k = 0; k < 4; ++k) lanes[k] = acc[k] + acc[k + 4];
        float expected = (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]);
        for (; i < n; ++i) expected += std::fabs(a[i] - b[i]);
        EXPECT_EQ(l1Distance(a.data(), b.data(), n), expected) << n;
    }
}

TEST(RoiDiffusion, EightRowKernelEqualsOneRowKernel) {
    std::mt19937 rng(4);
    std::uniform_real_distribution<float> u(-1, 1);
    for (size_t n : {size_t(342), size_t(13), size_t(7)}) {
        std::vector<std::vector<float>> rows(8, std::vector<float>(n));
        std::vector<float> b(n);
        for (auto& r : rows)
            for (float& v : r) v = u(rng);
        for (float& v : b) v = u(rng);
        const float* a[8];
        for (int r = 0; r < 8; ++r) a[r] = rows[size_t(r)].data();
        float out[8];
        l1Distance8(a, b.data(), n, out);
        for (int r = 0; r < 8; ++r) EXPECT_EQ(out[r], l1Distance(a[r], b.data(), n)) << n << " row " << r;
    }
}

TEST(RoiExtremities, LandmarkMdsRecoversAEuclideanConfiguration) {
    // Distances between points of a 3-D box are Euclidean, so MDS recovers the points up to a
    // rigid motion, from any enough landmarks as from all of them.
    std::mt19937 rng(2);
    std::uniform_real_distribution<float> u(-1, 1);
    std::vector<Vec3f> p(1500);
    for (auto& q : p) q = {3 * u(rng), 2 * u(rng), u(rng)};
    DistanceMatrix m;
    m.n = p.size();
    m.d.resize(m.n * m.n);
    for (size_t i = 0; i < m.n; ++i)
        for (size_t j = 0; j < m.n; ++j) m.d[i * m.n + j] = length(p[i] - p[j]);
    for (size_t landmarks : {size_t(0), size_t(64)}) {
        std::vector<Vec3f> y = classicalMds(m, landmarks);
        double worst = 0;
        for (size_t i = 0; i < m.n; i += 7)
            for (size_t j = 0; j < m.n; j += 3) worst = std::max(worst, double(std::fabs(length(y[i] - y[j]) - m(i, j))));
        EXPECT_LT(worst, 1e-3) << landmarks << " landmarks";
    }
}

TEST(RoiExtremities, HullDepthIsTheDistanceInsideTheHull) {
    std::vector<Vec3f> corners;
    for (int k = 0; k < 8; ++k) corners.push_back({float(k & 1), float((k >> 1) & 1), float((k >> 2) & 1)});
    corners.push_back({0.5f, 0.5f, 0.5f});
    Hull h = convexHull(corners);
    EXPECT_NEAR(h.volume, 1.0, 1e-9);
    EXPECT_EQ(h.vertices.size(), 8u);  // the centre is inside
    EXPECT_NEAR(hullDepth(h, {0.5f, 0.5f, 0.5f}), 0.5, 1e-6);
    EXPECT_NEAR(hullDepth(h, {0.5f, 0.9f, 0.5f}), 0.1, 1e-6);
    EXPECT_EQ(hullDepth(h, {0.5f, 1.0f, 0.5f}), 0.0);
    EXPECT_EQ(hullDepth(h, {2.f, 2.f, 2.f}), 0.0);
}

TEST(RoiExtremities, PersistenceOfMaximaOnAPath) {
    // f along a path: peaks 5 (index 1), 3 (index 3) and 4 (index 6), valleys 1 (index 2) and
    // 2 (index 5). Going down, the peaks of 3 and 4 meet first, at the valley of 2: the lower
    // dies (persistence 3 − 2 = 1). That region meets the peak of 5 at the valley of 1, and
    // its peak of 4 dies (4 − 1 = 3). The highest lives for ever; other vertices are 0.
    const std::vector<double> f = {0, 5, 1, 3, 2.5, 2, 4, 0};
    std::vector<std::vector<uint32_t>> ring(f.size());
    for (uint32_t v = 0; v + 1 < f.size(); ++v) ring[v].push_back(v + 1), ring[v + 1].push_back(v);
    const std::vector<double> p = maximumPersistence(f, ring);
    EXPECT_TRUE(std::isinf(p[1]));
    EXPECT_DOUBLE_EQ(p[3], 1.0);
    EXPECT_DOUBLE_EQ(p[6], 3.0);
    for (size_t v : {0, 2, 4, 5, 7}) EXPECT_EQ(p[v], 0.0) << v;
}

TEST(RoiSpinImage, SmoothingSpreadsAFlatSurfaceByOneBin) {
    // On a plane every other vertex has h = 0, so the spin image of the centre vertex is one
    // row (h bin 8 of 16). Smoothed by a Gaussian of one bin, the rows beside it carry
    // exp(−½) of that row's mass, and the image still sums to 1.
    TriangleMesh m = grid(41);  // 1 × 1 spacing, x and y in 0..40, normal +Z
    const std::vector<Vec3f> normals(m.positions.size(), Vec3f{0, 0, 1});
    const size_t centre = 20 * 41 + 20;
    auto rowMass = [](const LargeVector<float>& images, size_t v, int h) {
        double s = 0;
        for (int r = 0; r < 16; ++r) s += images[v * 256 + size_t(r) * 16 + size_t(h)];
        return s;
    };
    SpinImageOptions sharp;
    sharp.binSize = 1, sharp.smoothing = 0;
    auto a = spinImages(m, normals, sharp);
    EXPECT_NEAR(rowMass(a, centre, 8), 1.0, 1e-5);
    SpinImageOptions soft = sharp;
    soft.smoothing = 1;
    auto b = spinImages(m, normals, soft);
    double total = 0;
    for (int h = 0; h < 16; ++h) total += rowMass(b, centre, h);
    EXPECT_NEAR(total, 1.0, 1e-5);
    EXPECT_NEAR(rowMass(b, centre, 7) / rowMass(b, centre, 8), std::exp(-0.5), 0.01);
    EXPECT_NEAR(rowMass(b, centre, 9) / rowMass(b, centre, 8), std::exp(-0.5), 0.01);
}

TEST(RoiInterest, DistinctnessIsStretchedToTheUnitRange) {
    TriangleMesh m = displacedSphere(3, [](Vec3f p) { return 1 + bump(p, {0, 0, 1}, 0.3f, 0.25f); });
    RoiResult r = computeRoiOnMesh(m);
    const size_t n = r.distinctness.size();
    const size_t zeros = size_t(std::count(r.distinctness.begin(), r.distinctness.end(), 0.f));
    const size_t ones = size_t(std::count(r.distinctness.begin(), r.distinctness.end(), 1.f));
    // 2 % tails: about that many vertices at each end (ties can add a few).
    EXPECT_GE(zeros, n / 50);
    EXPECT_GE(ones, n / 50);
    EXPECT_LE(zeros + ones, n / 10);
    RoiOptions raw;
    raw.distinctnessRange = -1;
    RoiResult e = computeRoiOnMesh(m, raw);
    EXPECT_GT(*std::min_element(e.distinctness.begin(), e.distinctness.end()), 0.f) << "Eq. 3's values are never 0 here";
    EXPECT_GT(pearson(e.distinctness, r.distinctness), 0.95) << "a monotone stretch of the same field";
}

TEST(RoiSurfaceMap, ManyPointsGetTheSameAnswersAsOneByOne) {
    // locate() bounds each search by the previous point's answer: it must find the same
    // closest triangles as a search from scratch, with the same tie rule, near and far.
    TriangleMesh m = displacedSphere(3, [](Vec3f p) { return 1 + bump(p, {0, 1, 0}, 0.4f, 0.3f); });
    SurfaceLocator loc(m);
    std::mt19937 rng(5);
    std::normal_distribution<float> g(0, 1);
    std::uniform_real_distribution<float> radius(0.5f, 3.f);
    std::vector<Vec3f> points;
    for (size_t i = 0; i < 12 * m.triangles.size(); ++i) {
        Vec3f d = normalizedOr(Vec3f{g(rng), g(rng), g(rng)}, {0, 0, 1});
        points.push_back(i % 3 == 0 ? d * radius(rng) : d * (1 + 0.01f * g(rng)));
    }
    points.insert(points.end(), m.positions.begin(), m.positions.end());  // on vertices: ties
    const auto many = loc.locate(points);
    size_t differ = 0;
    for (size_t i = 0; i < points.size(); ++i) {
        const SurfacePoint one = loc.closest(points[i]);
        differ += one.triangle != many[i].triangle;
        for (int k = 0; k < 3; ++k) ASSERT_NEAR(one.weight[size_t(k)], many[i].weight[size_t(k)], 1e-5) << i;
    }
    EXPECT_EQ(differ, 0u);
}

TEST(RoiSpinImage, SurfaceSamplesFollowArea) {
    // Two triangles of areas 1 and 3: samples split 1 : 3, every one inside its triangle.
    TriangleMesh m;
    m.positions = {{0, 0, 0}, {2, 0, 0}, {0, 1, 0}, {10, 0, 0}, {13, 0, 0}, {10, 2, 0}};
    m.triangles = {{0, 1, 2}, {3, 4, 5}};
    const auto [samples, weights] = surfaceSamples(m, 400);
    ASSERT_EQ(samples.size(), 400u);
    size_t small = 0;
    double smallArea = 0, bigArea = 0;
    for (size_t i = 0; i < samples.size(); ++i) {
        const Vec3f p = samples[i];
        (p.x < 5 ? smallArea : bigArea) += weights[i];
        EXPECT_EQ(p.z, 0.f);
        if (p.x < 5) {
            ++small;
            EXPECT_LE(p.x / 2 + p.y, 1 + 1e-5f);
        } else {
            EXPECT_LE((p.x - 10) / 3 + p.y / 2, 1 + 1e-5f);
        }
        EXPECT_GE(p.x - (p.x < 5 ? 0 : 10), -1e-5f);
        EXPECT_GE(p.y, -1e-5f);
    }
    EXPECT_EQ(small, 100u);
    EXPECT_NEAR(smallArea, 100, 1e-3);  // the shares: 400 × 1/4 and 400 × 3/4
    EXPECT_NEAR(bigArea, 300, 1e-3);
    // The same points again (deterministic).
    const auto again = surfaceSamples(m, 400).points;
    for (size_t i = 0; i < samples.size(); ++i) EXPECT_EQ(dot(samples[i] - again[i], samples[i] - again[i]), 0.f);

    // Areas beyond float range (corners 1e25 apart): the same split, finite weights.
    for (Vec3f& p : m.positions) p = p * 1e25f;
    const auto [far, farWeights] = surfaceSamples(m, 400);
    ASSERT_EQ(far.size(), 400u);
    double farSmall = 0;
    for (size_t i = 0; i < far.size(); ++i) {
        ASSERT_TRUE(std::isfinite(farWeights[i]));
        if (far[i].x < 5e25f) farSmall += farWeights[i];
    }
    EXPECT_NEAR(farSmall, 100, 1e-3);
}

TEST(RoiSpinImage, AreaVotesDoNotDependOnHowDenselyAPlaneIsSampled) {
    // The same 40 × 40 square twice: an even grid, and one whose columns crowd towards the
    // centre line (x = 20 ± 20 u², u even in [−1, 1]). Counted by vertices, the centre's image
    // is heavy at small radii; counted by area, both images describe the same plane.
    TriangleMesh even = grid(41), uneven;
    for (int y = 0; y <= 40; ++y)
        for (int x = 0; x <= 40; ++x) {
            const float u = float(x - 20) / 20;
            uneven.positions.push_back({20 + 20 * u * std::fabs(u), float(y), 0});
        }
    uneven.triangles = even.triangles;
    const size_t centreEven = 20 * 41 + 20, centreUneven = centreEven;
    auto imageAt = [](const TriangleMesh& m, size_t v, float samplesPerVertex) {
        SpinImageOptions o;
        o.binSize = 1, o.samplesPerVertex = samplesPerVertex;
        auto all = spinImages(m, std::vector<Vec3f>(m.positions.size(), Vec3f{0, 0, 1}), o);
        return std::vector<float>(all.begin() + std::ptrdiff_t(v * 256), all.begin() + std::ptrdiff_t((v + 1) * 256));
    };
    const float byVertex = embeddedDistance(imageAt(even, centreEven, 0), imageAt(uneven, centreUneven, 0));
    const float byArea = embeddedDistance(imageAt(even, centreEven, 4), imageAt(uneven, centreUneven, 4));
    EXPECT_GT(byVertex, 0.2f);
    EXPECT_LT(byArea, byVertex / 10) << byVertex;
}

namespace {

/// How many spin images differ between two option sets on the same mesh.
size_t differingSpinImages(const TriangleMesh& m, const SpinImageOptions& a, const SpinImageOptions& b) {
    const auto normals = areaWeightedNormals(m);
    const auto x = spinImages(m, normals, a), y = spinImages(m, normals, b);
    EXPECT_EQ(x.size(), y.size());
    size_t differing = 0;
    for (size_t k = 0; k < std::min(x.size(), y.size()); ++k) differing += x[k] != y[k];
    return differing;
}

}  // namespace

TEST(RoiSpinImage, VectorisedVotesEqualScalarVotes) {
#if defined(__x86_64__)
    if (!__builtin_cpu_supports("avx2")) GTEST_SKIP() << "no AVX2 here: both paths would be the scalar one";
#else
    GTEST_SKIP() << "not x86-64: both paths would be the scalar one";
#endif
    TriangleMesh m = displacedSphere(4, [](Vec3f p) { return 1 + bump(p, {0, 0, 1}, 0.3f, 0.25f); });
    for (float samples : {0.f, 2.f}) {
        SpinImageOptions simd, scalar;
        simd.samplesPerVertex = scalar.samplesPerVertex = samples;
        scalar.vectorised = false;
        EXPECT_EQ(differingSpinImages(m, simd, scalar), 0u) << samples;
    }
}

TEST(RoiSpinImage, CulledCellsCostNoVote) {
    // Skipping the cells beyond the support or the image's rows must give the same bits, also
    // far from the origin (larger rounding of the cells) and at another scale.
    for (float scale : {1.f, 1e-3f})
        for (Vec3f offset : {Vec3f{0, 0, 0}, Vec3f{2.5e3f, -1e3f, 4e2f}}) {
            TriangleMesh m = displacedSphere(4, [](Vec3f p) { return 1 + bump(p, {0, 0, 1}, 0.3f, 0.25f); });
            for (Vec3f& p : m.positions) p = p * scale + offset * scale;
            for (float samples : {0.f, 2.f}) {
                SpinImageOptions culled, all;
                culled.samplesPerVertex = all.samplesPerVertex = samples;
                all.cullCells = false;
                EXPECT_EQ(differingSpinImages(m, culled, all), 0u)
                    << "scale " << scale << " offset " << offset.x << " samples " << samples;
            }
        }
}

TEST(RoiDiffusion, PyramidHasTheBitsOfTheWholeBlurredLayers) {
    // The embedding blurs only the samples it keeps; this is the whole layer blurred (zero
    // outside), then every other sample, in the same order of additions.
    const float sigma = DiffusionOptions{}.sigma;
    const int radius = std::max(1, int(std::ceil(3 * sigma)));
    std::vector<float> taps(size_t(2 * radius + 1));
    float tapSum = 0;
    for (int k = -radius; k <= radius; ++k) tapSum += taps[size_t(k + radius)] = std::exp(-float(k * k) / (2 * sigma * sigma));
    for (float& t : taps) t /= tapSum;
    auto step = [&](const std::vector<float>& in, int size) {
        std::vector<float> tmp(in.size()), blurred(in.size());
        for (int y = 0; y < size; ++y)
            for (int x = 0; x < size; ++x) {
                float s = 0;
                for (int k = -radius; k <= radius; ++k)
                    if (x + k >= 0 && x + k < size) s += taps[size_t(k + radius)] * in[size_t(y * size + x + k)];
                tmp[size_t(y * size + x)] = s;
            }
        for (int y = 0; y < size; ++y)
            for (int x = 0; x < size; ++x) {
                float s = 0;
                for (int k = -radius; k <= radius; ++k)
                    if (y + k >= 0 && y + k < size) s += taps[size_t(k + radius)] * tmp[size_t((y + k) * size + x)];
                blurred[size_t(y * size + x)] = s;
            }
        const int half = std::max(1, size / 2);
        std::vector<float> out(size_t(half * half));
        for (int y = 0; y < half; ++y)
            for (int x = 0; x < half; ++x) out[size_t(y * half + x)] = blurred[size_t(2 * y * size + 2 * x)];
        return out;
    };
    std::mt19937 rng(11);
    for (int trial = 0; trial < 20; ++trial) {
        const auto h = randomHistogram(rng, 16);
        std::vector<float> expected = h, layer = h;
        for (int l = 1, s = 16; l <= DiffusionOptions{}.levels; ++l, s = std::max(1, s / 2)) {
            layer = step(layer, s);
            expected.insert(expected.end(), layer.begin(), layer.end());
        }
        EXPECT_EQ(diffusionEmbedding(h.data(), 16), expected) << trial;
    }
}

TEST(RoiInterest, SingleScaleDistinctnessIsEq3OverTheWholeRow) {
    // The K nearest are found among the values under a sampled threshold (rows of 512 or more):
    // the result must be Eq. 3 over every other vertex, nth_element and all, bit for bit.
    TriangleMesh m = displacedSphere(3, [](Vec3f p) { return 1 + bump(p, {0, 1, 0}, 0.3f, 0.3f) + bump(p, {1, 0, 0}, 0.2f, 0.2f); });
    ASSERT_GE(m.positions.size(), 512u);
    const auto normals = areaWeightedNormals(m);
    const DistanceMatrix geo = allPairsGeodesics(m);
    RoiOptions o;
    const std::vector<float> got = singleScaleDistinctness(m, normals, geo, o);
    SpinImageOptions spin;
    spin.bins = o.spinBins, spin.binSize = medianEdgeLength(m), spin.smoothing = o.spinSmoothing;
    spin.samplesPerVertex = o.spinSamplesPerVertex;
    const auto images = spinImages(m, normals, spin);
    const size_t n = m.positions.size(), bins2 = size_t(o.spinBins * o.spinBins);
    std::vector<std::vector<float>> e(n);
    for (size_t i = 0; i < n; ++i) e[i] = diffusionEmbedding(images.data() + i * bins2, o.spinBins, {o.diffusionLevels, o.diffusionSigma});
    const size_t k = size_t(std::lround(o.neighbourFraction * float(n)));
    size_t differing = 0;
    for (size_t i = 0; i < n; ++i) {
        std::vector<float> others;
        for (size_t j = 0; j < n; ++j)
            if (j != i)
                others.push_back(l1Distance(e[i].data(), e[j].data(), e[i].size()) / (1 + o.geodesicWeight * geo(i, j)));
        std::nth_element(others.begin(), others.begin() + std::ptrdiff_t(k - 1), others.end());
        double sum = 0;
        for (size_t q = 0; q < k; ++q) sum += others[q];
        differing += got[i] != float(1 - std::exp(-sum / double(k)));
    }
    EXPECT_EQ(differing, 0u);
}

TEST(RoiSurfaceMap, SliversKeepTheirTiesWhateverTheHint) {
    // A sliver (triangle 0, 1e5 times longer than high) shares corner b with a plain triangle
    // (1). At b both are at distance 0: the lowest index must win with and without a hint, and
    // the plane test must not reject the sliver on its rounding.
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(-1, 1);
    size_t wrong = 0;
    for (int trial = 0; trial < 500; ++trial) {
        const Vec3f a{u(rng), u(rng), u(rng)};
        const Vec3f along = normalizedOr(Vec3f{u(rng), u(rng), u(rng)}, {1, 0, 0});
        const Vec3f side = normalizedOr(cross(along, Vec3f{u(rng), u(rng), u(rng)}), {0, 1, 0});
        const Vec3f b = a + along * 0.05f, c = a + along * 0.025f + side * 5e-7f;
        TriangleMesh m;
        m.positions = {a, b, c, b + side * 0.05f, b + along * 0.05f};
        m.triangles = {{0, 1, 2}, {1, 4, 3}};
        SurfaceLocator loc(m);
        wrong += loc.closest(b, 1).triangle != 0;
        wrong += loc.closest(b).triangle != 0;
    }
    EXPECT_EQ(wrong, 0u);
}

namespace {

/// The upper half of an icosphere: an open shell whose rim (y = 0) is one long boundary loop,
/// with a bump at the pole.
TriangleMesh openHemisphereWithBump() {
    TriangleMesh sphere = displacedSphere(4, [](Vec3f p) { return 1 + bump(p, {0, 1, 0}, 0.25f, 0.25f); });
    TriangleMesh m;
    m.positions = sphere.positions;
    for (const auto& t : sphere.triangles)
        if (sphere.positions[t[0]].y + sphere.positions[t[1]].y + sphere.positions[t[2]].y > 0) m.triangles.push_back(t);
    return m;
}

}  // namespace

TEST(RoiInterest, AnOpenRimIsNoFeature) {
    TriangleMesh m = openHemisphereWithBump();
    RoiResult r = computeRoiOnMesh(m);
    RoiOptions paper;
    paper.cutFade = 0;
    RoiResult unfaded = computeRoiOnMesh(m, paper);
    std::vector<float> rim, rimUnfaded, pole;
    for (size_t v = 0; v < m.positions.size(); ++v) {
        const Vec3f p = m.positions[v];
        if (std::fabs(p.y) < 1e-4f && length(p) > 0.5f) rim.push_back(r.distinctness[v]), rimUnfaded.push_back(unfaded.distinctness[v]);
        if (p.y > 1.1f) pole.push_back(r.interest[v]);
    }
    ASSERT_GT(rim.size(), 20u);
    ASSERT_FALSE(pole.empty());
    // On the rim itself nothing is left of the rim's distinctness (the paper's is high there).
    for (float d : rim) EXPECT_EQ(d, 0.f);
    EXPECT_GT(*std::max_element(rimUnfaded.begin(), rimUnfaded.end()), 0.3f);
    // The bump is what is interesting: above every rim vertex's interest.
    std::vector<float> rimInterest;
    for (size_t v = 0; v < m.positions.size(); ++v)
        if (std::fabs(m.positions[v].y) < 1e-4f) rimInterest.push_back(r.interest[v]);
    EXPECT_GT(*std::min_element(pole.begin(), pole.end()), *std::max_element(rimInterest.begin(), rimInterest.end()));
}

TEST(RoiInterest, AClosedSurfaceHasNoCutsToFade) {
    TriangleMesh m = displacedSphere(3, [](Vec3f p) { return 1 + bump(p, {0, 1, 0}, 0.25f, 0.25f); });
    RoiOptions paper;
    paper.cutFade = 0;
    EXPECT_EQ(computeRoiOnMesh(m).interest, computeRoiOnMesh(m, paper).interest);
}

namespace {

/// A scene of one sphere with a bump at +Y, painted `base` everywhere and `patch` within
/// `patchAngle` of +X (vertex colours, linear).
Scene paintedSphere(Vec4f base, Vec4f patch, float patchAngle) {
    TriangleMesh m = displacedSphere(4, [](Vec3f p) { return 1 + bump(p, {0, 1, 0}, 0.25f, 0.25f); });
    Primitive prim;
    prim.positions = m.positions;
    prim.triangles = m.triangles;
    prim.material = 0;
    for (Vec3f p : m.positions) prim.colors.push_back(angleTo({1, 0, 0}, p) < patchAngle ? patch : base);
    Scene scene;
    scene.format = ModelFormat::Obj;
    scene.materials.emplace_back();
    scene.meshes.push_back({"sphere", {prim}});
    scene.instances.push_back({0, Mat4f{}, false});
    return scene;
}

}  // namespace

TEST(RoiAppearance, AnUnpaintedModelGetsExactlyTheGeometricInterest) {
    Scene scene = paintedSphere({0.8f, 0.8f, 0.8f, 1}, {0.8f, 0.8f, 0.8f, 1}, 0.4f);
    Surface s = prepare(scene);
    RoiOptions o;
    o.maxWorkingVertices = 800;
    const PaintSamples paint = samplePaint(scene, o.appearance);
    EXPECT_TRUE(paint.empty());
    EXPECT_EQ(computeRoi(s, paint, o).interest, computeRoi(s, o).interest);
}

TEST(RoiAppearance, APaintedPatchIsInTheTopInterest) {
    // A red label on a grey sphere, away from the bump: the label is where a person looks.
    Scene scene = paintedSphere({0.5f, 0.5f, 0.5f, 1}, {0.8f, 0.05f, 0.05f, 1}, 0.35f);
    Surface s = prepare(scene);
    RoiOptions o;
    o.maxWorkingVertices = 800;
    const PaintSamples paint = samplePaint(scene, o.appearance);
    ASSERT_FALSE(paint.empty());
    RoiResult r = computeRoi(s, paint, o);
    ASSERT_EQ(r.appearance.size(), s.mesh.positions.size());
    std::vector<float> sorted = r.interest;
    std::sort(sorted.begin(), sorted.end());
    const float top = sorted[size_t(0.9 * double(sorted.size()))];
    for (size_t v = 0; v < s.mesh.positions.size(); ++v) {
        const float angle = angleTo({1, 0, 0}, s.mesh.positions[v]);
        if (angle < 0.2f) {
            EXPECT_GE(r.interest[v], top) << v;  // the middle of the label
        }
        if (angle > 0.8f && angleTo({0, 1, 0}, s.mesh.positions[v]) > 0.8f) {
            EXPECT_LT(r.appearance[v], 0.2f) << v;  // plain grey, far from both
        }
    }
}

TEST(RoiAppearance, OklabOfWhiteAndBlack) {
    const Vec3f white = linearToOklab({1, 1, 1}), black = linearToOklab({0, 0, 0});
    EXPECT_NEAR(white.x, 1.f, 1e-3f);
    EXPECT_NEAR(white.y, 0.f, 1e-3f);
    EXPECT_NEAR(white.z, 0.f, 1e-3f);
    EXPECT_EQ(black.x, 0.f);
}
