// The world-space welded surface: instances expanded, vertices welded, normals, components,
// bounds and the tight bounding sphere.
#include "vantage/engine/mesh/prepare.hpp"

#include "vantage/engine/core/error.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <string>
#include <utility>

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

/// Open-addressing map from a cell's hash to the newest welded vertex of that cell. Written here
/// rather than std::unordered_map: one probe sequence in a flat array of 8-byte slots is several
/// times faster for the millions of lookups a large model needs. A slot keeps 32 bits of the
/// hash: two cells that share them share a chain, which only lengthens it (the distance test
/// decides). It grows at half load, so its size follows the welded vertices, not the input (an
/// STL has six corners per vertex), and stays in cache longer.
class CellTable {
  public:
    CellTable() { reset(size_t(1) << 12); }
    /// The newest welded vertex of the cell with hash `h`, or UINT32_MAX.
    uint32_t find(uint64_t h) const {
        const uint32_t tag = tagOf(h);
        for (size_t i = indexOf(tag);; i = (i + 1) & mask_) {
            if (slots_[i].tag == tag) return slots_[i].head;
            if (slots_[i].tag == 0) return UINT32_MAX;
        }
    }
    /// Makes `v` the newest vertex of the cell with hash `h`; returns the one before (or UINT32_MAX).
    uint32_t push(uint64_t h, uint32_t v) {
        const uint32_t tag = tagOf(h);
        for (size_t i = indexOf(tag);; i = (i + 1) & mask_) {
            if (slots_[i].tag == tag) return std::exchange(slots_[i].head, v);
            if (slots_[i].tag == 0) {
                slots_[i] = {tag, v};
                if (2 * ++used_ > slots_.size()) grow();
                return UINT32_MAX;
            }
        }
    }
    void prefetch(uint64_t h) const { __builtin_prefetch(&slots_[indexOf(tagOf(h))]); }

  private:
    struct Slot {
        uint32_t tag = 0;  // 0: empty
        uint32_t head = UINT32_MAX;
    };
    static uint32_t tagOf(uint64_t h) { return uint32_t(h >> 32) | 1; }
    size_t indexOf(uint32_t tag) const { return size_t(tag >> 1) & mask_; }
    void reset(size_t n) {
        slots_.assign(n, Slot{});
        mask_ = n - 1;
    }
    void grow() {
        std::vector<Slot> old = std::move(slots_);
        reset(2 * old.size());
        for (const Slot& s : old)
            if (s.tag)
                for (size_t i = indexOf(s.tag);; i = (i + 1) & mask_)
                    if (slots_[i].tag == 0) {
                        slots_[i] = s;
                        break;
                    }
    }
    std::vector<Slot> slots_;
    size_t mask_ = 0, used_ = 0;
};

/// A direct-mapped cache of recently welded positions, by their bits. A position bit-equal to
/// an earlier input's welds to the same vertex: the cells it probes are the same, and the only
/// welded vertices added since have larger indices (the smallest match wins) or are itself.
/// So a hit skips the cell probes exactly; STL's shared corners, a few facets apart, mostly hit.
class RecentPositions {
  public:
    static constexpr size_t kSize = size_t(1) << 14;  // 256 KB: in L2 beside the table's hot part
    RecentPositions() : entries_(kSize) {}
    /// The welded vertex of a bit-equal earlier position, or UINT32_MAX.
    uint32_t find(const Vec3f& p) const {
        const Entry& e = entries_[indexOf(p)];
        return e.welded != UINT32_MAX && std::memcmp(&e.p, &p, sizeof p) == 0 ? e.welded : UINT32_MAX;
    }
    void remember(const Vec3f& p, uint32_t welded) { entries_[indexOf(p)] = {p, welded}; }

  private:
    struct Entry {
        Vec3f p;
        uint32_t welded = UINT32_MAX;
    };
    static size_t indexOf(const Vec3f& p) {
        uint32_t b[3];
        std::memcpy(b, &p, sizeof b);
        return size_t(mix(uint64_t(b[0]) * 0x9E3779B97F4A7C15ull ^ uint64_t(b[1]) * 0xC2B2AE3D27D4EB4Full ^
                          uint64_t(b[2]) * 0x165667B19E3779F9ull)) &
               (kSize - 1);
    }
    std::vector<Entry> entries_;
};

}  // namespace

std::vector<uint32_t> weldPositions(const std::vector<Vec3f>& positions, float tolerance, std::vector<Vec3f>& welded) {
    welded.clear();
    std::vector<uint32_t> of(positions.size());
    // Cells eight times the tolerance: a match can only lie in a neighbour cell along an axis
    // where the point is within the tolerance of its cell's border, so a point probes about two
    // cells on average (larger cells chain more vertices in dense regions). Each cell chains its
    // welded vertices through `next`; keys are hashed cell coordinates (a collision only
    // lengthens a chain: the distance test decides).
    const double tol = tolerance > 0 ? double(tolerance) : 0.0;
    const double cell = tol > 0 ? 8.0 * tol : 1.0;
    const double inv = 1.0 / cell;
    auto cellOf = [inv](const Vec3f& p) {
        return std::array<double, 3>{std::floor(p.x * inv), std::floor(p.y * inv), std::floor(p.z * inv)};
    };
    auto keyOf = [](const std::array<double, 3>& c, int dx, int dy, int dz) {
        return cellKey(int64_t(c[0]) + dx, int64_t(c[1]) + dy, int64_t(c[2]) + dz);
    };
    CellTable head;
    RecentPositions recent;
    std::vector<uint32_t> next;
    // The own cell of the point this far ahead is fetched while this one is welded: the table
    // outgrows the cache on a million distinct points, and the misses would be paid one by one.
    constexpr size_t kAhead = 16;
    for (size_t i = 0; i < positions.size(); ++i) {
        if (i + kAhead < positions.size() && isFinite(positions[i + kAhead]))
            head.prefetch(keyOf(cellOf(positions[i + kAhead]), 0, 0, 0));
        const Vec3f& p = positions[i];
        if (!isFinite(p)) {  // matches nothing (its distances are NaN), and nothing matches it
            of[i] = uint32_t(welded.size());
            welded.push_back(p);
            next.push_back(UINT32_MAX);
            continue;
        }
        if (uint32_t seen = recent.find(p); seen != UINT32_MAX) {
            of[i] = seen;
            continue;
        }
        const std::array<double, 3> c = cellOf(p);
        int lo[3], hi[3];
        for (int k = 0; k < 3; ++k) {
            double f = p[k] - c[size_t(k)] * cell;  // position inside the cell, in [0, cell)
            lo[k] = tol > 0 && f <= tol ? -1 : 0;
            hi[k] = tol > 0 && f >= cell - tol ? 1 : 0;
        }
        uint32_t match = UINT32_MAX;
        for (int dx = lo[0]; dx <= hi[0]; ++dx)
            for (int dy = lo[1]; dy <= hi[1]; ++dy)
                for (int dz = lo[2]; dz <= hi[2]; ++dz)
                    for (uint32_t w = head.find(keyOf(c, dx, dy, dz)); w != UINT32_MAX; w = next[w]) {
                        Vec3f d = welded[w] - p;
                        if (double(d.x) * d.x + double(d.y) * d.y + double(d.z) * d.z <= tol * tol && w < match) match = w;
                    }
        if (match == UINT32_MAX) {
            match = uint32_t(welded.size());
            welded.push_back(p);
            next.push_back(head.push(keyOf(c, 0, 0, 0), match));
        }
        of[i] = match;
        recent.remember(p, match);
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

/// Appends the positions placed by `transform` to `world` and their box to `bounds`; throws
/// InvalidInput naming `what` for a position not finite in world space. The identity (every
/// STL, PLY and OFF file, most others) copies: a million-vertex model's multiplications were a
/// tenth of its prepare.
void appendWorld(const std::vector<Vec3f>& positions, const Mat4f& transform, std::vector<Vec3f>& world,
                 Bounds3f& bounds, const char* what) {
    // By bits: a −0 entry can give a −0 product, which a copy would not.
    const bool identity = std::memcmp(transform.m.data(), Mat4f::identity().m.data(), sizeof transform.m) == 0;
    Vec3f lo = bounds.min, hi = bounds.max;
    for (const auto& p : positions) {
        // + 0: the identity's product turns −0 into +0, and so must the copy (the same bits).
        const Vec3f w = identity ? Vec3f{p.x + 0.f, p.y + 0.f, p.z + 0.f} : transformPoint(transform, p);
        if (!isFinite(w)) throw Error(ErrorCode::InvalidInput, std::string(what) + " is not finite in world space");
        world.push_back(w);
        // Finite here, so std::min and std::max agree with Bounds3f::add's fmin and fmax.
        lo = {std::min(lo.x, w.x), std::min(lo.y, w.y), std::min(lo.z, w.z)};
        hi = {std::max(hi.x, w.x), std::max(hi.y, w.y), std::max(hi.z, w.z)};
    }
    bounds.min = lo, bounds.max = hi;
}

/// A scene of point sets: the distinct world points, their bounds and bounding sphere.
Surface preparePoints(const Scene& scene, const PrepareOptions& options) {
    Surface s;
    std::vector<Vec3f> world;
    world.reserve(scene.worldPointCount());
    Bounds3f inputBounds;
    for (const auto& inst : scene.instances)
        for (const auto& prim : scene.meshes[size_t(inst.mesh)].primitives) {
            if (!prim.points) continue;
            appendWorld(prim.positions, inst.transform, world, inputBounds, "a point");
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
            appendWorld(prim.positions, inst.transform, world, inputBounds, "a vertex");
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
