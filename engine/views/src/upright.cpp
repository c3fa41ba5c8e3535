// The up estimate: candidates from the file's axes or the hull's resting faces, each judged by
// its stability margin, the symmetry planes and what the photographer's band sees (upright.hpp).
#include "vantage/engine/views/upright.hpp"

#include "vantage/engine/core/error.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

namespace vantage::engine {
namespace {

constexpr float kDegree = 3.14159265358979323846f / 180;

/// Area centroid of the surface: the centre of mass of a shell, which is what an open or
/// many-part catalog model has (UPRIGHT.md: open meshes need the area centroid).
Vec3f areaCentroid(const TriangleMesh& m) {
    double sx = 0, sy = 0, sz = 0, total = 0;
    for (const auto& t : m.triangles) {
        const Vec3f a = m.positions[t[0]], b = m.positions[t[1]], c = m.positions[t[2]];
        const double area = 0.5 * double(length(cross(b - a, c - a)));
        const Vec3f mid = (a + b + c) * (1.f / 3);
        sx += area * mid.x, sy += area * mid.y, sz += area * mid.z, total += area;
    }
    if (!(total > 0)) return m.positions.empty() ? Vec3f{} : m.positions[0];
    return {float(sx / total), float(sy / total), float(sz / total)};
}

struct Point2 {
    double x, y;
};

double cross2(Point2 o, Point2 a, Point2 b) { return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x); }

/// Andrew's monotone chain: the convex polygon of `p`, counter-clockwise, collinear points dropped.
std::vector<Point2> convexPolygon(std::vector<Point2> p) {
    std::sort(p.begin(), p.end(), [](Point2 a, Point2 b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
    if (p.size() < 3) return p;
    std::vector<Point2> h(2 * p.size());
    size_t k = 0;
    for (size_t i = 0; i < p.size(); ++i) {
        while (k >= 2 && cross2(h[k - 2], h[k - 1], p[i]) <= 0) --k;
        h[k++] = p[i];
    }
    for (size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
        while (k >= t && cross2(h[k - 2], h[k - 1], p[i - 1]) <= 0) --k;
        h[k++] = p[i - 1];
    }
    h.resize(k - 1);
    return h;
}

double distanceToSegment(Point2 p, Point2 a, Point2 b) {
    const double dx = b.x - a.x, dy = b.y - a.y, len2 = dx * dx + dy * dy;
    double t = len2 > 0 ? ((p.x - a.x) * dx + (p.y - a.y) * dy) / len2 : 0;
    t = std::clamp(t, 0.0, 1.0);
    const double ex = a.x + t * dx - p.x, ey = a.y + t * dy - p.y;
    return std::sqrt(ex * ex + ey * ey);
}

/// Signed distance from `p` to the boundary of the convex polygon: positive inside.
double signedDistance(Point2 p, const std::vector<Point2>& polygon) {
    if (polygon.empty()) return -INFINITY;
    if (polygon.size() == 1) return -std::hypot(p.x - polygon[0].x, p.y - polygon[0].y);
    double nearest = INFINITY;
    bool inside = polygon.size() >= 3;
    for (size_t i = 0; i < polygon.size(); ++i) {
        const Point2 a = polygon[i], b = polygon[(i + 1) % polygon.size()];
        nearest = std::min(nearest, distanceToSegment(p, a, b));
        if (cross2(a, b, p) < 0) inside = false;
    }
    return inside ? nearest : -nearest;
}

/// Two unit vectors spanning the plane perpendicular to `n`.
void tangentBasis(Vec3f n, Vec3f& t1, Vec3f& t2) {
    const Vec3f other = std::fabs(n.x) < 0.9f ? Vec3f{1, 0, 0} : Vec3f{0, 1, 0};
    t1 = normalizedOr(cross(n, other), {1, 0, 0});
    t2 = cross(n, t1);
}

const Vec3f kFileAxes[6] = {{0, 1, 0}, {0, 0, 1}, {1, 0, 0}, {0, -1, 0}, {0, 0, -1}, {-1, 0, 0}};

/// The hull's faces: facets merged by normal (area-weighted), largest first, as the up each
/// gives (the opposite of the facet's outward normal) with its share of the hull's area.
std::vector<std::pair<Vec3f, double>> hullFaces(const Hull& hull, const UprightOptions& o) {
    std::vector<size_t> order(hull.planes.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return hull.areas[a] > hull.areas[b]; });
    struct Cluster {
        Vec3f sum;  // area-weighted normals
        Vec3f normal;
        double area = 0;
    };
    std::vector<Cluster> clusters;
    const float merge = std::cos(o.facetMergeDeg * kDegree);
    double total = 0;
    for (size_t i : order) {
        const auto& pl = hull.planes[i];
        const Vec3f n{float(pl[0]), float(pl[1]), float(pl[2])};
        const double a = hull.areas[i];
        total += a;
        Cluster* joined = nullptr;
        for (auto& c : clusters)
            if (dot(c.normal, n) >= merge) {
                joined = &c;
                break;
            }
        if (!joined) joined = &clusters.emplace_back(Cluster{{}, n, 0});
        joined->sum += n * float(a);
        joined->area += a;
        joined->normal = normalizedOr(joined->sum, n);
    }
    std::stable_sort(clusters.begin(), clusters.end(), [](const Cluster& a, const Cluster& b) { return a.area > b.area; });
    std::vector<std::pair<Vec3f, double>> out;
    if (!(total > 0)) return out;
    for (const auto& c : clusters) out.emplace_back(c.normal * -1.f, c.area / total);
    return out;
}

/// The principal axes of the surface's vertices about `centre` (columns of the eigenvectors).
Eigen::Matrix3d principalAxes(const TriangleMesh& m, Vec3f centre) {
    Eigen::Matrix3d c = Eigen::Matrix3d::Zero();
    for (Vec3f p : m.positions) {
        const Eigen::Vector3d d(p.x - centre.x, p.y - centre.y, p.z - centre.z);
        c += d * d.transpose();
    }
    return Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(c).eigenvectors();
}

/// A file is axis-aligned (UPRIGHT.md) when a fair share of its hull lies on facets facing a
/// file axis (a flat base, a side, a plinth, within 1°), when its principal axes are file axes
/// (within 8°), or when a symmetry plane faces a file axis (within 2°).
bool axisAligned(const TriangleMesh& mesh, Vec3f centre, const Hull& hull, const std::vector<SymmetryPlane>& planes,
                 const UprightOptions& o) {
    auto onAxis = [](float x, float y, float z, float degrees) {
        return std::max({std::fabs(x), std::fabs(y), std::fabs(z)}) >= std::cos(degrees * kDegree);
    };
    double facing = 0, total = 0;
    for (size_t i = 0; i < hull.planes.size(); ++i) {
        const auto& pl = hull.planes[i];
        total += hull.areas[i];
        if (onAxis(float(pl[0]), float(pl[1]), float(pl[2]), 1)) facing += hull.areas[i];
    }
    if (total > 0 && facing / total >= o.axisFacetShare) return true;
    for (const auto& p : planes)
        if (onAxis(p.normal.x, p.normal.y, p.normal.z, 2)) return true;
    const Eigen::Matrix3d axes = principalAxes(mesh, centre);
    for (int k = 0; k < 3; ++k)
        if (!onAxis(float(axes(0, k)), float(axes(1, k)), float(axes(2, k)), 8)) return false;
    return true;
}

bool inSymmetryPlane(Vec3f up, const std::vector<SymmetryPlane>& planes, float angleDeg) {
    if (planes.empty()) return true;
    for (const auto& p : planes)
        if (std::fabs(dot(up, p.normal)) <= std::sin(angleDeg * kDegree)) return true;
    return false;
}

/// The best Eq. 8 score from directions in the photographer's band under `up`, / the best of all.
float bandShare(Vec3f up, const UprightInput& in, const UprightOptions& o) {
    double best = 0, inBand = 0;
    const float lo = std::sin(o.bandMinDeg * kDegree), hi = std::sin(o.bandMaxDeg * kDegree);
    for (size_t c = 0; c < in.directions.size(); ++c) {
        best = std::max(best, in.scores[c]);
        const float s = dot(in.directions[c], up);
        if (s >= lo && s <= hi) inBand = std::max(inBand, in.scores[c]);
    }
    return best > 0 ? float(inBand / best) : 0.f;
}

}  // namespace

UpConvention formatUpConvention(ModelFormat f) {
    // glTF's +Y is its specification's: only a request overturns it. 3MF's +Z is its
    // specification's and STL's 3D-printing practice; OBJ, PLY and OFF say nothing of up, and
    // most scans and exports are +Y. The geometry may overturn all of these when confident.
    switch (f) {
        case ModelFormat::Gltf:
        case ModelFormat::Glb: return {{0, 1, 0}, false};
        case ModelFormat::Stl:
        case ModelFormat::ThreeMf: return {{0, 0, 1}, true};
        case ModelFormat::Obj:
        case ModelFormat::Ply:
        case ModelFormat::Off: return {{0, 1, 0}, true};
    }
    return {{0, 1, 0}, true};
}

std::optional<Vec3f> parseUpAxis(const std::string& text) {
    if (text == "auto") return std::nullopt;
    std::string axis = text;
    float sign = 1;
    if (!axis.empty() && (axis[0] == '+' || axis[0] == '-')) sign = axis[0] == '-' ? -1.f : 1.f, axis.erase(0, 1);
    if (axis == "x" || axis == "X") return Vec3f{sign, 0, 0};
    if (axis == "y" || axis == "Y") return Vec3f{0, sign, 0};
    if (axis == "z" || axis == "Z") return Vec3f{0, 0, sign};
    throw Error(ErrorCode::InvalidInput, "up must be auto, x, -x, y, -y, z or -z");
}

const char* upSourceName(UpSource s) {
    switch (s) {
        case UpSource::Format: return "format";
        case UpSource::Estimated: return "estimated";
        case UpSource::Request: return "request";
    }
    return "format";
}

namespace {

/// A boundary loop's plane: its edges' midpoints weighted by length (so the fit is the curve's,
/// not its sampling's), the normal the least-variance axis, the radius the mean distance from
/// the centre and the planarity the largest distance from the plane / that radius.
struct LoopPlane {
    Vec3f centre, normal;
    float radius = 0, planarity = INFINITY;
};

LoopPlane fitLoopPlane(const TriangleMesh& mesh, const BoundaryLoop& loop) {
    LoopPlane p;
    if (!(loop.length > 0)) return p;
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const auto& e : loop.edges) {
        const Vec3f a = mesh.positions[e[0]], b = mesh.positions[e[1]], mid = (a + b) * 0.5f;
        c += double(length(b - a)) * Eigen::Vector3d(mid.x, mid.y, mid.z);
    }
    c /= loop.length;
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const auto& e : loop.edges) {
        const Vec3f a = mesh.positions[e[0]], b = mesh.positions[e[1]], mid = (a + b) * 0.5f;
        const Eigen::Vector3d d = Eigen::Vector3d(mid.x, mid.y, mid.z) - c;
        cov += double(length(b - a)) * d * d.transpose();
    }
    const Eigen::Vector3d n = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvectors().col(0);
    p.centre = {float(c.x()), float(c.y()), float(c.z())};
    p.normal = normalizedOr(Vec3f{float(n.x()), float(n.y()), float(n.z())}, {0, 1, 0});
    double sumRadius = 0, deviation = 0;
    for (uint32_t v : loop.vertices) {
        const Vec3f d = mesh.positions[v] - p.centre;
        sumRadius += double(length(d));
        deviation = std::max(deviation, double(std::fabs(dot(d, p.normal))));
    }
    p.radius = float(sumRadius / double(std::max<size_t>(loop.vertices.size(), 1)));
    p.planarity = p.radius > 0 ? float(deviation / p.radius) : INFINITY;
    return p;
}

/// The area of the surface lying flat in the model's highest plane along `up` (within
/// supportTolerance × radius of it, facing within facetMergeDeg of ±up): a foot, when the
/// model is upside down.
float flatTopArea(const TriangleMesh& mesh, Vec3f up, float radius, const UprightOptions& o) {
    float highest = -INFINITY;
    for (Vec3f p : mesh.positions) highest = std::max(highest, dot(p, up));
    const float near = highest - o.supportTolerance * radius, facing = std::cos(o.facetMergeDeg * kDegree);
    double area = 0;
    for (const auto& t : mesh.triangles) {
        const Vec3f a = mesh.positions[t[0]], b = mesh.positions[t[1]], c = mesh.positions[t[2]];
        if (dot(a, up) < near || dot(b, up) < near || dot(c, up) < near) continue;
        const Vec3f n = cross(b - a, c - a);
        const float twice = length(n);
        if (twice > 0 && std::fabs(dot(n, up)) >= facing * twice) area += 0.5 * double(twice);
    }
    return float(area);
}

/// Whether the model stands on `plane` (its normal turned towards the centre of mass) as on a
/// cut base: the tests of UprightOptions::cutPlanarity after planarity and width.
bool standsOnCut(const TriangleMesh& mesh, Vec3f centreOfMass, float radius, LoopPlane& plane,
                 const UprightOptions& o) {
    float rise = dot(centreOfMass - plane.centre, plane.normal);
    if (rise < 0) plane.normal = plane.normal * -1.f, rise = -rise;
    if (rise < o.cutRise * plane.radius) return false;
    float below = 0, across = 0;
    for (Vec3f p : mesh.positions) {
        const Vec3f d = p - plane.centre;
        const float h = dot(d, plane.normal);
        below = std::max(below, -h);
        across = std::max(across, length(d - plane.normal * h));
    }
    if (below > o.cutSide * radius || plane.radius > o.cutOverhang * across) return false;
    return flatTopArea(mesh, plane.normal, radius, o) < 3.14159265f * plane.radius * plane.radius;
}

}  // namespace

namespace {

/// cutBaseUp over the mesh's boundary loops, found once by the caller.
std::optional<Vec3f> cutBaseUpOf(const TriangleMesh& mesh, const std::vector<BoundaryLoop>& loops, Vec3f centreOfMass,
                                 float radius, const UprightOptions& o) {
    if (!(o.cutPlanarity > 0) || !(radius > 0)) return std::nullopt;
    std::optional<Vec3f> up;
    double longest = 0;
    for (const BoundaryLoop& loop : loops) {
        if (loop.length <= longest || loop.length < 2 * 3.14159265 * o.cutMinRadius * radius) continue;
        LoopPlane plane = fitLoopPlane(mesh, loop);
        if (plane.radius < o.cutMinRadius * radius || plane.planarity > o.cutPlanarity) continue;
        if (!standsOnCut(mesh, centreOfMass, radius, plane, o)) continue;
        up = plane.normal, longest = loop.length;
    }
    return up;
}

}  // namespace

std::optional<Vec3f> cutBaseUp(const TriangleMesh& mesh, Vec3f centreOfMass, float radius, const UprightOptions& o) {
    return cutBaseUpOf(mesh, boundaryLoops(mesh), centreOfMass, radius, o);
}

namespace {

/// The extent of `points` along `up`.
float heightAlong(const std::vector<Vec3f>& points, Vec3f up) {
    float lo = INFINITY, hi = -INFINITY;
    for (Vec3f p : points) lo = std::min(lo, dot(p, up)), hi = std::max(hi, dot(p, up));
    return points.empty() ? 0.f : hi - lo;
}

/// Counts each candidate's limb tips on the ground and marks the one that stands on its feet:
/// valid, at least minFeet, and more than any other candidate.
void markFeet(std::vector<UpCandidate>& candidates, const std::vector<Vec3f>& hullPoints, const UprightInput& in,
              const UprightOptions& o) {
    if (!in.limbTips || in.limbTips->empty() || hullPoints.empty()) return;
    int most = 0, second = 0;
    UpCandidate* stance = nullptr;
    for (UpCandidate& c : candidates) {
        float ground = INFINITY;
        for (Vec3f p : hullPoints) ground = std::min(ground, dot(p, c.up));
        for (Vec3f tip : *in.limbTips) c.feet += dot(tip, c.up) <= ground + o.footTolerance * in.radius;
        if (c.feet > most) second = most, most = c.feet, stance = &c;
        else second = std::max(second, c.feet);
    }
    if (stance && most >= o.minFeet && most > second && stance->valid()) stance->onFeet = true;
}

}  // namespace

float stabilityMargin(const std::vector<Vec3f>& hullPoints, Vec3f centreOfMass, Vec3f up, float radius,
                      float supportTolerance) {
    if (hullPoints.empty() || !(radius > 0)) return -INFINITY;
    float lowest = INFINITY;
    for (Vec3f p : hullPoints) lowest = std::min(lowest, dot(p, up));
    Vec3f t1, t2;
    tangentBasis(up, t1, t2);
    std::vector<Point2> support;
    for (Vec3f p : hullPoints)
        if (dot(p, up) <= lowest + supportTolerance * radius) support.push_back({double(dot(p, t1)), double(dot(p, t2))});
    const Point2 c{double(dot(centreOfMass, t1)), double(dot(centreOfMass, t2))};
    return float(signedDistance(c, convexPolygon(std::move(support))) / radius);
}

Resting restingFace(const Hull& hull, const std::vector<Vec3f>& hullPoints, Vec3f centreOfMass, Vec3f up,
                    float radius, float supportTolerance) {
    // The nearest hull plane in front of the centre along −up (the centre lies inside the hull,
    // so every such distance is ≥ 0).
    size_t below = hull.planes.size();
    double nearest = INFINITY;
    for (size_t i = 0; i < hull.planes.size(); ++i) {
        const auto& pl = hull.planes[i];
        const double towards = -(pl[0] * up.x + pl[1] * up.y + pl[2] * up.z);
        if (towards <= 1e-9) continue;
        const double t = -(pl[0] * centreOfMass.x + pl[1] * centreOfMass.y + pl[2] * centreOfMass.z + pl[3]) / towards;
        if (t < nearest) nearest = t, below = i;
    }
    Resting r;
    if (below == hull.planes.size()) return r;
    const auto& pl = hull.planes[below];
    const Vec3f inward = normalizedOr(Vec3f{-float(pl[0]), -float(pl[1]), -float(pl[2])}, up);
    r.normal = inward;
    r.tiltDeg = std::acos(std::clamp(dot(inward, normalizedOr(up, inward)), -1.f, 1.f)) / kDegree;
    r.margin = stabilityMargin(hullPoints, centreOfMass, inward, radius, supportTolerance);
    return r;
}

std::vector<UpCandidate> upCandidates(const UprightInput& in, Vec3f convention, const UprightOptions& o, bool* aligned) {
    const Hull hull = convexHull(in.mesh.positions);
    std::vector<Vec3f> hullPoints;
    hullPoints.reserve(hull.vertices.size());
    for (uint32_t v : hull.vertices) hullPoints.push_back(in.mesh.positions[v]);
    const Vec3f centre = areaCentroid(in.mesh);

    std::vector<Vec3f> ups{normalizedOr(convention, {0, 1, 0})};
    auto add = [&](Vec3f u) {
        for (Vec3f seen : ups)
            if (dot(seen, u) >= std::cos(o.facetMergeDeg * kDegree)) return;
        ups.push_back(u);
    };
    const bool onAxes = axisAligned(in.mesh, centre, hull, in.planes, o);
    if (aligned) *aligned = onAxes;
    // A cut base is a candidate of its own (before the resting faces near it), or marks the
    // file axis it is within facetMergeDeg of.
    const std::vector<BoundaryLoop> loops = boundaryLoops(in.mesh);
    const std::optional<Vec3f> cutUp = cutBaseUpOf(in.mesh, loops, centre, in.radius, o);
    if (onAxes) {
        for (Vec3f a : kFileAxes) add(a);
        if (cutUp) add(*cutUp);
    } else {
        if (cutUp) add(*cutUp);
        // The largest resting faces, and every other face the model stands on however small (a
        // bust's narrow base): a face that holds the centre of mass is a way to stand.
        int largest = 0;
        for (const auto& [u, share] : hullFaces(hull, o)) {
            if (share >= o.minFacetShare && largest < o.maxFacetCandidates) ++largest, add(u);
            else if (stabilityMargin(hullPoints, centre, u, in.radius, o.supportTolerance) > 0) add(u);
        }
    }
    auto isCut = [&](Vec3f u) { return cutUp && dot(u, *cutUp) >= std::cos(o.facetMergeDeg * kDegree); };
    // The hull's vertices on the open boundary: a pose whose support is mostly such points
    // stands on a rim (a vessel's mouth).
    std::vector<bool> onBoundary(in.mesh.positions.size(), false);
    for (const BoundaryLoop& loop : loops)
        for (uint32_t v : loop.vertices) onBoundary[v] = true;
    auto standsOnRim = [&](Vec3f u) {
        float lowest = INFINITY;
        for (Vec3f p : hullPoints) lowest = std::min(lowest, dot(p, u));
        size_t support = 0, rim = 0;
        for (uint32_t v : hull.vertices)
            if (dot(in.mesh.positions[v], u) <= lowest + o.supportTolerance * in.radius) ++support, rim += onBoundary[v];
        return support > 0 && 2 * rim >= support;
    };

    std::vector<UpCandidate> out;
    std::vector<float> rockedMargins;  // on the face each rocks onto (when it does)
    for (size_t k = 0; k < ups.size(); ++k) {
        const Vec3f u = ups[k];
        UpCandidate c;
        c.up = u;
        c.margin = stabilityMargin(hullPoints, centre, u, in.radius, o.supportTolerance);
        c.standingMargin = c.margin;
        c.restsOn = u;
        c.height = in.radius > 0 ? heightAlong(hullPoints, u) / in.radius : 0.f;
        float rocked = 0;
        // Off its lowest points, a model still rocks onto the hull face below its centre and
        // stays there if that face holds it, within maxTiltDeg of the up.
        if (!(c.margin > 0)) {
            const Resting rest = restingFace(hull, hullPoints, centre, u, in.radius, o.supportTolerance);
            c.tiltDeg = rest.tiltDeg;
            c.rocks = rest.tiltDeg <= o.maxTiltDeg && rest.margin > 0;
            if (c.rocks) c.restsOn = rest.normal;
            rocked = rest.margin;
        }
        // Would the file's own up fall over at once?
        c.topples = k == 0 && c.margin < -o.toppleMargin && !c.rocks;
        c.symmetric = inSymmetryPlane(u, in.planes, o.symmetryAngleDeg);
        c.cut = isCut(u);
        c.onRim = standsOnRim(u);
        out.push_back(c);
        rockedMargins.push_back(rocked);
    }
    // A pose that must rock to stand is how the model stands only when it stands steadier so
    // than any pose does on its lowest points: wheels not level in the file (a truck's rear
    // wheel hangs lowest) rather than a figure upside down, rocking onto its ears and hands.
    float steadiest = 0;
    for (const UpCandidate& c : out)
        if (c.margin > 0 && c.symmetric) steadiest = std::max(steadiest, c.margin);
    for (size_t k = 0; k < out.size(); ++k) {
        UpCandidate& c = out[k];
        // A candidate other than the file's up that rocks onto another candidate's face is that
        // candidate once it has rocked: it does not stand twice.
        const bool ontoAnother = k > 0 && std::any_of(ups.begin(), ups.end(), [&](Vec3f w) {
            return w != ups[k] && dot(w, c.restsOn) >= std::cos(o.facetMergeDeg * kDegree);
        });
        if (c.rocks && rockedMargins[k] > steadiest && !ontoAnother) c.standingMargin = rockedMargins[k];
        c.band = bandShare(c.up, in, o);
    }
    markFeet(out, hullPoints, in, o);
    // A photographer sets the model down where it stands steadiest, tallest and on the most
    // feet, then shoots from the band: each marginScale of margin adds what the band sees once
    // more, the score grows with the height (a figure is stood up, not laid on its back or side;
    // a part with broad flat faces is set down on one, so its height does not count), and each
    // limb tip on the ground, up to feetCounted, adds 1 / feetCounted.
    for (UpCandidate& c : out)
        c.score = c.band * (1 + std::max(c.standingMargin, 0.f) / o.marginScale) * (in.flatFaced ? 1.f : c.height) *
                  (1 + float(std::min(c.feet, o.feetCounted)) / float(std::max(o.feetCounted, 1)));
    std::stable_sort(out.begin(), out.end(), [](const UpCandidate& a, const UpCandidate& b) {
        if (a.valid() != b.valid()) return a.valid();
        if (a.cut != b.cut) return a.cut;
        return a.score > b.score;
    });
    return out;
}

namespace {

/// Two ups that a symmetry plane of the model maps onto each other (a box's top and bottom, a
/// wheel's two faces) are one pose: the model looks the same set down either way.
bool mirrorPoses(Vec3f a, Vec3f b, const std::vector<SymmetryPlane>& planes, float mergeDeg) {
    for (const auto& p : planes) {
        const Vec3f mirrored = a - p.normal * (2 * dot(a, p.normal));
        if (dot(mirrored, b) >= std::cos(mergeDeg * kDegree)) return true;
    }
    return false;
}

/// The candidate that is the file's own up, or null.
const UpCandidate* conventionCandidate(const std::vector<UpCandidate>& candidates, Vec3f convention) {
    const auto it = std::find_if(candidates.begin(), candidates.end(), [&](const UpCandidate& c) { return dot(c.up, convention) > 0.9999f; });
    return it != candidates.end() ? &*it : nullptr;
}

}  // namespace

bool overturnsConvention(const std::vector<UpCandidate>& candidates, Vec3f convention, float confidence,
                         const UprightOptions& o) {
    if (candidates.empty()) return false;
    const UpCandidate& best = candidates[0];
    if (!best.valid() || dot(best.up, convention) >= 0.9999f) return false;
    const UpCandidate* conv = conventionCandidate(candidates, convention);
    // Only a confident estimate overturns the file's up: a pose that cannot stand on its hull
    // (a rearing elephant, a raised foot) is still more often meant than a guess. A pose that
    // would fall over at once is not.
    // The file's up stands as stored: on its lowest points, not after rocking (a model stored
    // upside down rocks onto its back; rocking ranks the candidates, it does not keep a file's up).
    // Balanced on an edge (its centre within supportTolerance of the support's border) is not
    // standing either.
    const bool stands = conv && (conv->margin > o.supportTolerance || conv->cut) && conv->symmetric;
    const bool topples = conv && conv->topples;
    // A model cut flat stands on its cut even when it could also lie steadily another way (a
    // bust on its back), so the cut overturns a convention that stands. So does a figure on its
    // feet when the file's up does not stand and is not the stance posed (footPoseDeg); a pose
    // near the stance keeps the confidence rule.
    const bool convIsBase = conv && (conv->cut || conv->onFeet);
    const bool farOff = conv && !stands && dot(conv->up, best.up) < std::cos(o.footPoseDeg * kDegree);
    const bool onBase = !convIsBase && (best.cut || (best.onFeet && farOff));
    // Standing, but with its interest towards the floor: from the photographer's band the file's
    // up shows less than floorBand of what the best view anywhere shows, where the best candidate's
    // band shows at least that (a teapot stored upside down, on its lid). Not onto a rim: a plain
    // bowl's outside shows best from below, but a vessel is not set down on its mouth.
    const bool facesFloor = stands && !convIsBase && !best.onRim && conv->band < o.floorBand && best.band >= o.floorBand;
    // Within footPoseDeg of a stance on its feet, a file's up that does not topple is that stance
    // posed (rearing, a foot raised): the confidence does not overturn it.
    const bool posed = conv && !topples && !best.cut && best.onFeet && dot(conv->up, best.up) >= std::cos(o.footPoseDeg * kDegree);
    if (posed) return false;
    // Standing, but barely beside a pose that stands far better: the best candidate scores at
    // least 1 / (1 − standingLead) times what the file's up does (a penguin stored on its head).
    // Not onto a rim, as with the floor rule.
    const bool outstood = stands && !convIsBase && !best.onRim && best.score > 0 &&
                          best.score - conv->score >= o.standingLead * best.score;
    return (!stands || onBase || facesFloor || outstood) && (confidence >= o.minConfidence || topples || onBase);
}

UpEstimate estimateUp(const UprightInput& in, Vec3f convention, bool mayOverturn, const UprightOptions& o) {
    UpEstimate e;
    e.up = normalizedOr(convention, {0, 1, 0});
    e.runnerUp = e.up;
    if (!mayOverturn) return e;
    e.candidates = upCandidates(in, e.up, o, &e.axisAligned);
    if (e.candidates.empty()) return e;
    const UpCandidate& best = e.candidates[0];
    // The runner-up is the next other pose: the best's mirror image is no alternative to it.
    const UpCandidate* second = nullptr;
    for (size_t k = 1; k < e.candidates.size() && !second; ++k)
        if (!mirrorPoses(best.up, e.candidates[k].up, in.planes, o.facetMergeDeg)) second = &e.candidates[k];
    const float runnerScore = second && second->valid() ? second->score : 0.f;
    e.confidence = best.valid() && best.score > 0 ? std::max(0.f, (best.score - runnerScore) / best.score) : 0.f;
    // Turning a file upside down takes a lead over the file's own up as it would stand, not only
    // over the runner-up: a figure whose centre falls just beyond its feet is not stood on its head.
    const UpCandidate* conv = conventionCandidate(e.candidates, e.up);
    if (conv && !conv->topples && conv->symmetric && best.score > 0 &&
        dot(best.up, e.up) < -std::cos(o.upsideDownDeg * kDegree))
        e.confidence = std::min(e.confidence, std::max(0.f, (best.score - conv->score) / best.score));
    e.runnerUp = second ? second->up : best.up;
    // A part with broad flat faces stands many ways about as well: only an organic model is
    // outstood (UprightOptions::standingLead).
    UprightOptions rule = o;
    if (in.flatFaced) rule.standingLead = 1;
    // A file's up that is the best's mirror image is already that pose: nothing to turn over.
    const bool samePose = mirrorPoses(best.up, e.up, in.planes, o.facetMergeDeg);
    if (!samePose && overturnsConvention(e.candidates, e.up, e.confidence, rule)) {
        e.up = best.up;
        e.source = UpSource::Estimated;
    } else {
        // The convention stands: its confidence is how far it leads (or 0 when it does not).
        e.runnerUp = best.up == e.up ? e.runnerUp : best.up;
    }
    return e;
}

}  // namespace vantage::engine
