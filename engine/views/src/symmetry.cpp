// Reflective symmetry planes: candidates from the principal axes, scored by how far reflected
// surface samples land from the surface (Embree point queries through SurfaceLocator).
//
// Kazhdan's symmetry descriptor (the paper's [13]) is not packaged in Debian; the principal-axis
// candidates with a local search find the planes a catalog model has (a car's, a chair's, a
// face's) at a fraction of its cost.
#include "vantage/engine/views/symmetry.hpp"

#include "vantage/engine/core/sample_stream.hpp"
#include "vantage/engine/roi/surface_map.hpp"

#include <Eigen/Eigenvalues>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace vantage::engine {
namespace {

constexpr double kDegree = 3.14159265358979323846 / 180;

float triangleArea(const TriangleMesh& m, const std::array<uint32_t, 3>& t) {
    return 0.5f * length(cross(m.positions[t[1]] - m.positions[t[0]], m.positions[t[2]] - m.positions[t[0]]));
}

/// Area-uniform points on the surface.
std::vector<Vec3f> surfaceSamples(const TriangleMesh& m, int count) {
    std::vector<double> cumulative(m.triangles.size());
    double total = 0;
    for (size_t t = 0; t < m.triangles.size(); ++t) cumulative[t] = total += triangleArea(m, m.triangles[t]);
    std::vector<Vec3f> out;
    if (total <= 0) return out;
    SampleStream rng{0x5EED};
    for (int i = 0; i < count; ++i) {
        double u = (double(i) + rng.next()) / count * total;  // stratified along the area table
        size_t t = size_t(std::lower_bound(cumulative.begin(), cumulative.end(), u) - cumulative.begin());
        t = std::min(t, m.triangles.size() - 1);
        float r1 = std::sqrt(rng.next()), r2 = rng.next();
        const auto& tri = m.triangles[t];
        out.push_back(m.positions[tri[0]] * (1 - r1) + m.positions[tri[1]] * (r1 * (1 - r2)) +
                      m.positions[tri[2]] * (r1 * r2));
    }
    return out;
}

/// Area centroid and the principal axes of the surface's second moment (exact per triangle:
/// ∫ x xᵀ dA = A/12 (Σ vᵢvᵢᵀ + (Σ vᵢ)(Σ vᵢ)ᵀ) about the centroid).
void principalAxes(const TriangleMesh& m, Vec3f& centroid, Vec3f axes[3]) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    double area = 0;
    for (const auto& t : m.triangles) {
        double a = triangleArea(m, t);
        for (uint32_t v : t) c += a / 3 * Eigen::Vector3d(m.positions[v].x, m.positions[v].y, m.positions[v].z);
        area += a;
    }
    if (area > 0) c /= area;
    Eigen::Matrix3d moment = Eigen::Matrix3d::Zero();
    for (const auto& t : m.triangles) {
        double a = triangleArea(m, t);
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        for (uint32_t v : t) {
            Eigen::Vector3d p = Eigen::Vector3d(m.positions[v].x, m.positions[v].y, m.positions[v].z) - c;
            moment += a / 12 * p * p.transpose();
            sum += p;
        }
        moment += a / 12 * sum * sum.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(moment);
    centroid = {float(c.x()), float(c.y()), float(c.z())};
    for (int k = 0; k < 3; ++k) {
        Eigen::Vector3d e = solver.eigenvectors().col(2 - k);  // largest first
        axes[k] = normalizedOr(Vec3f{float(e.x()), float(e.y()), float(e.z())}, Vec3f{k == 0 ? 1.f : 0.f, k == 1 ? 1.f : 0.f, k == 2 ? 1.f : 0.f});
    }
}

/// Candidate normals: principal axes, their pairwise and triple combinations, the coordinate
/// axes; near-duplicates (within 1°) dropped.
std::vector<Vec3f> candidateNormals(const Vec3f axes[3]) {
    std::vector<Vec3f> raw = {axes[0], axes[1], axes[2]};
    for (int i = 0; i < 3; ++i)
        for (int j = i + 1; j < 3; ++j) raw.push_back(axes[i] + axes[j]), raw.push_back(axes[i] - axes[j]);
    for (float s1 : {1.f, -1.f})
        for (float s2 : {1.f, -1.f}) raw.push_back(axes[0] + axes[1] * s1 + axes[2] * s2);
    raw.push_back({1, 0, 0}), raw.push_back({0, 1, 0}), raw.push_back({0, 0, 1});
    std::vector<Vec3f> out;
    for (Vec3f n : raw) {
        n = normalizedOr(n, {1, 0, 0});
        bool duplicate = std::any_of(out.begin(), out.end(), [&](Vec3f o) { return std::fabs(dot(o, n)) > std::cos(float(kDegree)); });
        if (!duplicate) out.push_back(n);
    }
    return out;
}

class PlaneScorer {
  public:
    PlaneScorer(const TriangleMesh& mesh, std::vector<Vec3f> samples, Vec3f centroid, float radius)
        : mesh_(mesh), locator_(mesh), samples_(std::move(samples)), centroid_(centroid), radius_(radius) {}

    /// Root-mean-square distance from the first `count` samples, reflected, to the surface, /
    /// radius. RMS rather than the mean: a feature on one side only (a handle, a bump) covers
    /// little of the area but lands far from the surface when reflected.
    float score(Vec3f n, size_t count) const {
        count = std::min(count, samples_.size());
        std::vector<float> d(count);
        tbb::parallel_for(size_t(0), count, [&](size_t i) {
            Vec3f s = samples_[i];
            Vec3f r = s - n * (2 * dot(n, s - centroid_));
            SurfacePoint p = locator_.closest(r);
            const auto& t = mesh_.triangles[p.triangle];
            Vec3f q = mesh_.positions[t[0]] * p.weight[0] + mesh_.positions[t[1]] * p.weight[1] +
                      mesh_.positions[t[2]] * p.weight[2];
            d[i] = dot(r - q, r - q);
        });
        double sum = 0;
        for (float x : d) sum += x;  // in order: the same bits for any thread count
        return count ? float(std::sqrt(sum / double(count)) / radius_) : INFINITY;
    }

    /// Pattern search over the normal's tilt: 2° steps halved down to 0.25°.
    Vec3f refine(Vec3f n, size_t count) const {
        float best = score(n, count);
        for (double step = 2 * kDegree; step >= 0.25 * kDegree - 1e-12; step /= 2) {
            for (bool moved = true; moved;) {
                moved = false;
                Vec3f t1 = normalizedOr(cross(n, std::fabs(n.x) < 0.9f ? Vec3f{1, 0, 0} : Vec3f{0, 1, 0}), {0, 0, 1});
                Vec3f t2 = cross(n, t1);
                for (Vec3f t : {t1, t1 * -1.f, t2, t2 * -1.f}) {
                    Vec3f m = normalizedOr(n * float(std::cos(step)) + t * float(std::sin(step)), n);
                    float s = score(m, count);
                    if (s < best) best = s, n = m, moved = true;
                }
            }
        }
        return n;
    }

    Vec3f centroid() const { return centroid_; }

  private:
    const TriangleMesh& mesh_;
    SurfaceLocator locator_;
    std::vector<Vec3f> samples_;
    Vec3f centroid_;
    float radius_;
};

}  // namespace

std::vector<SymmetryPlane> detectSymmetryPlanes(const TriangleMesh& mesh, float radius, const SymmetryOptions& o) {
    std::vector<SymmetryPlane> accepted;
    if (!o.enabled || mesh.triangles.empty() || !(radius > 0) || o.samples <= 0) return accepted;
    Vec3f centroid, axes[3];
    principalAxes(mesh, centroid, axes);
    std::vector<Vec3f> samples = surfaceSamples(mesh, o.samples);
    if (samples.empty()) return accepted;
    PlaneScorer scorer(mesh, std::move(samples), centroid, radius);
    const size_t coarse = std::min<size_t>(256, size_t(o.samples));

    std::vector<SymmetryPlane> found;
    for (Vec3f n : candidateNormals(axes)) {
        // Only a candidate near a symmetry is worth refining; the search fixes a few degrees.
        if (scorer.score(n, coarse) > 3 * o.tolerance) continue;
        n = scorer.refine(n, coarse);
        float s = scorer.score(n, size_t(o.samples));
        if (s < o.tolerance) found.push_back({n, dot(n, centroid), s});
    }
    std::stable_sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.score < b.score; });
    const float minCos = std::cos(o.minAngleDeg * float(kDegree));
    for (const auto& p : found) {
        if (int(accepted.size()) >= o.maxPlanes) break;
        bool close = std::any_of(accepted.begin(), accepted.end(),
                                 [&](const auto& a) { return std::fabs(dot(a.normal, p.normal)) > minCos; });
        if (!close) accepted.push_back(p);
    }
    return accepted;
}

void orientTowardsViewer(std::vector<SymmetryPlane>& planes, Vec3f front, Vec3f up) {
    const Vec3f side = cross(up, front);
    for (auto& p : planes) {
        float s = 0;
        for (Vec3f axis : {front, up, side}) {
            s = dot(p.normal, axis);
            if (std::fabs(s) > 0.1f) break;
        }
        if (s < 0) p.normal = p.normal * -1.f, p.offset = -p.offset;
    }
}

std::vector<uint32_t> mirrorVertices(const TriangleMesh& mesh, const SymmetryPlane& plane) {
    std::vector<Vec3f> reflected(mesh.positions.size());
    for (size_t v = 0; v < reflected.size(); ++v)
        reflected[v] = mesh.positions[v] - plane.normal * (2 * (dot(plane.normal, mesh.positions[v]) - plane.offset));
    std::vector<uint32_t> out(reflected.size());
    if (mesh.triangles.empty()) {
        for (size_t v = 0; v < out.size(); ++v) out[v] = uint32_t(v);
        return out;
    }
    SurfaceLocator locator(mesh);
    const auto at = locator.locate(reflected);
    for (size_t v = 0; v < out.size(); ++v) {
        const auto& w = at[v].weight;
        int corner = w[0] >= w[1] && w[0] >= w[2] ? 0 : (w[1] >= w[2] ? 1 : 2);
        out[v] = mesh.triangles[at[v].triangle][size_t(corner)];
    }
    return out;
}

std::vector<float> keepOneSide(const std::vector<Vec3f>& points, std::vector<float> interest,
                               const std::vector<SymmetryPlane>& planes, float band) {
    for (size_t i = 0; i < points.size() && i < interest.size(); ++i)
        for (const auto& p : planes)
            if (dot(p.normal, points[i]) - p.offset < -band) interest[i] = 0;
    return interest;
}

}  // namespace vantage::engine
