// Viewpoint selection (§4): known answers on meshes built in code.
#include "mesh_builders.hpp"

#include "vantage/engine/core/error.hpp"
#include "vantage/engine/roi/roi.hpp"
#include "vantage/engine/views/symmetry.hpp"
#include "vantage/engine/views/views.hpp"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>

using namespace vantage::engine;
using namespace vantage::test;

namespace {

constexpr float kDeg = 3.14159265f / 180;

Sphere boundOf(const TriangleMesh& m) { return minimalBoundingSphere(m.positions); }

ViewResult viewsOf(const TriangleMesh& m, const std::vector<float>& interest, const ViewOptions& o = {}) {
    return selectViews(m, boundOf(m), m, interest, o);
}

/// Interest = the displacement of the given bumps, normalised to [0, 1]: what the ROI stage
/// finds on such a sphere, without its noise, so the tests speak of §4 alone.
std::vector<float> bumpInterest(const TriangleMesh& m, const std::vector<Vec3f>& axes, float width) {
    std::vector<float> v(m.positions.size(), 0.f);
    for (size_t i = 0; i < v.size(); ++i)
        for (Vec3f a : axes) v[i] = std::max(v[i], bump(m.positions[i], a, 1, width));
    return v;
}

/// A grid of n × n quads spanning origin + [0,1]·u + [0,1]·v, facing u × v.
void addGrid(TriangleMesh& m, Vec3f origin, Vec3f u, Vec3f v, int n, const std::function<float(Vec3f)>& lift = {}) {
    const auto base = uint32_t(m.positions.size());
    Vec3f normal = normalizedOr(cross(u, v), {});
    for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) {
            Vec3f p = origin + u * (float(i) / float(n)) + v * (float(j) / float(n));
            m.positions.push_back(lift ? p + normal * lift(p) : p);
        }
    auto at = [&](int i, int j) { return base + uint32_t(j * (n + 1) + i); };
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            m.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
            m.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
        }
}

/// A deep, open-topped box (x, z in [-1, 1], y in [0, 4]), its surfaces facing inwards, with a
/// bump in the middle of the floor.
TriangleMesh deepCup() {
    TriangleMesh m;
    addGrid(m, {-1, 0, -1}, {0, 0, 2}, {2, 0, 0}, 24, [](Vec3f p) { return 0.3f * std::exp(-(p.x * p.x + p.z * p.z) / 0.08f); });
    addGrid(m, {-1, 0, -1}, {2, 0, 0}, {0, 4, 0}, 12);   // z = -1, facing +z
    addGrid(m, {1, 0, 1}, {-2, 0, 0}, {0, 4, 0}, 12);    // z = +1, facing -z
    addGrid(m, {-1, 0, 1}, {0, 0, -2}, {0, 4, 0}, 12);   // x = -1, facing +x
    addGrid(m, {1, 0, -1}, {0, 0, 2}, {0, 4, 0}, 12);    // x = +1, facing -x
    return m;
}

Vec3f rotate(Vec3f p, Vec3f axis, float angle) {  // Rodrigues
    axis = normalizedOr(axis, {0, 1, 0});
    return p * std::cos(angle) + cross(axis, p) * std::sin(angle) + axis * (dot(axis, p) * (1 - std::cos(angle)));
}

Vec3f reflect(Vec3f d, Vec3f n) { return d - n * (2 * dot(d, n)); }

}  // namespace

TEST(Views, CandidatesAreUniformUnitDirections) {
    auto dirs = fibonacciDirections(200, {0, 1, 0});
    ASSERT_EQ(dirs.size(), 200u);
    Vec3f mean{};
    for (Vec3f d : dirs) {
        EXPECT_NEAR(length(d), 1.f, 1e-5f);
        mean += d;
    }
    EXPECT_LT(length(mean) / 200, 0.01f);
    // Every direction has a neighbour within about the mean spacing, none closer than half of it.
    const float spacing = std::sqrt(4 * 3.14159265f / 200);
    for (size_t i = 0; i < dirs.size(); ++i) {
        float nearest = 10;
        for (size_t j = 0; j < dirs.size(); ++j)
            if (j != i) nearest = std::min(nearest, angleTo(dirs[i], dirs[j]));
        EXPECT_GT(nearest, 0.5f * spacing);
        EXPECT_LT(nearest, 1.5f * spacing);
    }
}

TEST(Views, FirstViewLooksAtTheOnlyBump) {
    const Vec3f axis = normalizedOr(Vec3f{0.5f, 0.3f, 0.8f}, {});
    TriangleMesh m = displacedSphere(4, [&](Vec3f p) { return 1 + bump(p, axis, 0.35f, 0.2f); });
    // The interest the ROI stage computes, end to end.
    RoiResult roi = computeRoiOnMesh(m);
    ViewResult r = viewsOf(m, roi.interest);
    ASSERT_FALSE(r.views.empty());
    EXPECT_LE(angleTo(axis, r.views[0].direction), 10 * kDeg) << r.views[0].azimuthDeg << " " << r.views[0].elevationDeg;
    EXPECT_NEAR(length(r.views[0].position - r.center), 2 * r.radius, 1e-3f * r.radius);
}

TEST(Views, TwoDifferentBumpsOnOppositeSidesGetOneViewEach) {
    const Vec3f a = normalizedOr(Vec3f{1, 0.05f, 0.3f}, {});
    const Vec3f b = a * -1.f;
    TriangleMesh m = displacedSphere(4, [&](Vec3f p) { return 1 + bump(p, a, 0.35f, 0.2f) + bump(p, b, 0.25f, 0.12f); });
    ViewResult r = viewsOf(m, bumpInterest(m, {a, b}, 0.25f));
    ASSERT_GE(r.views.size(), 2u);
    // Either may come first (they carry the same interest); one view each.
    const bool aFirst = angleTo(a, r.views[0].direction) < angleTo(b, r.views[0].direction);
    EXPECT_LE(angleTo(aFirst ? a : b, r.views[0].direction), 15 * kDeg);
    EXPECT_LE(angleTo(aFirst ? b : a, r.views[1].direction), 15 * kDeg);
}

TEST(Views, ABumpInADeepCupIsSeenOnlyFromAboveTheOpening) {
    TriangleMesh cup = deepCup();
    std::vector<float> interest(cup.positions.size(), 0.f);
    std::vector<size_t> onBump;
    for (size_t i = 0; i < cup.positions.size(); ++i)
        if (cup.positions[i].y > 0.05f && cup.positions[i].y < 0.5f && std::fabs(cup.positions[i].x) < 0.9f &&
            std::fabs(cup.positions[i].z) < 0.9f)
            interest[i] = 1, onBump.push_back(i);
    ASSERT_GT(onBump.size(), 10u);

    Occluder occluder(cup);
    const Sphere s = boundOf(cup);
    const auto normals = areaWeightedNormals(cup);
    auto seen = [&](float elevationDeg) {
        Vec3f d{std::cos(elevationDeg * kDeg) * 0.6f, std::sin(elevationDeg * kDeg), std::cos(elevationDeg * kDeg) * 0.8f};
        auto w = occluder.weights(s.center + d * (2 * s.radius), cup.positions, normals, 1e-3f * s.radius);
        double sum = 0;
        for (size_t i : onBump) sum += w[i];
        return sum;
    };
    EXPECT_EQ(seen(0), 0.0);  // the walls hide it
    EXPECT_EQ(seen(30), 0.0);
    EXPECT_GT(seen(85), 0.5 * double(onBump.size()));

    ViewResult r = viewsOf(cup, interest);
    ASSERT_FALSE(r.views.empty());
    EXPECT_GT(r.views[0].elevationDeg, 65.f);
}

TEST(Views, ASymmetryPlaneIsFoundAndNoTwoViewsMirrorEachOther) {
    // Two identical bumps mirrored in x = 0 and a different one on that plane, so x = 0 is the
    // only symmetry; the whole shape turned so the plane is not an axis plane.
    const Vec3f left = normalizedOr(Vec3f{-0.9f, 0.3f, 0.3f}, {}), right = normalizedOr(Vec3f{0.9f, 0.3f, 0.3f}, {});
    const Vec3f back = normalizedOr(Vec3f{0, -0.3f, -1}, {});
    TriangleMesh m = displacedSphere(4, [&](Vec3f p) {
        return 1 + bump(p, left, 0.3f, 0.18f) + bump(p, right, 0.3f, 0.18f) + bump(p, back, 0.2f, 0.3f);
    });
    std::vector<float> interest = bumpInterest(m, {left, right}, 0.25f);
    const Vec3f turnAxis{0.3f, 1, 0.2f};
    const float turn = 25 * kDeg;
    for (Vec3f& p : m.positions) p = rotate(p, turnAxis, turn);
    const Vec3f trueNormal = rotate({1, 0, 0}, turnAxis, turn);

    ViewResult r = viewsOf(m, interest);
    ASSERT_EQ(r.symmetryPlanes.size(), 1u);
    EXPECT_LE(std::acos(std::min(1.f, std::fabs(dot(r.symmetryPlanes[0].normal, trueNormal)))), 2 * kDeg);
    EXPECT_NEAR(r.symmetryPlanes[0].offset, 0.f, 0.02f);
    auto mirrorPairs = [&](const ViewResult& v) {
        int pairs = 0;
        for (size_t i = 0; i < v.views.size(); ++i)
            for (size_t j = i + 1; j < v.views.size(); ++j)
                pairs += angleTo(reflect(v.views[i].direction, trueNormal), v.views[j].direction) < 15 * kDeg;
        return pairs;
    };
    EXPECT_EQ(mirrorPairs(r), 0);
    const Vec3f kept = r.symmetryPlanes[0].normal;  // oriented towards the viewer's side
    for (const View& v : r.views) EXPECT_GT(dot(v.direction, kept), -0.035f);
    // The paper's way, zeroing the far side, gives no mirror pair either.
    ViewOptions paper;
    paper.symmetry.handling = SymmetryHandling::ZeroFarSide;
    ViewResult zeroed = viewsOf(m, interest, paper);
    EXPECT_EQ(mirrorPairs(zeroed), 0);
    for (const View& v : zeroed.views) EXPECT_GT(dot(v.direction, kept), -0.035f);
    // Without the symmetry step the two bumps get a view each: mirror images.
    ViewOptions o;
    o.symmetry.enabled = false;
    EXPECT_GE(mirrorPairs(viewsOf(m, interest, o)), 1);
}

TEST(Views, AnAsymmetricShapeHasNoSymmetryPlane) {
    TriangleMesh m = displacedSphere(4, [&](Vec3f p) {
        return 1 + bump(p, normalizedOr(Vec3f{1, 0.2f, 0.1f}, {}), 0.3f, 0.2f) +
               bump(p, normalizedOr(Vec3f{-0.2f, 0.9f, 0.4f}, {}), 0.2f, 0.15f) +
               bump(p, normalizedOr(Vec3f{-0.5f, -0.5f, -0.7f}, {}), 0.25f, 0.25f);
    });
    EXPECT_TRUE(detectSymmetryPlanes(m, boundOf(m).radius).empty());
}

TEST(Views, RefinementNeverLowersAViewAndTheStoppingRulesHold) {
    const Vec3f a = normalizedOr(Vec3f{0.7f, 0.4f, 0.6f}, {});
    TriangleMesh m = displacedSphere(4, [&](Vec3f p) { return 1 + bump(p, a, 0.3f, 0.25f) + bump(p, a * -1.f, 0.2f, 0.3f); });
    RoiResult roi = computeRoiOnMesh(m);
    for (int maxViews : {1, 2, 4}) {
        ViewOptions o;
        o.maxViews = maxViews;
        ViewResult r = viewsOf(m, roi.interest, o);
        ASSERT_GE(r.views.size(), 1u);
        ASSERT_LE(int(r.views.size()), maxViews);
        float before = 0;
        for (size_t i = 0; i < r.views.size(); ++i) {
            const View& v = r.views[i];
            EXPECT_GE(v.interestGain, v.candidateGain);
            if (i > 0) {
                EXPECT_GT(v.candidateGain, o.gainStop);  // rule 2 did not hold yet
            }
            if (i + 1 < r.views.size()) before += v.interestGain;
            EXPECT_GE(v.elevationDeg, o.minElevationDeg - 1e-3f);
        }
        EXPECT_LT(before, o.coverageStop);  // rule 1 did not hold before the last view
        EXPECT_NEAR(r.coveredInterest, before + r.views.back().interestGain, 1e-4f);
    }
}

TEST(Views, TheElevationFloorKeepsCamerasAboveItUnlessOpened) {
    const Vec3f down{0, -1, 0};
    TriangleMesh m = displacedSphere(4, [&](Vec3f p) { return 1 + bump(p, down, 0.3f, 0.2f); });
    std::vector<float> interest = bumpInterest(m, {down}, 0.25f);
    ViewOptions o;
    o.symmetry.enabled = false;
    for (const View& v : viewsOf(m, interest, o).views) EXPECT_GE(v.elevationDeg, -10.001f);
    o.minElevationDeg = -90;
    ViewResult open = viewsOf(m, interest, o);
    EXPECT_LE(angleTo(down, open.views[0].direction), 10 * kDeg);
    EXPECT_NEAR(open.views[0].elevationDeg, -90.f, 10.f);
}

TEST(Views, AnglesAreReadFromUpAndFront) {
    const Vec3f axis{1, 0, 0};  // +X: azimuth 90°, elevation 0
    TriangleMesh m = displacedSphere(4, [&](Vec3f p) { return 1 + bump(p, axis, 0.3f, 0.2f); });
    ViewOptions o;
    o.symmetry.enabled = false;
    o.cameraPrior = false;  // the paper's selection: the view straight at the bump
    ViewResult r = viewsOf(m, bumpInterest(m, {axis}, 0.2f), o);
    EXPECT_NEAR(r.views[0].azimuthDeg, 90.f, 5.f);
    EXPECT_NEAR(r.views[0].elevationDeg, 0.f, 5.f);
}

TEST(Views, DeterministicAndIndependentOfTheThreadCount) {
    const Vec3f a = normalizedOr(Vec3f{0.2f, 0.5f, 0.8f}, {});
    TriangleMesh m = displacedSphere(4, [&](Vec3f p) { return 1 + bump(p, a, 0.3f, 0.2f) + bump(p, a * -1.f, 0.1f, 0.4f); });
    std::vector<float> interest = bumpInterest(m, {a, a * -1.f}, 0.3f);
    ViewResult many = viewsOf(m, interest), again = viewsOf(m, interest), one;
    {
        tbb::global_control single(tbb::global_control::max_allowed_parallelism, 1);
        one = viewsOf(m, interest);
    }
    for (const ViewResult* other : {&again, &one}) {
        ASSERT_EQ(many.views.size(), other->views.size());
        for (size_t i = 0; i < many.views.size(); ++i) {
            EXPECT_EQ(many.views[i].direction, other->views[i].direction);
            EXPECT_EQ(many.views[i].score, other->views[i].score);
        }
        ASSERT_EQ(many.symmetryPlanes.size(), other->symmetryPlanes.size());
        for (size_t i = 0; i < many.symmetryPlanes.size(); ++i)
            EXPECT_EQ(many.symmetryPlanes[i].normal, other->symmetryPlanes[i].normal);
    }
}

TEST(Views, NoInterestAnywhereStillGivesAView) {
    TriangleMesh m = icosphere(3);
    ViewResult r = viewsOf(m, std::vector<float>(m.positions.size(), 0.f));
    ASSERT_GE(r.views.size(), 1u);
    EXPECT_NEAR(length(r.views[0].direction), 1.f, 1e-5f);
}

TEST(Views, BadOptionsAreRejected) {
    TriangleMesh m = icosphere(1);
    std::vector<float> interest(m.positions.size(), 1.f);
    ViewOptions o;
    o.minElevationDeg = 30, o.maxElevationDeg = 10;
    EXPECT_THROW(viewsOf(m, interest, o), Error);
    o = {};
    o.maxViews = 0;
    EXPECT_THROW(viewsOf(m, interest, o), Error);
    EXPECT_THROW(viewsOf(m, std::vector<float>(3, 1.f)), Error);
}

TEST(Views, ASphereWoundInwardsIsSeenLikeOneWoundOutwards) {
    const Vec3f axis = normalizedOr(Vec3f{0.4f, 0.3f, 0.9f}, {});
    TriangleMesh m = displacedSphere(4, [&](Vec3f p) { return 1 + bump(p, axis, 0.3f, 0.2f); });
    std::vector<float> interest = bumpInterest(m, {axis}, 0.25f);
    ViewOptions o;
    o.symmetry.enabled = false;
    ViewResult out = viewsOf(m, interest, o);
    for (auto& t : m.triangles) std::swap(t[1], t[2]);
    ViewResult in = viewsOf(m, interest, o);
    ASSERT_FALSE(in.views.empty());
    EXPECT_LE(angleTo(axis, in.views[0].direction), 10 * kDeg);
    EXPECT_NEAR(in.views[0].interestGain, out.views[0].interestGain, 0.02f);
}

namespace {

/// `part` scaled per axis and moved, appended to `m`.
void appendScaled(TriangleMesh& m, const TriangleMesh& part, Vec3f scale, Vec3f offset) {
    const auto base = uint32_t(m.positions.size());
    for (Vec3f p : part.positions) m.positions.push_back({p.x * scale.x + offset.x, p.y * scale.y + offset.y, p.z * scale.z + offset.z});
    for (auto t : part.triangles) m.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
}

/// A four-legged animal standing on +Z (the up of CAD and 3D-printing files), its length along
/// X with the head at +X, left and right along Y: bilaterally symmetric in y = 0. Rounded
/// body and head, so that it stands on its feet and nowhere else.
TriangleMesh zUpAnimal() {
    const TriangleMesh ball = icosphere(3);
    TriangleMesh m;
    appendScaled(m, ball, {1.2f, 0.45f, 0.45f}, {0, 0, 1.3f});        // body
    appendScaled(m, ball, {0.35f, 0.28f, 0.3f}, {1.35f, 0, 1.95f});   // head, raised at the front
    for (float x : {-0.8f, 0.8f})
        for (float y : {-0.3f, 0.3f}) appendScaled(m, ball, {0.1f, 0.1f, 0.55f}, {x, y, 0.55f});  // legs
    return m;
}

}  // namespace

TEST(Views, TheFirstViewComesFromThePhotographersBand) {
    // One bump on the horizon: the paper's best view looks straight at it (elevation 0); the
    // camera prior takes it from above the horizon, still facing the bump.
    const Vec3f axis{1, 0, 0};
    TriangleMesh m = displacedSphere(4, [&](Vec3f p) { return 1 + bump(p, axis, 0.3f, 0.2f); });
    ViewOptions o;
    o.symmetry.enabled = false;
    ViewResult r = viewsOf(m, bumpInterest(m, {axis}, 0.2f), o);
    ASSERT_FALSE(r.views.empty());
    EXPECT_GE(r.views[0].elevationDeg, o.priorMinElevationDeg - 0.01f);
    EXPECT_LE(r.views[0].elevationDeg, o.priorMaxElevationDeg + 0.01f);
    EXPECT_NEAR(r.views[0].azimuthDeg, 90.f, 10.f);
    // A bump seen only from below: the prior gives way (what the band sees is too little), and
    // the floor still holds.
    const Vec3f down = normalizedOr(Vec3f{0.3f, -1, 0.1f}, {});
    TriangleMesh low = displacedSphere(4, [&](Vec3f p) { return 1 + bump(p, down, 0.3f, 0.2f); });
    o.minElevationDeg = -90;
    ViewResult under = viewsOf(low, bumpInterest(low, {down}, 0.2f), o);
    EXPECT_LE(angleTo(down, under.views[0].direction), 15 * kDeg);
}

TEST(Views, ASymmetricFigureIsSeenFromItsFacesSide) {
    // The animal standing on +Y (the file already as it stands), its face at +X: interest on the
    // eyes and the muzzle, a plain rump. The front is the end of the symmetry plane's horizontal
    // axis the interest leans to, and the first view faces it from the band.
    TriangleMesh m = zUpAnimal();
    for (Vec3f& p : m.positions) p = {p.x, p.z, -p.y};  // Z up → Y up, the head still at +X
    std::vector<float> interest(m.positions.size(), 0.f);
    for (size_t i = 0; i < m.positions.size(); ++i) {
        const Vec3f p = m.positions[i];
        if (p.x > 1.45f) interest[i] = 1;                       // the muzzle
        if (p.x < -1.1f) interest[i] = 0.3f;                    // the rump: something, less
    }
    ViewResult r = viewsOf(m, interest);
    ASSERT_TRUE(r.hasFront);
    EXPECT_GT(r.front.x, 0.95f);
    ASSERT_FALSE(r.views.empty());
    const Vec3f d = r.views[0].direction;
    const float horizontal = std::atan2(std::fabs(d.z), d.x) / kDeg;  // from +X, either side
    EXPECT_LE(horizontal, 60.f) << r.views[0].azimuthDeg;
    EXPECT_GE(r.views[0].elevationDeg, 9.99f);
}

TEST(Views, BothEndsWorthShowingTurnTheFirstViewTowardsTheProfile) {
    // A pot standing on +Y, symmetric about z = 0: a knob at +X (a spout) and one at -X (a
    // handle), each seen from all round. With a plain handle, every view of the front half shows
    // the spout alike, and the first view keeps to the three-quarter front. With a handle nearly
    // as interesting, a three-quarter view hides it behind the pot and the profile shows both:
    // the first view turns on past the three-quarter front, but not to the back half.
    const TriangleMesh ball = icosphere(3);
    TriangleMesh m;
    appendScaled(m, ball, {1, 0.8f, 0.8f}, {0, 0, 0});                 // the pot
    appendScaled(m, ball, {0.22f, 0.22f, 0.22f}, {1.4f, 0.35f, 0});    // the spout
    appendScaled(m, ball, {0.15f, 0.35f, 0.1f}, {-1.15f, 0, 0});      // the handle
    const size_t potEnd = ball.positions.size(), spoutEnd = 2 * potEnd;
    auto firstFromFront = [&](float handle, float pull) {
        std::vector<float> interest(m.positions.size(), 0.f);
        for (size_t i = potEnd; i < m.positions.size(); ++i) interest[i] = i < spoutEnd ? 1.f : handle;
        ViewOptions o;
        o.priorProfilePull = pull;
        const ViewResult r = viewsOf(m, interest, o);
        EXPECT_TRUE(r.hasFront && r.front.x > 0.95f) << r.front.x;
        const Vec3f d = r.views.at(0).direction;
        return std::atan2(std::fabs(d.z), d.x) / kDeg;  // from +X, either side
    };
    const float plainHandle = firstFromFront(0.05f, 0.5f);
    EXPECT_LE(plainHandle, 55.f);  // the three-quarter front (45°), give or take the refinement
    const float bothEnds = firstFromFront(0.8f, 0.5f);
    EXPECT_GT(bothEnds, plainHandle + 10.f);
    EXPECT_GT(bothEnds, 60.f);
    EXPECT_LE(bothEnds, 90.f + 1e-3f);
    // Without the pull the profile is taken whenever it shows more; at full pull it counts for
    // nothing, and the view stays nearer the three-quarter front.
    EXPECT_GE(firstFromFront(0.8f, 0.f), bothEnds - 1e-3f);
    EXPECT_LE(firstFromFront(0.8f, 1.f), bothEnds + 1e-3f);
}

TEST(Views, AZUpFileIsStoodOnItsFeetWhenTheConventionCannotStand) {
    TriangleMesh m = zUpAnimal();
    std::vector<float> interest(m.positions.size(), 0.f);
    for (size_t i = 0; i < m.positions.size(); ++i) interest[i] = m.positions[i].x > 1.45f ? 1.f : 0.05f;
    ViewOptions o;
    o.up = {0, 1, 0};  // OBJ's convention: lying on its side, its symmetry plane flat
    o.estimateUp = true;
    ViewResult r = viewsOf(m, interest, o);
    EXPECT_EQ(r.upEstimate.source, UpSource::Estimated);
    EXPECT_GT(dot(r.up, Vec3f{0, 0, 1}), 0.99f) << r.up.x << " " << r.up.y << " " << r.up.z;
    EXPECT_GT(r.upEstimate.confidence, o.upright.minConfidence);
    for (const View& v : r.views) EXPECT_GE(v.elevationDeg, o.minElevationDeg - 1e-3f);
    // The same file told its up keeps it; a glTF-like fixed up is never overturned.
    o.estimateUp = false;
    EXPECT_EQ(viewsOf(m, interest, o).upEstimate.source, UpSource::Format);
    o.up = {0, 0, 1};
    o.estimateUp = true;
    ViewResult kept = viewsOf(m, interest, o);
    EXPECT_EQ(kept.upEstimate.source, UpSource::Format);
    EXPECT_GT(dot(kept.up, Vec3f{0, 0, 1}), 0.999f);
}

TEST(Views, ASphereKeepsItsConventionWithNoConfidence) {
    TriangleMesh m = icosphere(3);
    ViewOptions o;
    o.estimateUp = true;
    ViewResult r = viewsOf(m, std::vector<float>(m.positions.size(), 1.f), o);
    EXPECT_EQ(r.upEstimate.source, UpSource::Format);
    EXPECT_GT(r.up.y, 0.999f);
}

TEST(Views, AModelSetDownTiltedRocksOntoTheHullFaceBelowIt) {
    // The unit cube (radius √3/2) set down with its up tilted 10° about Z: the lowest points are
    // one edge, which its centre does not stand over; the face below it is y = −½, 10° from the
    // up, and holds the centre ½ from each edge. Tilted 50°, the vertical through the centre
    // leaves by the face x = ½ instead, 40° from the up.
    const TriangleMesh m = cube(2);
    const Hull hull = convexHull(m.positions);
    std::vector<Vec3f> points;
    for (uint32_t v : hull.vertices) points.push_back(m.positions[v]);
    const float radius = std::sqrt(3.f) / 2, tol = 0.02f;
    auto tilted = [](float deg) { return Vec3f{-std::sin(deg * kDeg), std::cos(deg * kDeg), 0}; };
    EXPECT_LT(stabilityMargin(points, {}, tilted(10), radius, tol), 0.f);
    const Resting rest = restingFace(hull, points, {}, tilted(10), radius, tol);
    EXPECT_NEAR(rest.tiltDeg, 10.f, 0.01f);
    EXPECT_NEAR(rest.margin, 0.5f / radius, 1e-4f);
    EXPECT_NEAR(restingFace(hull, points, {}, tilted(50), radius, tol).tiltDeg, 40.f, 0.01f);
}

TEST(Views, AConventionThatWouldToppleIsOverturnedWhateverTheConfidence) {
    ViewOptions o;
    o.estimateUp = true;
    // A 1 × 4 × 1 post told an up 40° from its length: its centre projects 0.43 R beyond its
    // lowest edge and the face below is 50° away, so it would fall over. Four of its six ways
    // to stand tie (confidence 0); any of them is better than falling.
    TriangleMesh post;
    appendScaled(post, cube(4), {1, 4, 1}, {});
    o.up = {-std::sin(40 * kDeg), std::cos(40 * kDeg), 0};
    ViewResult fallen = viewsOf(post, std::vector<float>(post.positions.size(), 1.f), o);
    EXPECT_EQ(fallen.upEstimate.source, UpSource::Estimated);
    EXPECT_GT(std::max({std::fabs(fallen.up.x), std::fabs(fallen.up.y), std::fabs(fallen.up.z)}), 0.999f);
    // A slab whose underside has one small foot near an edge: on its lowest points (the foot)
    // it would fall, but it rocks 1.6° onto the face from the foot to the far edge, which holds
    // it: the file's up does not topple (the usual confidence then decides).
    TriangleMesh slab;
    appendScaled(slab, cube(4), {4, 1, 4}, {0, 0.5f, 0});
    appendScaled(slab, cube(1), {0.3f, 0.1f, 0.3f}, {1.75f, -0.05f, 0});
    o.up = {0, 1, 0};
    ViewResult rocked = viewsOf(slab, std::vector<float>(slab.positions.size(), 1.f), o);
    ASSERT_FALSE(rocked.upEstimate.candidates.empty());
    int conventions = 0;
    for (const UpCandidate& c : rocked.upEstimate.candidates)
        if (c.up.y > 0.9999f) {
            ++conventions;
            EXPECT_LT(c.margin, -o.upright.toppleMargin);
            EXPECT_FALSE(c.topples);
            EXPECT_NEAR(c.tiltDeg, std::atan(0.1f / 3.6f) / kDeg, 0.2f);
        }
    EXPECT_EQ(conventions, 1);
}

TEST(Views, ABoxBalancedOnAnEdgeIsSetDownOnAFaceItsMirrorImagesBeingOnePose) {
    // A unit cube turned 45° about Z (as trimesh's OFF samples store it): with +Y up it is
    // balanced on an edge. Its three symmetry planes map +Z onto −Z, so standing on either is
    // one pose; the confidence is the lead over the next other pose, not over its mirror image
    // (which ties, and left the cube on its edge).
    TriangleMesh m = cube(4);
    const float c = std::cos(45 * kDeg), s = std::sin(45 * kDeg);
    for (Vec3f& p : m.positions) p = {c * p.x - s * p.y, s * p.x + c * p.y, p.z};
    ViewOptions o;
    o.estimateUp = true;
    ViewResult r = viewsOf(m, std::vector<float>(m.positions.size(), 1.f), o);
    ASSERT_GE(r.symmetryPlanes.size(), 2u);
    EXPECT_EQ(r.upEstimate.source, UpSource::Estimated);
    EXPECT_GE(r.upEstimate.confidence, o.upright.minConfidence);
    auto onAFace = [&](Vec3f u) {
        for (Vec3f n : {Vec3f{0, 0, 1}, Vec3f{c, s, 0}, Vec3f{-s, c, 0}})
            if (std::fabs(dot(u, n)) > 0.999f) return true;
        return false;
    };
    EXPECT_TRUE(onAFace(r.up)) << r.up.x << " " << r.up.y << " " << r.up.z;
    EXPECT_LT(dot(r.upEstimate.runnerUp, r.up), 0.999f);
    EXPECT_GT(dot(r.upEstimate.runnerUp, r.up), -0.999f) << "the runner-up is the best's mirror image";
    // Stored on a face, upright or upside down, the cube keeps the file's up: either is the pose.
    const TriangleMesh upright = cube(4);
    for (float sign : {1.f, -1.f}) {
        o.up = {0, sign, 0};
        ViewResult kept = viewsOf(upright, std::vector<float>(upright.positions.size(), 1.f), o);
        EXPECT_EQ(kept.upEstimate.source, UpSource::Format);
        EXPECT_GT(dot(kept.up, o.up), 0.999f);
    }
}

namespace {

/// A surface of revolution about +Y through the profile's (radius, height) points, `segments`
/// around; a profile point of radius 0 is one apex vertex, so an end with r > 0 stays open.
TriangleMesh lathe(const std::vector<std::pair<float, float>>& profile, int segments = 32) {
    TriangleMesh m;
    std::vector<std::vector<uint32_t>> rings;
    for (auto [r, y] : profile) {
        std::vector<uint32_t> ring;
        const int n = r > 0 ? segments : 1;
        for (int k = 0; k < n; ++k) {
            const float a = 2 * 3.14159265f * float(k) / float(segments);
            ring.push_back(uint32_t(m.positions.size()));
            m.positions.push_back({r * std::cos(a), y, r * std::sin(a)});
        }
        rings.push_back(ring);
    }
    for (size_t i = 0; i + 1 < rings.size(); ++i) {
        const auto &lo = rings[i], &hi = rings[i + 1];
        for (int k = 0; k < segments; ++k) {
            const int k1 = (k + 1) % segments;
            auto at = [&](const std::vector<uint32_t>& ring, int j) { return ring[ring.size() == 1 ? 0 : size_t(j)]; };
            if (lo.size() > 1) m.triangles.push_back({at(lo, k), at(hi, k), at(lo, k1)});
            if (hi.size() > 1) m.triangles.push_back({at(lo, k1), at(hi, k), at(hi, k1)});
        }
    }
    return m;
}

/// A head on a neck, cut flat at the neck's foot (y = 0) and open there: a bust's shape.
TriangleMesh cutNeckHead() {
    std::vector<std::pair<float, float>> profile{{0.3f, 0}, {0.3f, 0.3f}, {0.3f, 0.55f}};
    for (int k = 1; k <= 12; ++k) {  // the head: a circle of radius 0.8 about (0, 1.3), from its neck side over the top
        const float a = -1.18f + (3.14159265f / 2 + 1.18f) * float(k) / 12;
        profile.push_back({k == 12 ? 0.f : 0.8f * std::cos(a), 1.3f + 0.8f * std::sin(a)});
    }
    return lathe(profile);
}

UpEstimate upOf(const TriangleMesh& m, Vec3f convention) {
    ViewOptions o;
    o.up = convention;
    o.estimateUp = true;
    return viewsOf(m, std::vector<float>(m.positions.size(), 1.f), o).upEstimate;
}

}  // namespace

TEST(Views, AModelCutFlatStandsOnItsCut) {
    // The head on its neck, its cut open at y = 0. Stored Z-up and told OBJ's +Y (lying on its
    // back), it is stood on its cut; turned off the file's axes, too.
    TriangleMesh bust = cutNeckHead();
    for (Vec3f& p : bust.positions) p = {p.x, -p.z, p.y};  // Y up → Z up
    UpEstimate zUp = upOf(bust, {0, 1, 0});
    EXPECT_EQ(zUp.source, UpSource::Estimated);
    EXPECT_GT(zUp.up.z, 0.999f) << zUp.up.x << " " << zUp.up.y << " " << zUp.up.z;
    ASSERT_FALSE(zUp.candidates.empty());
    EXPECT_TRUE(zUp.candidates[0].cut);
    const float c = std::cos(35 * kDeg), s = std::sin(35 * kDeg);
    TriangleMesh turned = cutNeckHead();
    for (Vec3f& p : turned.positions) p = {c * p.x - s * p.y, s * p.x + c * p.y, p.z};  // about Z
    const UpEstimate off = upOf(turned, {0, 1, 0});
    EXPECT_GT(dot(off.up, Vec3f{-s, c, 0}), std::cos(2 * kDeg));
    // Stored as it stands, it keeps its up; the same head closed (no cut) has no cut candidate.
    EXPECT_GT(upOf(cutNeckHead(), {0, 1, 0}).up.y, 0.999f);
    std::vector<std::pair<float, float>> closed{{0, 0}, {0.3f, 0}, {0.3f, 0.55f}, {0.8f, 1.3f}, {0, 2.1f}};
    for (const UpCandidate& k : upOf(lathe(closed), {0, 1, 0}).candidates) EXPECT_FALSE(k.cut);
}

TEST(Views, ARimIsNoCutBase) {
    // Open at the top and standing as they should: a bowl (its centre lower below the rim than
    // the rim is wide), a cup (the rim is its widest), a vase with a narrow mouth (a flat foot
    // opposite). None is turned over onto its opening.
    std::vector<std::pair<float, float>> bowl;
    for (int k = 0; k <= 8; ++k) {
        const float a = 3.14159265f / 2 * float(k) / 8;  // from the rim down to the bottom
        bowl.push_back({k == 8 ? 0.f : std::cos(a), -std::sin(a)});
    }
    std::reverse(bowl.begin(), bowl.end());
    const std::vector<std::pair<float, float>> cup{{0, 0}, {0.5f, 0}, {0.5f, 0.7f}, {0.5f, 1.4f}};
    const std::vector<std::pair<float, float>> vase{{0, 0}, {0.5f, 0}, {0.7f, 0.6f}, {0.5f, 1.2f}, {0.3f, 1.6f}, {0.3f, 1.9f}};
    for (const auto& profile : {bowl, cup, vase}) {
        const UpEstimate e = upOf(lathe(profile), {0, 1, 0});
        EXPECT_GT(e.up.y, 0.999f) << e.up.x << " " << e.up.y << " " << e.up.z;
        for (const UpCandidate& k : e.candidates) EXPECT_FALSE(k.cut);
    }
}

TEST(Views, AFigureStandsOnItsFeet) {
    // The four-legged animal stored Z-up, its limb tips the four hooves and the muzzle: +Z puts
    // the four hooves on the ground, no other up more than two.
    const TriangleMesh m = zUpAnimal();
    const std::vector<Vec3f> tips{{-0.8f, -0.3f, 0}, {-0.8f, 0.3f, 0}, {0.8f, -0.3f, 0}, {0.8f, 0.3f, 0}, {1.7f, 0, 1.95f}};
    const std::vector<SymmetryPlane> planes;
    const std::vector<Vec3f> dirs = fibonacciDirections(50, {0, 1, 0});
    const std::vector<double> scores(dirs.size(), 1.0);
    const UprightInput in{m, boundOf(m).radius, planes, dirs, scores, &tips};
    int onFeet = 0;
    for (const UpCandidate& c : upCandidates(in, {0, 1, 0})) {
        if (c.up.z > 0.999f) EXPECT_EQ(c.feet, 4);
        else EXPECT_LE(c.feet, 2) << c.up.x << " " << c.up.y << " " << c.up.z;
        onFeet += c.onFeet;
        if (c.onFeet) {
            EXPECT_GT(c.up.z, 0.999f);
        }
    }
    EXPECT_EQ(onFeet, 1);
}

TEST(Views, FeetAndCutsOverturnTheConventionOnlyWhereTheRulesSay) {
    // The rule on candidates given by hand (best first): the convention +Y, a figure's feet on +Z.
    auto candidate = [](Vec3f up, float margin, bool onFeet, bool cut) {
        UpCandidate c;
        c.up = up, c.margin = c.standingMargin = margin, c.onFeet = onFeet, c.cut = cut, c.symmetric = true, c.score = 1;
        return c;
    };
    const Vec3f y{0, 1, 0}, z{0, 0, 1};
    const UprightOptions o;
    // Not standing, 90° from the stance (on its side): the feet overturn it at low confidence.
    EXPECT_TRUE(overturnsConvention({candidate(z, 0.2f, true, false), candidate(y, -0.8f, false, false)}, y, 0.1f, o));
    // Not standing, 30° from the stance (rearing): the stance posed, at any confidence; one that
    // would topple is overturned.
    const Vec3f reared{0, std::cos(30 * kDeg), std::sin(30 * kDeg)};
    EXPECT_FALSE(overturnsConvention({candidate(reared, 0.2f, true, false), candidate(y, -0.27f, false, false)}, y, 0.1f, o));
    EXPECT_FALSE(overturnsConvention({candidate(reared, 0.2f, true, false), candidate(y, -0.27f, false, false)}, y, 0.9f, o));
    UpCandidate falls = candidate(y, -0.5f, false, false);
    falls.topples = true;
    EXPECT_TRUE(overturnsConvention({candidate(reared, 0.2f, true, false), falls}, y, 0.1f, o));
    // Without feet the confidence rule decides.
    EXPECT_FALSE(overturnsConvention({candidate(reared, 0.2f, false, false), candidate(y, -0.27f, false, false)}, y, 0.1f, o));
    EXPECT_TRUE(overturnsConvention({candidate(reared, 0.2f, false, false), candidate(y, -0.27f, false, false)}, y, 0.3f, o));
    // Standing steadily: feet do not overturn it, a cut does, at any confidence.
    EXPECT_FALSE(overturnsConvention({candidate(z, 0.2f, true, false), candidate(y, 0.3f, false, false)}, y, 0.1f, o));
    // Nor does a steadier pose, however confident (a bowl on its foot is steadier on its rim).
    EXPECT_FALSE(overturnsConvention({candidate(z, 0.5f, false, false), candidate(y, 0.08f, false, false)}, y, 0.9f, o));
    // Standing, but outstood: the best scores twice the file's up or more (a penguin on its head),
    // at the usual confidence; under twice, or with a part's rule (standingLead 1), it stays.
    UpCandidate far = candidate(z, 0.5f, false, false), near = candidate(z, 0.5f, false, false);
    far.score = 2.1f, near.score = 1.8f;
    EXPECT_TRUE(overturnsConvention({far, candidate(y, 0.08f, false, false)}, y, 0.3f, o));
    EXPECT_FALSE(overturnsConvention({far, candidate(y, 0.08f, false, false)}, y, 0.2f, o));
    EXPECT_FALSE(overturnsConvention({near, candidate(y, 0.08f, false, false)}, y, 0.9f, o));
    UprightOptions part = o;
    part.standingLead = 1;
    EXPECT_FALSE(overturnsConvention({far, candidate(y, 0.08f, false, false)}, y, 0.9f, part));
    // Balanced on an edge (within supportTolerance of its support's border) is not standing.
    EXPECT_TRUE(overturnsConvention({candidate(z, 0.5f, false, false), candidate(y, 0.01f, false, false)}, y, 0.3f, o));
    EXPECT_TRUE(overturnsConvention({candidate(z, -0.05f, false, true), candidate(y, 0.3f, false, false)}, y, 0.f, o));
    // The convention on its own cut or feet stays.
    EXPECT_FALSE(overturnsConvention({candidate(z, 0.2f, true, false), candidate(y, -0.8f, false, true)}, y, 0.1f, o));
    // A file stored upside down rocks onto its back and would stay there: that ranks it among
    // the candidates, but it does not stand as stored, so the feet overturn it.
    UpCandidate onItsBack = candidate(y, -0.8f, false, false);
    onItsBack.rocks = true, onItsBack.standingMargin = 0.08f;
    ASSERT_TRUE(onItsBack.valid());
    EXPECT_TRUE(overturnsConvention({candidate(z, 0.2f, true, false), onItsBack}, y, 0.1f, o));
}

TEST(Views, AFigureIsStoodUpTallNotLaidOnItsBackUnlessItIsAPart) {
    // A 1 × 3 × 0.6 figure on a 1.4 × 0.2 × 1 plinth, stored lying on its back (+Z). Lying, it
    // is steadier (its centre further inside the support) but 1 / R tall; standing on the plinth
    // (+Y) it is 3.2 / R tall, and stood up it ranks first. Told it is a part with broad flat
    // faces, its height does not count and it lies on its broadest face, the steadiest.
    TriangleMesh m;
    appendScaled(m, cube(2), {1, 3, 0.6f}, {0, 1.7f, 0});
    appendScaled(m, cube(2), {1.4f, 0.2f, 1}, {0, 0.1f, 0});
    const std::vector<SymmetryPlane> planes;
    const std::vector<Vec3f> dirs = fibonacciDirections(100, {0, 1, 0});
    const std::vector<double> scores(dirs.size(), 1.0);
    const float radius = boundOf(m).radius;
    for (bool part : {false, true}) {
        const UprightInput in{m, radius, planes, dirs, scores, nullptr, part};
        const std::vector<UpCandidate> cs = upCandidates(in, {0, 0, 1});
        ASSERT_FALSE(cs.empty());
        for (const UpCandidate& c : cs) {  // the extent along each file axis
            const float extent = std::fabs(c.up.y) > 0.999f ? 3.2f : std::fabs(c.up.x) > 0.999f ? 1.4f : 1.f;
            EXPECT_NEAR(c.height, extent / radius, 1e-4f) << c.up.x << " " << c.up.y << " " << c.up.z;
        }
        if (!part) EXPECT_GT(cs[0].up.y, 0.999f) << cs[0].up.x << " " << cs[0].up.y << " " << cs[0].up.z;
        else EXPECT_GT(std::fabs(cs[0].up.z), 0.999f) << cs[0].up.x << " " << cs[0].up.y << " " << cs[0].up.z;
    }
    // Each limb tip on the ground, up to four, adds a quarter: the same box with four tips under
    // its +Z face and one elsewhere ranks +Z first among the poses it otherwise ties with.
    TriangleMesh box;
    appendScaled(box, cube(2), {2, 2, 2}, {});
    const std::vector<Vec3f> tips{{-1, -1, -1}, {1, -1, -1}, {-1, 1, -1}, {1, 1, -1}, {0, 0, 1}};
    const UprightInput in{box, boundOf(box).radius, planes, dirs, scores, &tips, false};
    const std::vector<UpCandidate> cs = upCandidates(in, {0, 1, 0});
    ASSERT_FALSE(cs.empty());
    EXPECT_GT(cs[0].up.z, 0.999f);
    EXPECT_EQ(cs[0].feet, 4);
    for (size_t k = 1; k < cs.size(); ++k) EXPECT_NEAR(cs[k].score * 2, cs[0].score * (1 + cs[k].feet / 4.f), 1e-3f * cs[0].score);
}

namespace {

/// Turned 0.4 rad about X, then 0.5 about Y: off the file's axes, so a box's faces are no
/// longer axis-aligned and the up candidates are the hull's resting faces.
Vec3f turnedOffTheAxes(Vec3f p) {
    const float c = std::cos(0.4f), s = std::sin(0.4f), c2 = std::cos(0.5f), s2 = std::sin(0.5f);
    p = {p.x, c * p.y - s * p.z, s * p.y + c * p.z};
    return {c2 * p.x + s2 * p.z, p.y, -s2 * p.x + c2 * p.z};
}

}  // namespace

TEST(Views, ASmallFaceTheModelStandsOnIsACandidate) {
    // A 2 × 2 × 2 block on a 0.3 × 0.3 foot under its middle, turned off the file's axes: the
    // foot's underside is 0.4 % of the hull's area, below the share that makes a resting face a
    // candidate, but the block stands on it (a bust on a narrow base), so it is one.
    TriangleMesh m;
    appendScaled(m, cube(2), {2, 2, 2}, {});
    appendScaled(m, cube(1), {0.3f, 0.3f, 0.3f}, {0, -1.15f, 0});
    const auto turn = turnedOffTheAxes;
    for (Vec3f& p : m.positions) p = turn(p);
    const Vec3f footUp = turn({0, 1, 0});
    const std::vector<SymmetryPlane> planes;
    const std::vector<Vec3f> dirs = fibonacciDirections(100, {0, 1, 0});
    const std::vector<double> scores(dirs.size(), 1.0);
    const float radius = boundOf(m).radius;
    const UprightInput in{m, radius, planes, dirs, scores, nullptr, false};
    bool aligned = true;
    const std::vector<UpCandidate> cs = upCandidates(in, turn({1, 0, 0}), {}, &aligned);
    EXPECT_FALSE(aligned);
    const auto foot = std::find_if(cs.begin(), cs.end(), [&](const UpCandidate& c) { return dot(c.up, footUp) > 0.9998f; });
    ASSERT_NE(foot, cs.end());
    EXPECT_NEAR(foot->margin, 0.15f / radius, 0.01f);
    EXPECT_TRUE(foot->valid());
}

TEST(Views, ACandidateThatRocksOntoAnothersFaceDoesNotStandTwice) {
    // A prism along X whose profile (z, y) is a slab 1 tall with a 12° bevel under its left end:
    // set down on the bevel, its centre is beyond the bevel and it rocks 12° onto the bottom,
    // which is a candidate of its own. Once rocked it is that candidate: the bevel is not
    // credited with the bottom's margin (a tilted copy would otherwise rank with its own height
    // and band, as a boot's and an airliner's did: bench_upright 0/20 random on each before,
    // 20/20 after).
    const std::vector<std::array<float, 2>> profile{{-1.06f, 0}, {1, 0}, {1, 1}, {-2, 1}, {-2, 0.2f}};
    TriangleMesh m;
    const uint32_t n = uint32_t(profile.size());
    for (float x : {-2.f, 2.f})
        for (const auto& p : profile) m.positions.push_back({x, p[1], p[0]});
    for (uint32_t k = 0; k < n; ++k) {  // the sides, then the two ends as fans
        const uint32_t a = k, b = (k + 1) % n;
        m.triangles.push_back({a, b, b + n});
        m.triangles.push_back({a, b + n, a + n});
    }
    for (uint32_t k = 1; k + 1 < n; ++k) {
        m.triangles.push_back({0, k + 1, k});
        m.triangles.push_back({n, n + k, n + k + 1});
    }
    // Turned off the file's axes, so the candidates are the hull's resting faces.
    const auto turn = turnedOffTheAxes;
    for (Vec3f& p : m.positions) p = turn(p);
    const Vec3f bottomUp = turn({0, 1, 0});
    const Vec3f bevelUp = turn(normalizedOr(Vec3f{0, 0.94f, 0.2f}, {}));
    // A plane that the bevel's up lies in and the bottom's does not (12° off it): the steadiest
    // pose on its lowest points that is symmetric is then not the bottom, so only this rule keeps
    // the bevel from taking the bottom's margin (and a symmetry the bottom's pose does not have).
    const std::vector<SymmetryPlane> planes{{turn(normalizedOr(Vec3f{0, -0.2f, 0.94f}, {})), 0, 0}};
    const std::vector<Vec3f> dirs = fibonacciDirections(100, {0, 1, 0});
    const std::vector<double> scores(dirs.size(), 1.0);
    const UprightInput in{m, boundOf(m).radius, planes, dirs, scores, nullptr, false};
    bool sawBevel = false, sawBottom = false;
    for (const UpCandidate& c : upCandidates(in, turn({1, 0, 0}))) {
        if (dot(c.up, bevelUp) > 0.999f) {
            sawBevel = true;
            EXPECT_TRUE(c.rocks);
            EXPECT_NEAR(c.tiltDeg, std::atan(0.2f / 0.94f) / kDeg, 0.5f);
            EXPECT_GT(dot(c.restsOn, bottomUp), 0.999f);
            EXPECT_EQ(c.standingMargin, c.margin);
            EXPECT_FALSE(c.valid());
        }
        if (dot(c.up, bottomUp) > 0.999f) {
            sawBottom = true;
            EXPECT_GT(c.margin, 0.f);
            EXPECT_FALSE(c.symmetric);
        }
    }
    EXPECT_TRUE(sawBevel);
    EXPECT_TRUE(sawBottom);
}

TEST(Views, EveryCandidateRocksOntoTheHullFaceBelowItsCentre) {
    // The slab with one small foot near an edge and a mast on top, stored with its up along +Z
    // (the OBJ convention +Y lays it on its side): +Z's lowest point is the foot, which does not
    // hold the centre, but it rocks 1.6° onto the face from the foot to the far edge, which
    // does, steadier than the slab stands on a side (the mast's tip is no base): +Z stands.
    // With the foot 2 deep the face below is about 28° off: it does not rock.
    auto slabWithFoot = [](float depth) {
        TriangleMesh slab;
        appendScaled(slab, cube(4), {4, 1, 4}, {0, 0.5f, 0});
        appendScaled(slab, cube(1), {0.3f, depth, 0.3f}, {1.75f, -depth / 2, 0});
        appendScaled(slab, cube(1), {0.2f, 2, 0.2f}, {0, 2, 0});
        for (Vec3f& p : slab.positions) p = {p.x, -p.z, p.y};  // +Y up → +Z up
        return slab;
    };
    const std::vector<SymmetryPlane> planes;
    const std::vector<Vec3f> dirs = fibonacciDirections(50, {0, 1, 0});
    const std::vector<double> scores(dirs.size(), 1.0);
    for (float depth : {0.1f, 2.f}) {
        const TriangleMesh m = slabWithFoot(depth);
        const UprightInput in{m, boundOf(m).radius, planes, dirs, scores, nullptr};
        const std::vector<UpCandidate> cs = upCandidates(in, {0, 1, 0});
        const auto z = std::find_if(cs.begin(), cs.end(), [](const UpCandidate& c) { return c.up.z > 0.9999f; });
        ASSERT_NE(z, cs.end());
        EXPECT_LT(z->margin, 0.f);
        if (depth < 1) {
            EXPECT_TRUE(z->rocks);
            EXPECT_NEAR(z->tiltDeg, std::atan(0.1f / 3.6f) / kDeg, 0.2f);
            EXPECT_GT(z->standingMargin, 0.f);
            EXPECT_TRUE(z->valid());
        } else {
            EXPECT_FALSE(z->rocks) << z->tiltDeg;
            EXPECT_FALSE(z->valid());
        }
    }
}

TEST(Views, UpAxesParse) {
    EXPECT_FALSE(parseUpAxis("auto").has_value());
    EXPECT_EQ(*parseUpAxis("-z"), (Vec3f{0, 0, -1}));
    EXPECT_EQ(*parseUpAxis("+x"), (Vec3f{1, 0, 0}));
    EXPECT_EQ(*parseUpAxis("y"), (Vec3f{0, 1, 0}));
    EXPECT_THROW(parseUpAxis("up"), Error);
    EXPECT_FALSE(formatUpConvention(ModelFormat::Glb).mayOverturn);
    EXPECT_TRUE(formatUpConvention(ModelFormat::Obj).mayOverturn);
    EXPECT_EQ(formatUpConvention(ModelFormat::Stl).up, (Vec3f{0, 0, 1}));
    EXPECT_EQ(formatUpConvention(ModelFormat::ThreeMf).up, (Vec3f{0, 0, 1}));
    EXPECT_EQ(formatUpConvention(ModelFormat::Ply).up, (Vec3f{0, 1, 0}));
}

TEST(Views, AHollowHemisphereIsSeenFromOutside) {
    // The half of a sphere facing +X, open towards -X, interest everywhere: from -X a camera
    // looks into its hollow, where every sample faces it squarely; from +X at its dome. A
    // person shows the outside. Wound both ways, the answer is the same: outside is decided
    // by the surface, not by the file's normals.
    TriangleMesh sphere = icosphere(4);
    TriangleMesh shell;
    std::vector<int64_t> index(sphere.positions.size(), -1);  // only the vertices the half uses
    for (const auto& t : sphere.triangles) {
        if (sphere.positions[t[0]].x + sphere.positions[t[1]].x + sphere.positions[t[2]].x <= 0) continue;
        std::array<uint32_t, 3> kept;
        for (int k = 0; k < 3; ++k) {
            if (index[t[size_t(k)]] < 0) index[t[size_t(k)]] = int64_t(shell.positions.size()), shell.positions.push_back(sphere.positions[t[size_t(k)]]);
            kept[size_t(k)] = uint32_t(index[t[size_t(k)]]);
        }
        shell.triangles.push_back(kept);
    }
    ViewOptions o;
    o.symmetry.enabled = false;
    o.cameraPrior = false;
    for (bool flipped : {false, true}) {
        if (flipped)
            for (auto& t : shell.triangles) std::swap(t[1], t[2]);
        ViewResult r = viewsOf(shell, std::vector<float>(shell.positions.size(), 1.f), o);
        ASSERT_FALSE(r.views.empty());
        EXPECT_GT(r.views[0].direction.x, 0.5f) << "flipped " << flipped;
    }
    // Outside is decided by the surface: the dome's side, however the file winds it.
    const auto sides = outsideSides(shell.positions, areaWeightedNormals(shell));
    for (size_t i = 0; i < shell.positions.size(); ++i)
        if (shell.positions[i].x > 0.3f) {
            EXPECT_EQ(sides[i], -1) << i;  // wound inwards now
        }
    // The paper's weights (both sides alike) look into the hollow.
    o.insideWeight = 1;
    EXPECT_LT(viewsOf(shell, std::vector<float>(shell.positions.size(), 1.f), o).views[0].direction.x, 0.f);
}

namespace {

/// A closed box over [lo, hi], each side an n × n grid facing out.
TriangleMesh box(Vec3f lo, Vec3f hi, int n) {
    TriangleMesh m;
    const Vec3f s = hi - lo;
    addGrid(m, lo, {0, s.y, 0}, {s.x, 0, 0}, n);                          // z = lo, facing -z
    addGrid(m, {lo.x, lo.y, hi.z}, {s.x, 0, 0}, {0, s.y, 0}, n);          // z = hi, facing +z
    addGrid(m, lo, {s.x, 0, 0}, {0, 0, s.z}, n);                          // y = lo, facing -y
    addGrid(m, {lo.x, hi.y, lo.z}, {0, 0, s.z}, {s.x, 0, 0}, n);          // y = hi, facing +y
    addGrid(m, lo, {0, 0, s.z}, {0, s.y, 0}, n);                          // x = lo, facing -x
    addGrid(m, {hi.x, lo.y, lo.z}, {0, s.y, 0}, {0, 0, s.z}, n);          // x = hi, facing +x
    return m;
}

}  // namespace

TEST(Views, BroadFlatFacesAreABoxsSidesBroadestFirstAndASphereHasNone) {
    // A 4 × 2 × 1 box: its ±z sides hold 16/28 of the area, ±y 8/28, ±x 4/28.
    TriangleMesh m = box({-2, -1, -0.5f}, {2, 1, 0.5f}, 6);
    std::vector<Vec3f> faces = broadFlatFaces(m, 0.1f);
    ASSERT_EQ(faces.size(), 3u);
    EXPECT_GT(std::fabs(faces[0].z), 0.9999f);
    EXPECT_GT(std::fabs(faces[1].y), 0.9999f);
    EXPECT_GT(std::fabs(faces[2].x), 0.9999f);
    EXPECT_EQ(broadFlatFaces(m, 0.2f).size(), 2u);  // 4/28 = 0.14 is not broad at 0.2
    // Turned off the axes, the same three directions, turned.
    const Vec3f axis = normalizedOr(Vec3f{0.3f, 1, -0.7f}, {});
    for (Vec3f& p : m.positions) p = rotate(p, axis, 0.83f);
    faces = broadFlatFaces(m, 0.1f);
    ASSERT_EQ(faces.size(), 3u);
    EXPECT_GT(std::fabs(dot(faces[0], rotate({0, 0, 1}, axis, 0.83f))), 0.9999f);
    EXPECT_GT(std::fabs(dot(faces[1], rotate({0, 1, 0}, axis, 0.83f))), 0.9999f);
    EXPECT_GT(std::fabs(dot(faces[2], rotate({1, 0, 0}, axis, 0.83f))), 0.9999f);
    // Turned about x, with the vertices jittered so that the normals of the faces in the x = 0
    // plane lean either way in x: each of those faces is still one direction, broad enough.
    TriangleMesh jittered = box({-2, -1, -0.5f}, {2, 1, 0.5f}, 6);
    uint32_t state = 12345;
    auto jitter = [&] {
        state = state * 1664525u + 1013904223u;
        return 1e-4f * (float(state >> 8) / float(1u << 24) - 0.5f);
    };
    for (Vec3f& p : jittered.positions) p = rotate(p, {1, 0, 0}, 0.37f) + Vec3f{jitter(), jitter(), jitter()};
    faces = broadFlatFaces(jittered, 0.1f);
    ASSERT_EQ(faces.size(), 3u);
    EXPECT_GT(std::fabs(dot(faces[0], rotate({0, 0, 1}, {1, 0, 0}, 0.37f))), 0.9999f);
    EXPECT_GT(std::fabs(dot(faces[1], rotate({0, 1, 0}, {1, 0, 0}, 0.37f))), 0.9999f);
    EXPECT_GT(std::fabs(faces[2].x), 0.9999f);
    // A curved surface: no plane direction holds a tenth of it.
    EXPECT_TRUE(broadFlatFaces(displacedSphere(4, [](Vec3f) { return 1.f; }), 0.1f).empty());
}

TEST(Views, APanelIsTurnedFromSquareOnToAThreeQuarterView) {
    // A panel standing on its long edge (y up), its broad sides facing ±z; the interest is a
    // patch in the middle of its +z side. The paper's best view looks at the patch square-on;
    // the photographer turns the panel until its thickness shows.
    TriangleMesh m = box({-1, 0, -0.15f}, {1, 1.4f, 0.15f}, 12);
    std::vector<float> interest(m.positions.size(), 0.f);
    for (size_t i = 0; i < m.positions.size(); ++i) {
        const Vec3f p = m.positions[i];
        if (p.z > 0.149f) interest[i] = std::exp(-(p.x * p.x + (p.y - 0.7f) * (p.y - 0.7f)) / 0.2f);
    }
    ViewOptions o;
    o.symmetry.enabled = false;
    const ViewResult turned = viewsOf(m, interest, o);
    ASSERT_FALSE(turned.views.empty());
    ASSERT_FALSE(turned.flatFaces.empty());
    EXPECT_GT(std::fabs(turned.flatFaces[0].z), 0.9999f);
    const Vec3f d = turned.views[0].direction;
    EXPECT_GE(std::acos(std::fabs(d.z)) / kDeg, o.priorSquareOnDeg - 0.01f);
    EXPECT_GT(d.z, 0.5f);  // still the patch's side
    EXPECT_GE(turned.views[0].elevationDeg, o.priorMinElevationDeg - 0.01f);
    EXPECT_LE(turned.views[0].elevationDeg, o.priorMaxElevationDeg + 0.01f);
    o.priorSquareOnDeg = 0;  // the rule off: the view is square-on, up to the band's lean
    const ViewResult square = viewsOf(m, interest, o);
    EXPECT_LT(std::acos(std::fabs(square.views[0].direction.z)) / kDeg, o.priorMinElevationDeg + 15);
    EXPECT_LT(std::fabs(square.views[0].azimuthDeg), 5.f) << square.views[0].azimuthDeg;
}

TEST(Views, AFlatPictureIsShotSquareOnStandingOrLying) {
    // A 2D mesh (a drawing, an outline cut from a sheet): one plane, no depth. Turned a
    // three-quarter way it only shrinks, so its first view looks at it square-on, whatever the
    // band; standing (in the x-y plane, y up) straight on, lying (in the x-z plane) from above,
    // as near square-on as the elevation limits allow.
    auto picture = [](Vec3f u, Vec3f v, float relief) {
        TriangleMesh m;
        addGrid(m, Vec3f{0, 0, 0} - (u + v) * 0.5f, u, v, 24, [&](Vec3f p) { return relief * std::sin(9 * p.x) * std::sin(7 * dot(p, v)); });
        return m;
    };
    auto interestOf = [](const TriangleMesh& m) {  // a patch towards one corner
        std::vector<float> v(m.positions.size());
        for (size_t i = 0; i < v.size(); ++i) v[i] = std::exp(-dot(m.positions[i] - Vec3f{0.6f, 0.2f, 0.2f}, m.positions[i] - Vec3f{0.6f, 0.2f, 0.2f}) / 0.1f);
        return v;
    };
    ViewOptions o;
    o.symmetry.enabled = false;
    const TriangleMesh standing = picture({2, 0, 0}, {0, 1, 0}, 0);
    const ViewResult r = viewsOf(standing, interestOf(standing), o);
    ASSERT_TRUE(r.picture.has_value());
    EXPECT_GT(std::fabs(r.picture->z), 0.9999f);
    ASSERT_FALSE(r.views.empty());
    EXPECT_LE(std::acos(std::fabs(r.views[0].direction.z)) / kDeg, o.pictureSquareOnDeg + 0.01f);
    EXPECT_GE(r.views[0].elevationDeg, -1e-3f);
    // Turned about the up to any azimuth, with half the candidates: square-on is a candidate of
    // its own, not left to the Fibonacci directions near it; and raised to a floor of 20°.
    for (int degrees = 0; degrees < 360; degrees += 30) {
        TriangleMesh turned = standing;
        for (Vec3f& p : turned.positions) p = rotate(p, {0, 1, 0}, float(degrees) * kDeg);
        const Vec3f normal = rotate({0, 0, 1}, {0, 1, 0}, float(degrees) * kDeg);
        ViewOptions sparse = o;
        sparse.candidates = 100;
        const ViewResult t = viewsOf(turned, interestOf(turned), sparse);
        ASSERT_FALSE(t.views.empty());
        EXPECT_LE(std::acos(std::fabs(dot(t.views[0].direction, normal))) / kDeg, o.pictureSquareOnDeg + 0.01f) << degrees;
        ViewOptions raised = o;
        raised.minElevationDeg = 20;
        const ViewResult h = viewsOf(turned, interestOf(turned), raised);
        EXPECT_GE(h.views[0].elevationDeg, 20 - 1e-3f) << degrees;
        EXPECT_LE(std::acos(std::fabs(dot(h.views[0].direction, normal))) / kDeg, 20 + o.pictureSquareOnDeg + 0.01f) << degrees;
    }
    // One right triangle standing in the x-z plane of a Z-up file (an STL's one facet), with the
    // symmetry found: its mirror plane x = z is 45° from level, and the first view mirrored in
    // it went below the horizon. A first view is not mirrored below the horizon.
    TriangleMesh triangle;
    triangle.positions = {{0, 0, 0}, {0, 0, 1}, {1, 0, 0}};
    triangle.triangles = {{0, 1, 2}};
    ViewOptions zUp;
    zUp.up = {0, 0, 1};
    const ViewResult mirrored = viewsOf(triangle, std::vector<float>(3, 1.f), zUp);
    ASSERT_TRUE(mirrored.picture.has_value());
    ASSERT_FALSE(mirrored.symmetryPlanes.empty());
    EXPECT_LE(std::acos(std::fabs(mirrored.views[0].direction.y)) / kDeg, o.pictureSquareOnDeg + 0.01f);
    EXPECT_GE(mirrored.views[0].elevationDeg, -1e-3f);
    const TriangleMesh lying = picture({2, 0, 0}, {0, 0, 1}, 0);
    const ViewResult flat = viewsOf(lying, interestOf(lying), o);
    ASSERT_TRUE(flat.picture.has_value());
    EXPECT_GE(flat.views[0].elevationDeg, 90 - o.pictureSquareOnDeg - 0.01f);
    ViewOptions capped = o;
    capped.maxElevationDeg = 60;
    const ViewResult low = viewsOf(lying, interestOf(lying), capped);
    EXPECT_GE(low.views[0].elevationDeg, 60 - o.pictureSquareOnDeg - 0.01f);
    EXPECT_LE(low.views[0].elevationDeg, 60 + 1e-3f);
    // A relief within pictureDepth is still a picture; a panel with depth is turned (the
    // three-quarter rule), and so is the picture with the camera prior off (the paper's views).
    const TriangleMesh relief = picture({2, 0, 0}, {0, 1, 0}, 0.01f);
    EXPECT_TRUE(viewsOf(relief, interestOf(relief), o).picture.has_value());
    const TriangleMesh deep = picture({2, 0, 0}, {0, 1, 0}, 0.1f);
    EXPECT_FALSE(viewsOf(deep, interestOf(deep), o).picture.has_value());
    const TriangleMesh panel = box({-1, 0, -0.15f}, {1, 1.4f, 0.15f}, 12);
    EXPECT_FALSE(viewsOf(panel, std::vector<float>(panel.positions.size(), 1.f), o).picture.has_value());
    o.cameraPrior = false;
    EXPECT_FALSE(viewsOf(standing, interestOf(standing), o).picture.has_value());
}

TEST(Views, AStandingFileWhoseInterestFacesTheFloorIsTurnedOver) {
    // A pot with a lid and a knob (a teapot's build), its interest on the lid and the knob,
    // stored upside down: on its knob it stands (the centre within the knob's ring), but the
    // photographer's band sees little of what is interesting, which faces the floor. Turned over,
    // it stands on its wide bottom with the lid in sight.
    const std::vector<std::pair<float, float>> pot{{0, 0},      {0.8f, 0},   {0.95f, 0.5f}, {0.6f, 0.95f},
                                                   {0.15f, 1.f}, {0.15f, 1.2f}, {0, 1.2f}};
    TriangleMesh stored = lathe(pot);
    std::vector<float> interest(stored.positions.size(), 0.1f);
    for (size_t i = 0; i < stored.positions.size(); ++i)
        if (stored.positions[i].y > 0.9f) interest[i] = 1;
    for (Vec3f& p : stored.positions) p = {p.x, -p.y, -p.z};  // upside down, on its knob
    ViewOptions o;
    o.up = {0, 1, 0};
    o.estimateUp = true;
    const UpEstimate e = viewsOf(stored, interest, o).upEstimate;
    ASSERT_FALSE(e.candidates.empty());
    const auto asStored = std::find_if(e.candidates.begin(), e.candidates.end(), [](const UpCandidate& c) { return c.up.y > 0.999f; });
    ASSERT_NE(asStored, e.candidates.end());
    EXPECT_GT(asStored->margin, UprightOptions{}.supportTolerance);  // it stands as stored
    EXPECT_LT(asStored->band, UprightOptions{}.floorBand);
    EXPECT_EQ(e.source, UpSource::Estimated);
    EXPECT_LT(e.up.y, -0.999f) << e.up.x << " " << e.up.y << " " << e.up.z;
    // Stored upright, it keeps its up.
    for (Vec3f& p : stored.positions) p = {p.x, -p.y, -p.z};
    EXPECT_GT(viewsOf(stored, interest, o).upEstimate.up.y, 0.999f);
}

TEST(Views, NoViewGrazesAPlate) {
    // A plate lying flat (y up), its interest on its rim: Eq. 9 would add views along the rim,
    // edge-on, where the plate shrinks to a line. Its faces are most of its surface, so no view
    // comes within plateGrazingDeg of them.
    TriangleMesh plate = box({-1, 0, -0.7f}, {1, 0.05f, 0.7f}, 16);
    std::vector<float> interest(plate.positions.size(), 0.2f);
    for (size_t i = 0; i < plate.positions.size(); ++i) {
        const Vec3f p = plate.positions[i];
        if (std::fabs(p.x) > 0.99f || std::fabs(p.z) > 0.69f) interest[i] = 1;
    }
    ViewOptions o;
    o.symmetry.enabled = false;
    const ViewResult r = viewsOf(plate, interest, o);
    ASSERT_FALSE(r.flatFaces.empty());
    EXPECT_GT(std::fabs(r.flatFaces[0].y), 0.9999f);
    for (const View& v : r.views) EXPECT_GE(v.elevationDeg, o.plateGrazingDeg - 0.01f) << v.azimuthDeg;
    o.plateGrazingDeg = 0;  // the rule off: the rim is seen edge-on
    const ViewResult edgeOn = viewsOf(plate, interest, o);
    EXPECT_TRUE(std::any_of(edgeOn.views.begin(), edgeOn.views.end(), [](const View& v) { return v.elevationDeg < 15; }))
        << edgeOn.views.size() << " views";
}

TEST(Views, AnUncertainUpKeepsTheFirstViewAboveTheRunnerUpsHorizonToo) {
    // A 1 × 4 × 1 post told ups 40° from its length, at twelve azimuths: it would fall over, so
    // one of the four ways it lies is taken, all tied (confidence 0), and the runner-up is
    // another. With the hedge, the first view is in the band under the up taken and above the
    // runner-up's horizon too (when the two are not opposite); without it, first views are
    // below the runner-up's horizon (about 20° below, at eleven of the twelve azimuths).
    TriangleMesh post;
    appendScaled(post, cube(4), {1, 4, 1}, {});
    // Interest on the post's top end, so the view has a side to prefer.
    std::vector<float> interest(post.positions.size(), 0.1f);
    for (size_t i = 0; i < interest.size(); ++i)
        if (post.positions[i].y > 1.5f) interest[i] = 1.f;
    ViewOptions o;
    o.estimateUp = true;
    int hedgedCount = 0, belowWithout = 0;
    for (int k = 0; k < 12; ++k) {
        const float az = float(k) * 30 * kDeg;
        o.up = {std::sin(40 * kDeg) * std::cos(az), std::cos(40 * kDeg), std::sin(40 * kDeg) * std::sin(az)};
        o.hedgeUncertainUp = true;
        const ViewResult r = viewsOf(post, interest, o);
        ASSERT_EQ(r.upEstimate.source, UpSource::Estimated);
        ASSERT_LT(r.upEstimate.confidence, o.upright.minConfidence);
        const Vec3f runner = r.upEstimate.runnerUp;
        const bool opposite = dot(runner, r.up) < -std::cos(o.hedgeOppositeDeg * kDeg);
        const auto runnerElevation = [&](Vec3f d) { return std::asin(std::clamp(dot(d, runner), -1.f, 1.f)) / kDeg; };
        const Vec3f first = r.views.at(0).direction;
        if (opposite) {
            EXPECT_FALSE(r.hedgedUp);  // no view is above both horizons
        }
        if (r.hedgedUp) {
            ++hedgedCount;
            EXPECT_FALSE(opposite);
            EXPECT_LT(length(*r.hedgedUp - runner), 1e-5f);
            EXPECT_GE(runnerElevation(first), -1e-2f);
            EXPECT_GE(r.views[0].elevationDeg, o.priorMinElevationDeg - 1e-2f);
            EXPECT_LE(r.views[0].elevationDeg, o.priorMaxElevationDeg + 1e-2f);
        }
        o.hedgeUncertainUp = false;
        const ViewResult plain = viewsOf(post, interest, o);
        EXPECT_FALSE(plain.hedgedUp);
        if (!opposite && runnerElevation(plain.views.at(0).direction) < 0) ++belowWithout;
    }
    EXPECT_GT(hedgedCount, 0);
    EXPECT_GT(belowWithout, 0);
    // An up that was not estimated (glTF's, a request's) is not hedged.
    o.estimateUp = false;
    o.hedgeUncertainUp = true;
    o.up = {0, 1, 0};
    EXPECT_FALSE(viewsOf(post, interest, o).hedgedUp);
}
