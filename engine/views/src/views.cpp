// Viewpoint selection, §4: candidates on a sphere, Eq. 8 visibility weights with Embree
// occlusion rays, the greedy Eq. 9 selection with its two stopping rules, local refinement
// every 3°, and symmetry planes that zero the interest on one side first.
#include "vantage/engine/views/views.hpp"

#include "vantage/engine/mesh/embree_scene.hpp"
#include "vantage/engine/core/error.hpp"
#include "vantage/engine/mesh/prepare.hpp"
#include "vantage/engine/roi/extremity.hpp"
#include "vantage/engine/roi/roi.hpp"

#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <functional>

namespace vantage::engine {

struct Occluder::Bvh : EmbreeScene {
    using EmbreeScene::EmbreeScene;
};

Occluder::Occluder(const TriangleMesh& mesh) : bvh_(std::make_unique<Bvh>(mesh)) {}
Occluder::~Occluder() = default;

std::vector<float> Occluder::weights(Vec3f eye, const std::vector<Vec3f>& points, const std::vector<Vec3f>& normals,
                                     float offset, const std::vector<bool>* mask, bool twoSided,
                                     const std::vector<int8_t>* outside, float insideWeight) const {
    std::vector<float> w(points.size(), 0.f);
    std::vector<RTCRay> rays;
    std::vector<uint32_t> of;  // the sample of each ray
    for (size_t i = 0; i < points.size(); ++i) {
        if (mask && !(*mask)[i]) continue;
        Vec3f toEye = eye - points[i];
        float cosBeta = dot(normals[i], toEye) / length(toEye);
        if (!std::isfinite(cosBeta) || cosBeta == 0) continue;
        // Two-sided: a vertex facing away from the eye on a closed surface is hidden by the
        // surface itself (the segment leaves through the far side), so this is Eq. 8's
        // front-facing test there; on open or inconsistently oriented surfaces (sheets, CAD
        // shells, both of which renderers show from both sides) it keeps what is in view.
        if (!twoSided && cosBeta < 0) continue;
        const float side = cosBeta > 0 ? 1.f : -1.f;
        w[i] = std::sqrt(cosBeta * side);
        if (outside && (*outside)[i] != 0 && float((*outside)[i]) != side) w[i] *= insideWeight;
        if (!bvh_->scene) continue;
        // From the eye to the offset point: rays sharing an origin trace as coherent packets.
        Vec3f target = points[i] + normals[i] * (side * offset);
        Vec3f dir = target - eye;  // the segment is t in [0, 1]
        RTCRay& ray = rays.emplace_back();
        ray.org_x = eye.x, ray.org_y = eye.y, ray.org_z = eye.z;
        ray.dir_x = dir.x, ray.dir_y = dir.y, ray.dir_z = dir.z;
        ray.tnear = 0, ray.tfar = 1, ray.mask = ~0u, ray.time = 0, ray.flags = 0, ray.id = 0;
        of.push_back(uint32_t(i));
    }
    if (rays.empty()) return w;
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    for (RTCRay& ray : rays) rtcOccluded1(bvh_->scene, &context, &ray);
    for (size_t k = 0; k < rays.size(); ++k)
        if (rays[k].tfar < 0) w[of[k]] = 0;  // Embree marks an occluded ray with tfar = −∞
    return w;
}

std::vector<int8_t> outsideSides(const std::vector<Vec3f>& points, const std::vector<Vec3f>& normals) {
    std::vector<int8_t> out(points.size(), 0);
    const Hull hull = convexHull(points);
    if (hull.planes.empty()) return out;  // flat: a sheet, seen from both sides alike
    // How far from p along d the hull is left (p is inside or on it).
    auto exit = [&](Vec3f p, Vec3f d) {
        double t = INFINITY;
        for (const auto& pl : hull.planes) {
            const double along = pl[0] * d.x + pl[1] * d.y + pl[2] * d.z;
            if (along <= 1e-9) continue;
            const double inside = -(pl[0] * p.x + pl[1] * p.y + pl[2] * p.z + pl[3]);
            t = std::min(t, std::max(inside, 0.0) / along);
        }
        return t;
    };
    tbb::parallel_for(size_t(0), points.size(), [&](size_t i) {
        const Vec3f n = normalizedOr(normals[i], {});
        if (length(n) == 0) return;
        const double ahead = exit(points[i], n), behind = exit(points[i], n * -1.f);
        if (ahead * 2 <= behind) out[i] = 1;
        else if (behind * 2 <= ahead) out[i] = -1;
    });
    return out;
}

namespace {

constexpr float kPi = 3.14159265358979323846f;
constexpr float kDegree = kPi / 180;

double msSince(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

/// Up, front (orthogonalised against up) and right = up × front: the frame angles are read in.
struct Frame {
    Vec3f up, front, right;
};

Frame makeFrame(Vec3f up, Vec3f front) {
    Frame f;
    f.up = normalizedOr(up, {0, 1, 0});
    Vec3f fr = front - f.up * dot(front, f.up);
    if (length(fr) < 1e-3f) {  // front along up: any perpendicular
        Vec3f other = std::fabs(f.up.x) < 0.9f ? Vec3f{1, 0, 0} : Vec3f{0, 0, 1};
        fr = other - f.up * dot(other, f.up);
    }
    f.front = normalizedOr(fr, {0, 0, 1});
    f.right = cross(f.up, f.front);
    return f;
}

float elevationDeg(const Frame& f, Vec3f d) { return std::asin(std::clamp(dot(d, f.up), -1.f, 1.f)) / kDegree; }

/// The runner-up up that the first view also keeps above the horizon of (ViewOptions::
/// hedgeUncertainUp): an estimated up below the confidence threshold, whose runner-up is
/// neither it nor within hedgeOppositeDeg of its opposite. None for an up that was not
/// estimated (glTF's, a request's).
std::optional<Vec3f> hedgedUp(const UpEstimate& e, const ViewOptions& o) {
    if (!o.cameraPrior || !o.hedgeUncertainUp || e.candidates.empty() || e.source == UpSource::Request) return std::nullopt;
    if (!(e.confidence < o.upright.minConfidence)) return std::nullopt;
    const Vec3f runner = normalizedOr(e.runnerUp, e.up);
    const float c = dot(runner, e.up);
    if (c > 0.9999f || c < -std::cos(o.hedgeOppositeDeg * kDegree)) return std::nullopt;
    return runner;
}

/// d with its elevation clamped to [lo, hi] degrees, its azimuth kept (the front's when d is vertical).
Vec3f clampElevation(const Frame& f, Vec3f d, float lo, float hi) {
    const float e = std::clamp(elevationDeg(f, d), lo, hi) * kDegree;
    const Vec3f h = normalizedOr(d - f.up * dot(d, f.up), f.front);
    return normalizedOr(h * std::cos(e) + f.up * std::sin(e), f.up);
}
float azimuthDeg(const Frame& f, Vec3f d) { return std::atan2(dot(d, f.right), dot(d, f.front)) / kDegree; }

/// Eq. 9's δ: interest that w sees better than the views so far (wMax).
double gain(const std::vector<float>& interest, const std::vector<float>& w, const std::vector<float>& wMax) {
    double s = 0;
    for (size_t i = 0; i < w.size(); ++i) s += double(interest[i]) * std::max(w[i] - wMax[i], 0.f);
    return s;
}

/// The refinement neighbourhood of d: a grid of `step` in d's tangent plane out to `radius`
/// (angles), mapped onto the sphere; d itself first.
std::vector<Vec3f> neighbourhood(Vec3f d, const Frame& f, float radius, float step) {
    Vec3f t1 = cross(f.up, d);
    t1 = length(t1) < 1e-4f ? f.right : t1 * (1 / length(t1));
    Vec3f t2 = cross(d, t1);
    std::vector<Vec3f> out{d};
    int k = int(std::floor(radius / step + 1e-4f));
    for (int a = -k; a <= k; ++a)
        for (int b = -k; b <= k; ++b) {
            if (a == 0 && b == 0) continue;
            float rho = step * std::sqrt(float(a * a + b * b));
            if (rho > radius + 1e-6f) continue;
            Vec3f tangent = (t1 * float(a) + t2 * float(b)) * (1 / std::sqrt(float(a * a + b * b)));
            out.push_back(normalizedOr(d * std::cos(rho) + tangent * std::sin(rho), d));
        }
    return out;
}

struct Selector {
    const Occluder& occluder;
    const std::vector<Vec3f>& points;
    const std::vector<Vec3f>& normals;
    const std::vector<float>* interest;  // what the gains count
    std::vector<bool> mask;  // vertices without interest need no rays
    Vec3f center;
    float distance, offset;

    bool twoSided = true;
    std::vector<int8_t> outside;  // per sample, on open shells (empty: no side preferred)
    float insideWeight = 1;

    std::vector<float> weights(Vec3f dir) const {
        return occluder.weights(center + dir * distance, points, normals, offset, &mask, twoSided,
                                outside.empty() ? nullptr : &outside, insideWeight);
    }

    /// Eq. 9's δ of `dir` over wMax, the same double as gain(interest, weights(dir), wMax) with
    /// fewer rays: a sample whose weight from there could at most be sqrt|cos β| (unoccluded)
    /// adds 0 when wMax already reaches that, occluded or not, so it gets no ray. (The margin
    /// keeps the test conservative against the rounding of β.)
    double gainOver(Vec3f dir, const std::vector<float>& wMax, std::vector<bool>& scratch) const {
        const Vec3f eye = center + dir * distance;
        scratch = mask;
        bool any = false;
        for (size_t i = 0; i < points.size(); ++i) {
            if (!scratch[i] || !(wMax[i] > 0)) continue;
            const Vec3f toEye = eye - points[i];
            const float reach = std::sqrt(std::fabs(dot(normals[i], toEye) / length(toEye)));
            if (std::isfinite(reach) && wMax[i] >= reach * (1 + 1e-4f) + 1e-6f) scratch[i] = false, any = true;
        }
        if (!any) return gain(*interest, weights(dir), wMax);
        return gain(*interest,
                    occluder.weights(eye, points, normals, offset, &scratch, twoSided, outside.empty() ? nullptr : &outside,
                                     insideWeight),
                    wMax);
    }
};

struct Candidate {
    Vec3f dir;
    std::vector<float> w;
    double score = 0;
};

/// The best of `dirs` by Eq. 8 (wMax all zero) or Eq. 9; ties go to the earliest.
/// `prefer` (when given) scales each score for the choice; the candidate keeps its own.
Candidate bestOf(const Selector& s, const std::vector<Vec3f>& dirs, const std::vector<float>& wMax,
                 const std::function<double(Vec3f)>& prefer = {}) {
    std::vector<double> scores(dirs.size()), ranked(dirs.size());
    tbb::parallel_for(size_t(0), dirs.size(), [&](size_t i) {
        thread_local std::vector<bool> scratch;
        scores[i] = s.gainOver(dirs[i], wMax, scratch);
        ranked[i] = prefer ? scores[i] * prefer(dirs[i]) : scores[i];
    });
    size_t best = size_t(std::max_element(ranked.begin(), ranked.end()) - ranked.begin());
    return {dirs[best], s.weights(dirs[best]), scores[best]};
}

/// A chosen view sees what it sees and, for each symmetry of the shape, the mirror image of it:
/// wMax(v) also takes w(σ(v)) for every reflection σ and every product of two (a rotation).
class MirrorCredit {
  public:
    MirrorCredit() = default;
    MirrorCredit(const TriangleMesh& mesh, const std::vector<SymmetryPlane>& planes) {
        for (const auto& p : planes) maps_.push_back(mirrorVertices(mesh, p));
        const size_t reflections = maps_.size();
        for (size_t i = 0; i < reflections; ++i)
            for (size_t j = 0; j < reflections; ++j) {
                if (i == j) continue;
                std::vector<uint32_t> composed(maps_[i].size());
                for (size_t v = 0; v < composed.size(); ++v) composed[v] = maps_[i][maps_[j][v]];
                maps_.push_back(std::move(composed));
            }
    }
    void credit(std::vector<float>& wMax, const std::vector<float>& w) const {
        for (size_t v = 0; v < wMax.size(); ++v) {
            float best = w[v];
            for (const auto& map : maps_) best = std::max(best, w[map[v]]);
            wMax[v] = std::max(wMax[v], best);
        }
    }

  private:
    std::vector<std::vector<uint32_t>> maps_;
};

/// A view on the far side of a symmetry plane (its normal points to the kept side) swapped
/// for its mirror image, when that is allowed and scores about as well, so that symmetric
/// models are shown from the same side every time.
template <class Allowed>
Candidate viewersSide(const Selector& s, Candidate chosen, const std::vector<SymmetryPlane>& planes,
                      const std::vector<float>& wMax, const Allowed& allowed) {
    for (const auto& p : planes) {
        if (dot(chosen.dir, p.normal) > -0.035f) continue;  // on the plane (2°) or the kept side
        Vec3f mirrored = normalizedOr(chosen.dir - p.normal * (2 * dot(chosen.dir, p.normal)), chosen.dir);
        if (!allowed(mirrored)) continue;
        std::vector<float> w = s.weights(mirrored);
        double score = gain(*s.interest, w, wMax);
        if (score >= 0.9 * chosen.score) chosen = {mirrored, std::move(w), score};
    }
    return chosen;
}

/// Every directed edge (a, b) has exactly one twin (b, a), and the enclosed signed volume is
/// positive: watertight, consistently oriented, normals pointing out.
bool isClosedAndOutward(const TriangleMesh& m) {
    double volume = 0;
    for (const auto& t : m.triangles)
        volume += double(dot(m.positions[t[0]], cross(m.positions[t[1]], m.positions[t[2]])));
    if (!(volume > 0)) return false;
    std::vector<uint64_t> edges;
    edges.reserve(3 * m.triangles.size());
    for (const auto& t : m.triangles)
        for (int k = 0; k < 3; ++k) edges.push_back(uint64_t(t[size_t(k)]) << 32 | t[size_t((k + 1) % 3)]);
    std::sort(edges.begin(), edges.end());
    if (std::adjacent_find(edges.begin(), edges.end()) != edges.end()) return false;
    for (uint64_t e : edges)
        if (!std::binary_search(edges.begin(), edges.end(), (e << 32) | (e >> 32))) return false;
    return !edges.empty();
}

/// Whether d looks at one of `faces` (unit normals) within `deg` of square-on, from either side.
bool squareOn(Vec3f d, const std::vector<Vec3f>& faces, float deg) {
    const float c = std::cos(deg * kDegree);
    for (Vec3f n : faces)
        if (std::fabs(dot(d, n)) > c) return true;
    return false;
}

/// The normal of the plate (a flat face holding plateShare of the area) that the whole model lies
/// within pictureDepth × radius of, if any: a flat picture.
std::optional<Vec3f> flatPicture(const TriangleMesh& m, const std::vector<Vec3f>& faces, const std::vector<float>& shares,
                                 float radius, const ViewOptions& o) {
    if (m.positions.empty()) return std::nullopt;
    for (size_t k = 0; k < faces.size(); ++k) {
        if (shares[k] < o.plateShare) continue;
        float lo = INFINITY, hi = -INFINITY;
        for (Vec3f p : m.positions) lo = std::min(lo, dot(p, faces[k])), hi = std::max(hi, dot(p, faces[k]));
        if (hi - lo <= o.pictureDepth * radius) return faces[k];
    }
    return std::nullopt;
}

void validate(const ViewOptions& o) {
    auto bad = [](const std::string& what) { throw Error(ErrorCode::InvalidInput, "views: " + what); };
    if (o.candidates < 1 || o.candidates > 100000) bad("candidates must be in 1..100000");
    if (o.maxViews < 1 || o.maxViews > 64) bad("max views must be in 1..64");
    if (!(o.minElevationDeg >= -90 && o.maxElevationDeg <= 90 && o.minElevationDeg <= o.maxElevationDeg))
        bad("the elevation range must lie in [-90, 90] with min <= max");
    if (!(o.distanceFactor >= 1) || !std::isfinite(o.distanceFactor)) bad("the distance factor must be >= 1");
    if (!(o.refineStepDeg >= 0.1f && o.refineStepDeg <= 45)) bad("the refinement step must be in 0.1..45 degrees");
    if (!(o.priorSquareOnDeg >= 0 && o.priorSquareOnDeg < 90)) bad("the square-on angle must be in [0, 90) degrees");
    if (!(o.priorFlatFaceShare > 0 && o.priorFlatFaceShare <= 1)) bad("the flat face share must be in (0, 1]");
    if (!(o.plateGrazingDeg >= 0 && o.plateGrazingDeg < 90)) bad("the plate grazing angle must be in [0, 90) degrees");
    if (!(o.pictureDepth >= 0 && o.pictureDepth <= 1)) bad("the picture depth must be in [0, 1]");
    if (!(o.pictureSquareOnDeg > 0 && o.pictureSquareOnDeg < 90)) bad("the picture square-on angle must be in (0, 90) degrees");
    if (!(o.hedgeOppositeDeg >= 0 && o.hedgeOppositeDeg < 90)) bad("the hedge's opposite angle must be in [0, 90) degrees");
    if (!(o.priorFrontConeDeg >= 0 && o.priorFrontConeDeg < 90)) bad("the front cone must be in [0, 90) degrees");
    if (!(o.priorProfilePull >= 0 && o.priorProfilePull <= 1)) bad("the profile pull must be in [0, 1]");
    if (!isFinite(o.up) || length(o.up) == 0) bad("up must be a non-zero vector");
}

/// The front of a model standing with `up` up: of its symmetry planes, the first that is
/// vertical; the end of its horizontal axis that the interest leans to. None without a
/// vertical plane or a clear lean.
bool interestFront(const std::vector<Vec3f>& points, const std::vector<float>& interest, Vec3f center,
                   const std::vector<SymmetryPlane>& planes, Vec3f up, float radius, float lean, Vec3f& front,
                   float& measured) {
    for (const auto& p : planes) {
        if (std::fabs(dot(p.normal, up)) > std::sin(10 * kDegree)) continue;
        const Vec3f axis = normalizedOr(cross(p.normal, up), {});
        if (length(axis) == 0) continue;
        double weighted = 0, weights = 0, plain = 0;
        for (size_t i = 0; i < points.size(); ++i) {
            const double t = dot(points[i] - center, axis);
            weighted += interest[i] * t, weights += interest[i], plain += t;
        }
        if (!(weights > 0) || points.empty()) return false;
        const double shift = weighted / weights - plain / double(points.size());
        measured = float(std::fabs(shift) / radius);
        if (std::fabs(shift) < lean * radius) return false;
        front = shift > 0 ? axis : axis * -1.f;
        return true;
    }
    return false;
}

/// Horizontal angle between d and the front (degrees; 0 for a vertical d).
float azimuthFromFront(const Frame& f, Vec3f front, Vec3f d) {
    const Vec3f h = d - f.up * dot(d, f.up);
    if (length(h) < 1e-4f) return 0;
    return std::acos(std::clamp(dot(normalizedOr(h, front), front), -1.f, 1.f)) / kDegree;
}

/// Eq. 8's score of every candidate direction (nothing seen yet).
std::vector<double> firstScores(const std::vector<float>& interest, const std::vector<std::vector<float>>& w) {
    const std::vector<float> none(interest.size(), 0.f);
    std::vector<double> out(w.size());
    for (size_t c = 0; c < w.size(); ++c) out[c] = gain(interest, w[c], none);
    return out;
}

}  // namespace

void applyUpPolicy(ViewOptions& o, ModelFormat format, const std::optional<Vec3f>& asked) {
    const UpConvention convention = formatUpConvention(format);
    o.up = asked ? *asked : convention.up;
    o.estimateUp = !asked && convention.mayOverturn;
    o.upFromRequest = asked.has_value();
}

std::vector<Vec3f> broadFlatFaces(const TriangleMesh& mesh, float minShare, std::vector<float>* shares) {
    // Normals as cells of a lattice over [-1, 1]³, 0.05 wide (about 3° of normal); a face's
    // triangles whose normals straddle a cell wall are gathered with the cell's 26 neighbours,
    // and a plane direction is a cell's neighbourhood together with its opposite cell's (a face
    // and its parallel opposite, or one face whose triangles are wound either way, are one
    // direction). Axis-aligned normals fall on cell centres. The lattice is dense (41³ cells,
    // about 1.4 MB): one pass over the triangles, no lookups.
    constexpr float kCell = 0.05f;
    constexpr int kHalf = 20, kSide = 2 * kHalf + 1;
    struct Cell {
        double area = 0;
        Vec3f weighted{0, 0, 0};  // Σ area · normal
    };
    std::vector<Cell> cells(size_t(kSide) * kSide * kSide);
    auto index = [&](int x, int y, int z) { return (size_t(x + kHalf) * kSide + size_t(y + kHalf)) * kSide + size_t(z + kHalf); };
    auto coordinate = [&](float c) { return std::clamp(int(std::lround(c / kCell)), -kHalf, kHalf); };
    double total = 0;
    std::vector<size_t> occupied;
    for (const auto& t : mesh.triangles) {
        const Vec3f c = cross(mesh.positions[t[1]] - mesh.positions[t[0]], mesh.positions[t[2]] - mesh.positions[t[0]]);
        const double area = 0.5 * double(length(c));
        if (!(area > 0) || !std::isfinite(area)) continue;
        const Vec3f n = c * float(0.5 / area);
        Cell& cell = cells[index(coordinate(n.x), coordinate(n.y), coordinate(n.z))];
        if (cell.area == 0) occupied.push_back(size_t(&cell - cells.data()));
        cell.area += area, cell.weighted = cell.weighted + n * float(area);
        total += area;
    }
    std::vector<Vec3f> faces;
    if (!(total > 0)) return faces;
    std::sort(occupied.begin(), occupied.end());  // the scan's order, hence ties, fixed
    // Visits the cells of the 3 × 3 × 3 neighbourhoods of a cell and of its opposite, with the
    // sign that turns the opposite's normals round.
    auto around = [&](size_t at, auto&& visit) {
        const int x = int(at / (kSide * kSide)) - kHalf, y = int(at / kSide % kSide) - kHalf, z = int(at % kSide) - kHalf;
        for (int dx = -1; dx <= 1; ++dx)
            for (int dy = -1; dy <= 1; ++dy)
                for (int dz = -1; dz <= 1; ++dz) {
                    const int cx = x + dx, cy = y + dy, cz = z + dz;
                    if (std::abs(cx) > kHalf || std::abs(cy) > kHalf || std::abs(cz) > kHalf) continue;
                    // A unit normal's cell lies at least 11 cells from the centre, so the two
                    // neighbourhoods never meet.
                    visit(cells[index(cx, cy, cz)], 1.f);
                    visit(cells[index(-cx, -cy, -cz)], -1.f);
                }
    };
    // Greedily: the plane direction holding the most area, while that is broad enough; its
    // cells are then taken out.
    while (true) {
        double bestArea = 0;
        size_t best = 0;
        for (size_t at : occupied) {
            double sum = 0;
            around(at, [&](const Cell& c, float) { sum += c.area; });
            if (sum > bestArea) bestArea = sum, best = at;
        }
        if (!(bestArea >= double(minShare) * total)) break;
        Vec3f sum{0, 0, 0};
        around(best, [&](Cell& c, float sign) { sum = sum + c.weighted * sign, c = Cell{}; });
        faces.push_back(normalizedOr(sum, {0, 1, 0}));
        if (shares) shares->push_back(float(bestArea / total));
    }
    return faces;
}

std::vector<Vec3f> fibonacciDirections(int count, Vec3f up) {
    Frame f = makeFrame(up, {0, 0, 1});
    std::vector<Vec3f> out;
    const float golden = kPi * (3 - std::sqrt(5.f));
    for (int i = 0; i < count; ++i) {
        float y = 1 - (2 * float(i) + 1) / float(count);
        float r = std::sqrt(std::max(0.f, 1 - y * y));
        float phi = golden * float(i);
        out.push_back(normalizedOr(f.right * (r * std::sin(phi)) + f.up * y + f.front * (r * std::cos(phi)), f.up));
    }
    return out;
}

ViewResult selectViews(const TriangleMesh& occluderMesh, const Sphere& bound, const TriangleMesh& samples,
                       const std::vector<float>& interestIn, const ViewOptions& o, const std::vector<Vec3f>& limbTips) {
    validate(o);
    if (interestIn.size() != samples.positions.size())
        throw Error(ErrorCode::Internal, "views: one interest value per sample vertex expected");
    ViewResult r;
    r.center = bound.center;
    r.radius = bound.radius > 0 ? bound.radius : 1;

    // The symmetry planes and the visibility from every candidate do not depend on each other:
    // they run side by side, so that the symmetry search's many small loops (a few hundred
    // closest-point queries each, with serial steps between them) overlap the rays.
    auto start = std::chrono::steady_clock::now();
    double symmetryMs = 0;
    auto symmetry = [&] {
        const auto begin = std::chrono::steady_clock::now();
        r.symmetryPlanes = detectSymmetryPlanes(samples, r.radius, o.symmetry);
        symmetryMs = msSince(begin);
    };

    // Visibility from every candidate on the sphere, whatever the up: the up estimate reads it.
    const std::vector<Vec3f> normals = areaWeightedNormals(samples);
    Occluder occluder(occluderMesh);
    Selector sel{occluder, samples.positions, normals, &interestIn, {}, r.center, o.distanceFactor * r.radius,
                 o.visibilityOffset * r.radius, true, {}, 1.f};
    // On a closed surface whose normals point out, what faces away is hidden by the surface
    // itself: no rays for it. (Wound inwards, or open, everything is tested two-sided.)
    sel.twoSided = !isClosedAndOutward(samples);
    if (sel.twoSided && o.insideWeight < 1) {
        sel.outside = outsideSides(samples.positions, normals);
        sel.insideWeight = o.insideWeight;
    }
    sel.mask.resize(interestIn.size());
    for (size_t i = 0; i < interestIn.size(); ++i) sel.mask[i] = interestIn[i] > 0;
    const std::vector<Vec3f> sphere = fibonacciDirections(o.candidates, makeFrame(o.up, o.front).up);
    std::vector<std::vector<float>> sphereW(sphere.size());
    // What is never looked from needs no rays: with the up fixed (glTF, a request), the
    // candidates outside the elevation range; the up estimate reads them all.
    const Frame fixedFrame = makeFrame(o.up, o.front);
    auto needed = [&](size_t c) {
        if (o.estimateUp) return true;
        const float e = elevationDeg(fixedFrame, sphere[c]);
        return e >= o.minElevationDeg - 1e-3f && e <= o.maxElevationDeg + 1e-3f;
    };
    auto sphereWeights = [&] {
        tbb::parallel_for(size_t(0), sphere.size(), [&](size_t c) {
            sphereW[c] = needed(c) ? sel.weights(sphere[c]) : std::vector<float>(samples.positions.size(), 0.f);
        });
    };
    double visibilityMs = 0;
    auto visibility = [&] {
        const auto begin = std::chrono::steady_clock::now();
        sphereWeights();
        visibilityMs = msSince(begin);
    };
    const double setupMs = msSince(start);
    tbb::parallel_invoke(symmetry, visibility);
    r.timingsMs["symmetry"] = symmetryMs;
    r.timingsMs["visibility"] = setupMs + visibilityMs;  // with the occluder's BVH

    // The broad flat faces: the camera prior turns from them, and a part that has them is set
    // down on one rather than stood up tall (UprightInput::flatFaced).
    std::vector<float> faceShares;
    std::vector<Vec3f> flatFaces;
    if (o.cameraPrior || o.estimateUp) {
        start = std::chrono::steady_clock::now();
        flatFaces = broadFlatFaces(occluderMesh, o.priorFlatFaceShare, &faceShares);
        r.timingsMs["flat_faces"] = msSince(start);
    }
    start = std::chrono::steady_clock::now();
    const std::vector<double> sphereScores = firstScores(interestIn, sphereW);
    r.upEstimate = estimateUp({occluderMesh, r.radius, r.symmetryPlanes, sphere, sphereScores, &limbTips, !flatFaces.empty()},
                              o.up, o.estimateUp, o.upright);
    if (o.upFromRequest) r.upEstimate.source = UpSource::Request;
    r.timingsMs["upright"] = msSince(start);
    const Frame frame = makeFrame(r.upEstimate.up, o.front);
    r.up = frame.up;

    orientTowardsViewer(r.symmetryPlanes, frame.front, frame.up);
    const bool zeroFarSide = o.symmetry.handling == SymmetryHandling::ZeroFarSide;
    std::vector<float> interest =
        zeroFarSide ? keepOneSide(samples.positions, interestIn, r.symmetryPlanes, o.symmetry.tolerance * r.radius)
                    : interestIn;
    const MirrorCredit mirrors = zeroFarSide ? MirrorCredit{} : MirrorCredit(samples, r.symmetryPlanes);
    double total = 0;
    for (float v : interest) total += v;
    if (!(total > 0)) {  // nothing interesting (or all of it zeroed): show the most surface
        interest.assign(interest.size(), 1.f);
        total = double(interest.size());
        sel.mask.assign(interest.size(), true);
        sphereWeights();
    }
    sel.interest = &interest;  // the selection's own interest from here on
    r.hasFront = interestFront(samples.positions, interest, r.center, r.symmetryPlanes, frame.up, r.radius,
                               o.frontLean, r.front, r.frontLean);

    if (o.cameraPrior) r.flatFaces = flatFaces, r.picture = flatPicture(occluderMesh, flatFaces, faceShares, r.radius, o);
    // A plate (most of its surface one flat face) seen edge-on shows its rim, not its form.
    auto grazesAPlate = [&](Vec3f d) {
        for (size_t k = 0; k < r.flatFaces.size(); ++k)
            if (faceShares[k] >= o.plateShare && std::fabs(dot(d, r.flatFaces[k])) < std::sin(o.plateGrazingDeg * kDegree))
                return true;
        return false;
    };
    auto allowed = [&](Vec3f d) {
        float e = elevationDeg(frame, d);
        return e >= o.minElevationDeg - 1e-3f && e <= o.maxElevationDeg + 1e-3f && !grazesAPlate(d);
    };
    std::vector<Vec3f> dirs;
    std::vector<std::vector<float>> w;
    for (size_t c = 0; c < sphere.size(); ++c)
        if (allowed(sphere[c])) dirs.push_back(sphere[c]), w.push_back(sphereW[c]);
    if (dirs.empty()) {  // a narrow band between the Fibonacci rows: the band's middle, facing front
        float e = 0.5f * (o.minElevationDeg + o.maxElevationDeg) * kDegree;
        dirs.push_back(frame.front * std::cos(e) + frame.up * std::sin(e));
        w.push_back(sel.weights(dirs.back()));
    }

    // A picture's two square-on directions, each raised or lowered to what the horizon and the
    // elevation limits allow, are candidates of their own: 200 Fibonacci directions leave about
    // one within pictureSquareOnDeg, often on the picture's weak side.
    // None when the limits allow nothing from the horizon up.
    std::vector<Vec3f> squareOnDirs;
    if (r.picture && o.maxElevationDeg >= 0)
        for (Vec3f n : {*r.picture, *r.picture * -1.f}) {
            const Vec3f d = clampElevation(frame, n, std::max(0.f, o.minElevationDeg), o.maxElevationDeg);
            if (!allowed(d)) continue;
            squareOnDirs.push_back(d);
            dirs.push_back(d), w.push_back(sel.weights(d));
        }
    auto nearSquareOn = [&](Vec3f d) {
        return std::any_of(squareOnDirs.begin(), squareOnDirs.end(),
                           [&](Vec3f s) { return dot(d, s) >= std::cos(o.pictureSquareOnDeg * kDegree); });
    };

    // The camera prior's constraints on the first view, strictest first; the last allows all.
    const float bandLo = std::max(o.priorMinElevationDeg, o.minElevationDeg);
    const float bandHi = std::min(o.priorMaxElevationDeg, o.maxElevationDeg);
    const bool band = o.cameraPrior && bandLo <= bandHi;
    auto inBand = [&](Vec3f d) {
        const float e = elevationDeg(frame, d);
        return allowed(d) && e >= bandLo - 1e-3f && e <= bandHi + 1e-3f;
    };
    auto facing = [&](Vec3f d) { return inBand(d) && azimuthFromFront(frame, r.front, d) <= 90.f + 1e-3f; };
    // Past the three-quarter front, towards the profile, a view must show more to be taken.
    auto profileLean = [&](Vec3f d) {
        const double past = std::max(0.0, double(azimuthFromFront(frame, r.front, d)) - o.priorFrontConeDeg) /
                            (90.0 - double(o.priorFrontConeDeg));
        return std::max(0.0, 1 - o.priorProfilePull * past * past);
    };
    auto turned = [&](const std::function<bool(Vec3f)>& rule) -> std::function<bool(Vec3f)> {
        return [&, rule](Vec3f d) { return rule(d) && !squareOn(d, r.flatFaces, o.priorSquareOnDeg); };
    };
    const std::optional<Vec3f> hedge = hedgedUp(r.upEstimate, o);
    const Frame hedgeFrame = makeFrame(hedge.value_or(frame.up), o.front);
    auto aboveHedge = [&](Vec3f d) { return elevationDeg(hedgeFrame, d) >= -1e-3f; };
    auto hedged = [&](const std::function<bool(Vec3f)>& rule) -> std::function<bool(Vec3f)> {
        return [&, rule](Vec3f d) { return rule(d) && aboveHedge(d); };
    };
    // Each rule says whether it is the picture's (square-on, at no usual height), hedged, or
    // the front's (its views lean to the three-quarter front).
    struct FirstRule {
        std::function<bool(Vec3f)> admits;
        bool picture = false, hedged = false, front = false;
    };
    std::vector<FirstRule> firstRules;
    // The picture's rule is first (when there is one): from the horizon up, a picture on a wall
    // is not shot from below. A picture is never turned from its face.
    if (!squareOnDirs.empty())
        firstRules.push_back({[&](Vec3f d) { return allowed(d) && elevationDeg(frame, d) >= -1e-3f && nearSquareOn(d); }, true});
    const bool turns = !r.flatFaces.empty() && !r.picture;
    std::vector<FirstRule> bandRules;
    if (band && r.hasFront) {
        if (turns) bandRules.push_back({turned(facing), false, false, true});
        bandRules.push_back({facing, false, false, true});
    }
    if (band) {
        if (turns) bandRules.push_back({turned(inBand)});
        bandRules.push_back({inBand});
    }
    if (hedge)
        for (const auto& rule : bandRules) firstRules.push_back({hedged(rule.admits), false, true, rule.front});
    for (const auto& rule : bandRules) firstRules.push_back(rule);
    firstRules.push_back({allowed});
    // The first view's lean to the usual height, and under the front's rules to the
    // three-quarter front; none for the picture's rule (square-on, at no usual height).
    auto leanOf = [&](const FirstRule& firstRule) -> std::function<double(Vec3f)> {
        if (!o.cameraPrior || firstRule.picture) return nullptr;
        return [&, front = firstRule.front](Vec3f d) {
            const double off = (elevationDeg(frame, d) - o.priorPreferredElevationDeg) / 25.0;
            return std::max(0.0, 1 - o.priorElevationPull * off * off) * (front ? profileLean(d) : 1.0);
        };
    };
    const float spacing = std::sqrt(4 * kPi / float(o.candidates));  // mean angular spacing
    double selectMs = 0, refineMs = 0;
    std::vector<float> wMax(interest.size(), 0.f);
    double covered = 0;
    while (int(r.views.size()) < o.maxViews) {
        start = std::chrono::steady_clock::now();
        std::vector<double> scores(dirs.size());
        tbb::parallel_for(size_t(0), dirs.size(), [&](size_t c) { scores[c] = gain(interest, w[c], wMax); });
        size_t best = size_t(std::max_element(scores.begin(), scores.end()) - scores.begin());
        // The first view: the best under the strictest rule that still sees priorEscape of the
        // best anywhere.
        std::function<bool(Vec3f)> rule = allowed;
        std::function<double(Vec3f)> lean;  // the chosen first rule's (leanOf); none for later views
        bool byPicture = false;  // the first view chosen by the picture's rule: square-on, at no usual height
        bool byHedge = false;    // the first view chosen by a hedged rule: above the runner-up's horizon too
        if (r.views.empty())
            for (const FirstRule& candidateRule : firstRules) {
                const auto ruleLean = leanOf(candidateRule);
                auto preferred = [&](size_t c) { return ruleLean ? scores[c] * ruleLean(dirs[c]) : scores[c]; };
                size_t ruleBest = dirs.size();
                for (size_t c = 0; c < dirs.size(); ++c)
                    if (candidateRule.admits(dirs[c]) && (ruleBest == dirs.size() || preferred(c) > preferred(ruleBest))) ruleBest = c;
                if (ruleBest < dirs.size() && scores[ruleBest] >= o.priorEscape * scores[best]) {
                    best = ruleBest, rule = candidateRule.admits, lean = ruleLean;
                    byPicture = candidateRule.picture, byHedge = candidateRule.hedged;
                    break;
                }
            }
        selectMs += msSince(start);
        // Second rule: a view that adds at most gainStop of the interest is not worth showing.
        if (!r.views.empty() && scores[best] <= o.gainStop * total) break;
        if (!(scores[best] > 0)) break;

        start = std::chrono::steady_clock::now();
        Candidate chosen{dirs[best], w[best], scores[best]};
        if (o.refine) {
            std::vector<Vec3f> around;
            for (Vec3f d : neighbourhood(dirs[best], frame, spacing, o.refineStepDeg * kDegree))
                if (rule(d)) around.push_back(d);
            Candidate refined = bestOf(sel, around, wMax, lean);
            const double leanChosen = lean ? lean(chosen.dir) : 1, leanRefined = lean ? lean(refined.dir) : 1;
            if (refined.score * leanRefined > chosen.score * leanChosen) chosen = std::move(refined);
        }
        // A mirror image is as good a view. A first view is not mirrored out of the picture's
        // rule, nor below the horizon from above it (mirrored in a tilted plane, an STL's single
        // facet was seen from 6° below).
        const float chosenElevation = elevationDeg(frame, chosen.dir);
        auto mirrorAllowed = [&](Vec3f d) {
            if (!r.views.empty() || !o.cameraPrior) return allowed(d);
            if (byPicture) return rule(d);
            return allowed(d) && elevationDeg(frame, d) >= std::min(0.f, chosenElevation) - 1e-3f && (!byHedge || aboveHedge(d));
        };
        if (!zeroFarSide) chosen = viewersSide(sel, chosen, r.symmetryPlanes, wMax, mirrorAllowed);
        refineMs += msSince(start);

        View v;
        v.direction = chosen.dir;
        v.position = r.center + chosen.dir * sel.distance;
        v.azimuthDeg = azimuthDeg(frame, chosen.dir);
        v.elevationDeg = elevationDeg(frame, chosen.dir);
        v.score = float(chosen.score);
        v.interestGain = float(chosen.score / total);
        v.candidateGain = float(scores[best] / total);
        if (r.views.empty() && byHedge) r.hedgedUp = hedge;
        r.views.push_back(v);
        covered += chosen.score;
        mirrors.credit(wMax, chosen.w);
        // First rule: the views so far cover coverageStop of the interest.
        if (covered >= o.coverageStop * total) break;
    }
    if (r.views.empty()) {  // nothing scored (a degenerate surface): still one sensible view
        float e = std::clamp(20.f, o.minElevationDeg, o.maxElevationDeg) * kDegree;
        View v;
        v.direction = normalizedOr(frame.front * std::cos(e) + frame.up * std::sin(e), frame.front);
        v.position = r.center + v.direction * sel.distance;
        v.azimuthDeg = azimuthDeg(frame, v.direction);
        v.elevationDeg = elevationDeg(frame, v.direction);
        r.views.push_back(v);
    }
    r.coveredInterest = float(covered / total);
    r.timingsMs["selection"] = selectMs;
    r.timingsMs["refinement"] = refineMs;
    return r;
}

ViewResult cameraPriorViews(const Sphere& bound, const ViewOptions& o) {
    validate(o);
    ViewResult r;
    r.center = bound.center;
    r.radius = bound.radius > 0 ? bound.radius : 1;
    const Frame frame = makeFrame(o.up, o.front);
    r.up = frame.up;
    r.upEstimate.up = frame.up;
    r.upEstimate.runnerUp = frame.up;
    r.upEstimate.source = o.upFromRequest ? UpSource::Request : UpSource::Format;
    float lo = o.minElevationDeg, hi = o.maxElevationDeg;
    if (o.cameraPrior && std::max(lo, o.priorMinElevationDeg) <= std::min(hi, o.priorMaxElevationDeg))
        lo = std::max(lo, o.priorMinElevationDeg), hi = std::min(hi, o.priorMaxElevationDeg);
    const float elevation = std::clamp(o.priorPreferredElevationDeg, lo, hi) * kDegree;
    const float azimuth = (o.cameraPrior ? o.priorFrontConeDeg : 0.f) * kDegree;
    for (int i = 0; i < std::min(o.maxViews, 2); ++i) {
        const float a = azimuth + float(i) * kPi;
        View v;
        v.direction = normalizedOr((frame.front * std::cos(a) + frame.right * std::sin(a)) * std::cos(elevation) +
                                       frame.up * std::sin(elevation),
                                   frame.front);
        v.position = r.center + v.direction * (o.distanceFactor * r.radius);
        v.azimuthDeg = azimuthDeg(frame, v.direction);
        v.elevationDeg = elevationDeg(frame, v.direction);
        r.views.push_back(v);
    }
    return r;
}

std::vector<Vec3f> limbTips(const Surface& surface, const RoiResult& roi) {
    std::vector<Vec3f> tips;
    for (uint32_t v : roi.extremeVertices)
        if (v < surface.mesh.positions.size()) tips.push_back(surface.mesh.positions[v]);
    return tips;
}

ViewResult selectViews(const Surface& surface, const RoiResult& roi, const ViewOptions& o) {
    validate(o);
    const std::vector<Vec3f> tips = limbTips(surface, roi);
    // The working mesh is the samples: on a coarse mesh its long edges were split
    // (RoiOptions::longEdgeFactor), so Eq. 8 sums a box's faces, not its 8 corners.
    if (!roi.working.mesh.positions.empty())
        return selectViews(surface.mesh, surface.boundingSphere, roi.working.mesh, roi.working.interest, o, tips);
    return selectViews(surface.mesh, surface.boundingSphere, surface.mesh, roi.interest, o, tips);
}

}  // namespace vantage::engine
