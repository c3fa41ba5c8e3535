// The world-space welded surface: instances expanded, vertices welded, normals, components,
// bounds and the tight bounding sphere.
#include "vantage/engine/mesh/prepare.hpp"

#include "vantage/engine/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

namespace vantage::engine {
namespace {

uint64_t mix(uint64_t x) {  // splitmix64's finaliser
    x ^= x >> 30;
    x *= 0xbf58476d1ce4e5b9ull;
    x ^= x >> 27;
    x *= 0x94d049bb133111ebull;
    return x ^ (x >> 31);
}

uint64_t cellKey(int64_t x, int64_t y, int64_t z) {
    return mix(uint64_t(x) * 0x9E3779B97F4A7C15ull ^ mix(uint64_t(y) + 0x632BE59BD9B4E019ull) ^ mix(uint64_t(z) ^ 0x85EBCA77C2B2AE63ull));
}

/// Open-addressing map from cell key to the newest welded vertex of that cell. Written here
/// rather than std::unordered_map: one probe sequence in a flat array is several times faster
/// for the millions of lookups a large model needs.
class CellTable {
  public:
    explicit CellTable(size_t expected) {
        size_t n = 16;
        while (n < 2 * expected) n <<= 1;
        keys_.assign(n, 0);
        values_.assign(n, UINT32_MAX);
        mask_ = n - 1;
    }
    /// The slot of `key`: its value is UINT32_MAX when the key is absent.
    uint32_t& slot(uint64_t key) {
        key |= 1;  // 0 marks an empty slot
        for (size_t i = size_t(key) & mask_;; i = (i + 1) & mask_) {
            if (keys_[i] == key) return values_[i];
            if (keys_[i] == 0) {
                keys_[i] = key;
                return values_[i];
            }
        }
    }
    uint32_t find(uint64_t key) const {
        key |= 1;
        for (size_t i = size_t(key) & mask_;; i = (i + 1) & mask_) {
            if (keys_[i] == key) return values_[i];
            if (keys_[i] == 0) return UINT32_MAX;
        }
    }

  private:
    std::vector<uint64_t> keys_;
    std::vector<uint32_t> values_;
    size_t mask_;
};

}  // namespace

std::vector<uint32_t> weldPositions(const std::vector<Vec3f>& positions, float tolerance, std::vector<Vec3f>& welded) {
    welded.clear();
    std::vector<uint32_t> of(positions.size());
    // Cells eight times the tolerance: a match can only lie in a neighbour cell along an axis
    // where the point is within the tolerance of its cell's border, so a point probes about two
    // cells on average (larger cells chain more vertices in dense regions). Each cell chains its welded vertices through `next`; keys are hashed cell
    // coordinates (a collision only lengthens a chain: the distance test decides).
    const double tol = tolerance > 0 ? double(tolerance) : 0.0;
    const double cell = tol > 0 ? 8.0 * tol : 1.0;
    const double inv = 1.0 / cell;
    CellTable head(positions.size());
    std::vector<uint32_t> next;
    next.reserve(positions.size());
    for (size_t i = 0; i < positions.size(); ++i) {
        const Vec3f& p = positions[i];
        double c[3] = {std::floor(p.x * inv), std::floor(p.y * inv), std::floor(p.z * inv)};
        int lo[3], hi[3];
        for (int k = 0; k < 3; ++k) {
            double f = p[k] - c[k] * cell;  // position inside the cell, in [0, cell)
            lo[k] = tol > 0 && f <= tol ? -1 : 0;
            hi[k] = tol > 0 && f >= cell - tol ? 1 : 0;
        }
        uint32_t match = UINT32_MAX;
        for (int dx = lo[0]; dx <= hi[0]; ++dx)
            for (int dy = lo[1]; dy <= hi[1]; ++dy)
                for (int dz = lo[2]; dz <= hi[2]; ++dz) {
                    uint32_t first = head.find(cellKey(int64_t(c[0]) + dx, int64_t(c[1]) + dy, int64_t(c[2]) + dz));
                    for (uint32_t w = first; w != UINT32_MAX; w = next[w]) {
                        Vec3f d = welded[w] - p;
                        if (double(d.x) * d.x + double(d.y) * d.y + double(d.z) * d.z <= tol * tol && w < match) match = w;
                    }
                }
        if (match == UINT32_MAX) {
            match = uint32_t(welded.size());
            welded.push_back(p);
            uint32_t& newest = head.slot(cellKey(int64_t(c[0]), int64_t(c[1]), int64_t(c[2])));
            next.push_back(newest);
            newest = match;
        }
        of[i] = match;
    }
    return of;
}

double normalizeScale(Scene& scene, double minDiagonal, double maxDiagonal) {
    // In double: a model at 1e-38 is at the edge of float's normal range.
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (const auto& inst : scene.instances)
        for (const auto& prim : scene.meshes[size_t(inst.mesh)].primitives)
            for (const auto& p : prim.positions)
                for (int r = 0; r < 3; ++r) {
                    const double w = double(inst.transform(r, 0)) * p[0] + double(inst.transform(r, 1)) * p[1] +
                                     double(inst.transform(r, 2)) * p[2] + double(inst.transform(r, 3));
                    lo[r] = std::min(lo[r], w), hi[r] = std::max(hi[r], w);
                }
    const double diagonal = std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) + (hi[2] - lo[2]) * (hi[2] - lo[2]));
    if (!std::isfinite(diagonal) || diagonal == 0 || (diagonal >= minDiagonal && diagonal <= maxDiagonal)) return 1;
    const double factor = 1 / diagonal;
    auto scaled = [&](const Mat4f& m) {
        Mat4f out = m;
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 4; ++c) out(r, c) = float(double(m(r, c)) * factor);
        return out;
    };
    for (auto& inst : scene.instances) inst.transform = scaled(inst.transform);
    for (auto& cam : scene.cameras)
        for (int r = 0; r < 3; ++r) cam.transform(r, 3) = float(double(cam.transform(r, 3)) * factor);
    return factor;
}

namespace {

/// A scene of point sets: the distinct world points, their bounds and bounding sphere.
Surface preparePoints(const Scene& scene, const PrepareOptions& options) {
    Surface s;
    std::vector<Vec3f> world;
    world.reserve(scene.worldPointCount());
    Bounds3f inputBounds;
    for (const auto& inst : scene.instances)
        for (const auto& prim : scene.meshes[size_t(inst.mesh)].primitives) {
            if (!prim.points) continue;
            for (const auto& p : prim.positions) {
                Vec3f w = transformPoint(inst.transform, p);
                if (!isFinite(w)) throw Error(ErrorCode::InvalidInput, "a point is not finite in world space");
                world.push_back(w);
                inputBounds.add(w);
            }
        }
    s.inputVertices = world.size();
    s.weldedOf = weldPositions(world, options.weldTolerance * length(inputBounds.diagonal()), s.mesh.positions);
    if (s.mesh.positions.size() < 2)
        throw Error(ErrorCode::Unprocessable, "every point of the point cloud is at the same place (" +
                                                  std::to_string(world.size()) + " points): nothing to frame");
    for (const auto& p : s.mesh.positions) s.bounds.add(p);
    s.boundingSphere = minimalBoundingSphere(s.mesh.positions);
    return s;
}

}  // namespace

Surface prepare(const Scene& scene, const PrepareOptions& options) {
    Surface s;
    std::vector<Vec3f> world;
    std::vector<std::array<uint32_t, 3>> triangles;
    size_t nVertices = 0, nTriangles = 0;
    for (const auto& inst : scene.instances)
        for (const auto& prim : scene.meshes[size_t(inst.mesh)].primitives) {
            nVertices += prim.positions.size();
            nTriangles += prim.triangles.size();
        }
    if (nTriangles == 0 && scene.worldPointCount() > 0) return preparePoints(scene, options);
    if (nTriangles == 0) throw Error(ErrorCode::Unprocessable, "the model has no triangles");
    world.reserve(nVertices);
    triangles.reserve(nTriangles);
    Bounds3f inputBounds;
    for (const auto& inst : scene.instances)
        for (const auto& prim : scene.meshes[size_t(inst.mesh)].primitives) {
            const uint32_t base = uint32_t(world.size());
            for (const auto& p : prim.positions) {
                Vec3f w = transformPoint(inst.transform, p);
                if (!isFinite(w)) throw Error(ErrorCode::InvalidInput, "a vertex is not finite in world space");
                world.push_back(w);
                inputBounds.add(w);
            }
            for (auto t : prim.triangles) {
                if (inst.flipsWinding) std::swap(t[1], t[2]);
                triangles.push_back({base + t[0], base + t[1], base + t[2]});
            }
        }
    s.inputVertices = world.size();

    const float diagonal = length(inputBounds.diagonal());
    std::vector<Vec3f> welded;
    std::vector<uint32_t> weldedOf = weldPositions(world, options.weldTolerance * diagonal, welded);

    // Keep only triangles that are still triangles, and only the vertices they use.
    std::vector<uint32_t> compact(welded.size(), UINT32_MAX);
    for (const auto& t : triangles) {
        uint32_t a = weldedOf[t[0]], b = weldedOf[t[1]], c = weldedOf[t[2]];
        if (a == b || b == c || a == c) continue;
        for (uint32_t* v : {&a, &b, &c}) {
            if (compact[*v] == UINT32_MAX) {
                compact[*v] = uint32_t(s.mesh.positions.size());
                s.mesh.positions.push_back(welded[*v]);
            }
            *v = compact[*v];
        }
        s.mesh.triangles.push_back({a, b, c});
    }
    if (s.mesh.triangles.empty()) throw Error(ErrorCode::Unprocessable, "every triangle of the model is degenerate");
    // Collinear triangles survive welding but show nothing: a model of only those is as
    // unprocessable as one without triangles (there would be nothing to look at or to frame).
    double area = 0;  // twice the area, in double (a model at 1e-20 units squares below float's range)
    for (const auto& t : s.mesh.triangles) {
        const Vec3f& a = s.mesh.positions[t[0]];
        const Vec3f& b = s.mesh.positions[t[1]];
        const Vec3f& c = s.mesh.positions[t[2]];
        const double u[3] = {double(b[0]) - a[0], double(b[1]) - a[1], double(b[2]) - a[2]};
        const double v[3] = {double(c[0]) - a[0], double(c[1]) - a[1], double(c[2]) - a[2]};
        const double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
        area += std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    }
    if (!(area > 1e-12 * double(diagonal) * double(diagonal)))
        throw Error(ErrorCode::Unprocessable, "every triangle of the model has zero area");
    s.weldedOf.resize(weldedOf.size());
    for (size_t i = 0; i < weldedOf.size(); ++i) s.weldedOf[i] = compact[weldedOf[i]];

    for (const auto& p : s.mesh.positions) s.bounds.add(p);
    s.normals = areaWeightedNormals(s.mesh);
    s.components = connectedComponents(s.mesh);
    s.boundingSphere = minimalBoundingSphere(s.mesh.positions);
    return s;
}

}  // namespace vantage::engine
