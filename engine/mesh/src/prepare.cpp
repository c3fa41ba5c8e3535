// The world-space welded surface: instances expanded, vertices welded, normals, components,
// bounds and the tight bounding sphere.
#include "vantage/engine/mesh/prepare.hpp"

#include "vantage/engine/core/error.hpp"
#include "vantage/engine/mesh/point_spacing.hpp"

#include "radix_sort.hpp"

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

/// A cell coordinate (a whole double) as an integer. Beyond ±4e18 the conversion would overflow,
/// which is undefined (a far coordinate at a small tolerance: fuzz_stl found −2.6e36): such
/// cells are keyed by the double's bits instead. A key only hashes: should two cells share one,
/// a chain lengthens and the distance test still decides.
int64_t cellIndex(double c) {
    if (std::fabs(c) < 4e18) return int64_t(c);
    int64_t bits;
    std::memcpy(&bits, &c, sizeof bits);
    return bits / 4;  // room for the ±1 neighbour offsets without overflow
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

/// A direct-mapped cache of recent positions by their bits, each with the index of its first
/// occurrence: most of an STL's corners (a vertex's six, a few facets apart) are found in it.
class RecentPositions {
  public:
    static constexpr size_t kSize = size_t(1) << 14;  // 256 KB: in L2
    RecentPositions() : entries_(kSize) {}
    /// The index of a bit-equal earlier position, or UINT32_MAX.
    uint32_t find(const Vec3f& p) const {
        const Entry& e = entries_[indexOf(p)];
        return e.index != UINT32_MAX && std::memcmp(&e.p, &p, sizeof p) == 0 ? e.index : UINT32_MAX;
    }
    void remember(const Vec3f& p, uint32_t index) { entries_[indexOf(p)] = {p, index}; }

  private:
    struct Entry {
        Vec3f p;
        uint32_t index = UINT32_MAX;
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

/// Per position, the first earlier position with the same bits (by the recent-positions
/// cache), or itself. Such a position welds to what that one welded to: the cells it probes are
/// the same, and the only welded vertices added since have larger indices (the smallest match
/// wins) or are that one's. Not for a non-finite position, which welds to nothing. While it
/// pays: when fewer than 1 in 8 of the first 16,384 positions repeat (a point cloud's never
/// do), the rest are their own (which changes no result).
std::vector<uint32_t> repeatsOf(const std::vector<Vec3f>& positions) {
    std::vector<uint32_t> same(positions.size());
    RecentPositions recent;
    constexpr size_t kTrial = size_t(1) << 14;
    size_t hits = 0;
    for (size_t i = 0; i < positions.size(); ++i) {
        same[i] = uint32_t(i);
        if (!isFinite(positions[i])) continue;  // each its own vertex, even with the same bits
        if (i < kTrial || 8 * hits >= kTrial) {
            if (uint32_t seen = recent.find(positions[i]); seen != UINT32_MAX) {
                same[i] = seen;
                hits += i < kTrial;
            } else {
                recent.remember(positions[i], uint32_t(i));
            }
        }
    }
    return same;
}

/// Per position, the first of its isolated group, or kNotIsolated. A group is the positions
/// of a block of cells when they all have the same bits and the blocks around it are empty:
/// then nothing else lies within the 27 cells around them (a match lies in a position's own
/// cell or a neighbour, and so does any position it could be the match of). Its first position
/// is a welded vertex of its own, the others weld to it (at distance 0, the only candidate),
/// and leaving them out of the cell table changes no other match. A point cloud's positions
/// are mostly groups of one (an STL's corners too, once their repeats are set aside by
/// repeatsOf). Only positions that are their own first (same[i] == i) are grouped; non-finite ones lead
/// themselves (they weld to nothing). Blocks are m³ cells, m a power of two (the cells around
/// a cell lie in the blocks around its block): the largest that keeps blocks under an eighth
/// of a surface's spacing (diagonal / √n), or larger where a block key and an index need it to
/// pack into 63 bits. The packed values are radix-sorted, and for each block the 9 rows of 3
/// neighbour keys (x ± 1, y ± 1, z − 1..z + 1) are ranges at fixed offsets from its key, which
/// 9 cursors walk in order: a few streaming passes instead of a million cache misses in the
/// cell table. Empty when nothing packs (every position goes to the table).
constexpr uint32_t kNotIsolated = UINT32_MAX;

std::vector<uint32_t> isolatedGroups(const std::vector<Vec3f>& positions, const std::vector<uint32_t>& same, double inv) {
    const size_t n = positions.size();
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (const Vec3f& p : positions) {  // a repeat's cell is its first's
        if (!isFinite(p)) continue;
        const double c[3] = {std::floor(p.x * inv), std::floor(p.y * inv), std::floor(p.z * inv)};  // the weld's cells
        for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], c[k]), hi[k] = std::max(hi[k], c[k]);
    }
    std::vector<uint32_t> lead(n);
    for (size_t i = 0; i < n; ++i) lead[i] = uint32_t(i);
    if (!(lo[0] <= hi[0])) return lead;  // nothing finite
    // Cell coordinates past 2^52 are not every integer, and their differences not exact in
    // double: such a model (1e11 diagonals from the origin) goes to the table, as before.
    for (int k = 0; k < 3; ++k)
        if (!(std::fabs(lo[k]) < 0x1p52 && std::fabs(hi[k]) < 0x1p52)) return {};
    const double diagonal = std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) + (hi[2] - lo[2]) * (hi[2] - lo[2]));
    const int indexBits = bitsFor(n);
    double m = 1;
    while (2 * m <= diagonal / std::sqrt(double(n)) / 8) m *= 2;
    // Blocks per axis, with one block of room on each side for the neighbours' keys.
    auto spanOf = [&](int k, double m) { return std::floor(hi[k] / m) - std::floor(lo[k] / m) + 3; };
    auto keyBits = [&](double m) { return std::log2(spanOf(0, m)) + std::log2(spanOf(1, m)) + std::log2(spanOf(2, m)); };
    while (keyBits(m) + indexBits > 63 && m < 0x1p40) m *= 2;
    if (keyBits(m) + indexBits > 63) return {};
    const uint64_t ny = uint64_t(spanOf(1, m)), nz = uint64_t(spanOf(2, m));
    const double base[3] = {std::floor(lo[0] / m) - 1, std::floor(lo[1] / m) - 1, std::floor(lo[2] / m) - 1};
    // Only the positions that are their own first: a repeat has its first's cell and bits, so
    // the groups are the same without them (they follow their first in weldPositions).
    std::vector<uint64_t> sorted;  // block key << indexBits | index
    sorted.reserve(n);
    const double perBlock = 1 / m;  // exact: m is a power of two
    for (size_t i = 0; i < n; ++i) {
        const Vec3f& p = positions[i];
        if (!isFinite(p) || same[i] != i) continue;
        const double c[3] = {std::floor(p.x * inv), std::floor(p.y * inv), std::floor(p.z * inv)};
        const uint64_t x = uint64_t(std::floor(c[0] * perBlock) - base[0]), y = uint64_t(std::floor(c[1] * perBlock) - base[1]),
                       z = uint64_t(std::floor(c[2] * perBlock) - base[2]);
        sorted.push_back(((x * ny + y) * nz + z) << indexBits | i);
    }
    // By key only: the values were pushed in index order, and the sort is stable.
    radixSort(sorted, indexBits, int(std::ceil(keyBits(m))) + indexBits, [](uint64_t v) { return v; });
    // Cursor o walks the row (dx, dy) = (o / 3 − 1, o % 3 − 1): keys from key + (dx·ny + dy)·nz − 1
    // to that + 2. The keys a block asks each cursor for only grow as the blocks do. Every key
    // is at least ny·nz + nz + 1 (each axis starts one block in), so the offsets stay unsigned.
    std::array<int64_t, 9> offset;
    std::array<size_t, 9> cursor{};
    for (int o = 0; o < 9; ++o) offset[size_t(o)] = (int64_t(o / 3 - 1) * int64_t(ny) + int64_t(o % 3 - 1)) * int64_t(nz) - 1;
    const size_t count = sorted.size();
    auto keyAt = [&](size_t k) { return sorted[k] >> indexBits; };
    auto indexAt = [&](size_t k) { return size_t(sorted[k] & ((uint64_t(1) << indexBits) - 1)); };
    for (size_t r = 0; r < count;) {
        const uint64_t key = keyAt(r);
        size_t end = r + 1;
        while (end < count && keyAt(end) == key) ++end;
        bool alone = true;
        for (size_t k = r + 1; k < end && alone; ++k) alone = std::memcmp(&positions[indexAt(k)], &positions[indexAt(r)], sizeof(Vec3f)) == 0;
        for (size_t o = 0; o < 9 && alone; ++o) {
            const uint64_t first = uint64_t(int64_t(key) + offset[o]), last = first + 2;
            size_t& c = cursor[o];
            while (c < count && keyAt(c) < first) ++c;
            for (size_t k = c; k < count && keyAt(k) <= last; ++k)
                if (k < r || k >= end) {  // another block's
                    alone = false;
                    break;
                }
        }
        // The run is in index order (the sort is stable), so its first is the group's.
        for (size_t k = r; k < end; ++k) lead[indexAt(k)] = alone ? uint32_t(indexAt(r)) : kNotIsolated;
        r = end;
    }
    return lead;
}

/// The cells a finite position's matches can lie in, as hashed keys: its own cell first, then
/// the neighbours along the axes where it lies within the tolerance of its cell's border (a
/// point probes about two cells on average).
struct CellProbe {
    std::array<uint64_t, 8> keys;
    int count = 0;
    bool ready = false;  // computed ahead (and its cells prefetched)
};

}  // namespace

std::vector<uint32_t> weldPositions(const std::vector<Vec3f>& positions, float tolerance, std::vector<Vec3f>& welded) {
    welded.clear();
    std::vector<uint32_t> of(positions.size());
    // Cells eight times the tolerance: a match can only lie in a neighbour cell along an axis
    // where the point is within the tolerance of its cell's border (larger cells chain more
    // vertices in dense regions). Each cell chains its welded vertices through `next`; keys
    // are hashed cell coordinates (a collision only lengthens a chain: the distance test decides).
    const double tol = tolerance > 0 ? double(tolerance) : 0.0;
    const double cell = tol > 0 ? 8.0 * tol : 1.0;
    const double inv = 1.0 / cell;
    auto probeOf = [&](const Vec3f& p) {
        const std::array<double, 3> c{std::floor(p.x * inv), std::floor(p.y * inv), std::floor(p.z * inv)};
        int lo[3], hi[3];
        for (int k = 0; k < 3; ++k) {
            double f = p[k] - c[size_t(k)] * cell;  // position inside the cell, in [0, cell)
            lo[k] = tol > 0 && f <= tol ? -1 : 0;
            hi[k] = tol > 0 && f >= cell - tol ? 1 : 0;
        }
        auto keyOf = [&c](int dx, int dy, int dz) {
            return cellKey(cellIndex(c[0]) + dx, cellIndex(c[1]) + dy, cellIndex(c[2]) + dz);
        };
        CellProbe probe;
        probe.keys[size_t(probe.count++)] = keyOf(0, 0, 0);
        for (int dx = lo[0]; dx <= hi[0]; ++dx)
            for (int dy = lo[1]; dy <= hi[1]; ++dy)
                for (int dz = lo[2]; dz <= hi[2]; ++dz)
                    if (dx || dy || dz) probe.keys[size_t(probe.count++)] = keyOf(dx, dy, dz);
        probe.ready = true;
        return probe;
    };
    // Repeats follow their first; most other positions of a large model are in isolated groups;
    // only the rest go through the cell table.
    const std::vector<uint32_t> same = repeatsOf(positions);
    const std::vector<uint32_t> lead = positions.size() >= 4096 ? isolatedGroups(positions, same, inv) : std::vector<uint32_t>{};
    auto grouped = [&lead](size_t i) { return !lead.empty() && lead[i] != kNotIsolated; };
    auto probed = [&](size_t i) { return same[i] == i && !grouped(i) && isFinite(positions[i]); };
    CellTable head;
    std::vector<uint32_t> next;
    // Every cell the point this far ahead will probe is fetched while this one is welded: the
    // table outgrows the cache on a million distinct points, and its misses (the neighbour
    // cells' most of all) were half the weld's time when paid one by one.
    constexpr size_t kAhead = 16;
    std::array<CellProbe, kAhead> ahead{};  // ring: the probe of point i sits at i % kAhead
    auto lookAhead = [&](size_t j) {
        CellProbe& slot = ahead[j % kAhead];
        slot.ready = false;
        if (j >= positions.size() || !probed(j)) return;
        slot = probeOf(positions[j]);
        for (int k = 0; k < slot.count; ++k) head.prefetch(slot.keys[size_t(k)]);
    };
    for (size_t j = 0; j < kAhead; ++j) lookAhead(j);
    for (size_t i = 0; i < positions.size(); ++i) {
        const CellProbe probe = ahead[i % kAhead];
        lookAhead(i + kAhead);
        const Vec3f& p = positions[i];
        if (same[i] != i) {  // a repeat of an earlier position
            of[i] = of[same[i]];
            continue;
        }
        if (grouped(i) && lead[i] != i) {  // the group's first came before
            of[i] = of[lead[i]];
            continue;
        }
        if (!probe.ready) {  // a group's first, or not finite: matches nothing (a NaN's distances are NaN), and nothing matches it
            of[i] = uint32_t(welded.size());
            welded.push_back(p);
            next.push_back(UINT32_MAX);
            continue;
        }
        uint32_t match = UINT32_MAX;
        for (int k = 0; k < probe.count; ++k)
            for (uint32_t w = head.find(probe.keys[size_t(k)]); w != UINT32_MAX; w = next[w]) {
                Vec3f d = welded[w] - p;
                if (double(d.x) * d.x + double(d.y) * d.y + double(d.z) * d.z <= tol * tol && w < match) match = w;
            }
        if (match == UINT32_MAX) {
            match = uint32_t(welded.size());
            welded.push_back(p);
            next.push_back(head.push(probe.keys[0], match));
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
    const float tolerance = options.weldTolerance * length(inputBounds.diagonal());
    s.weldedOf = weldPositions(world, tolerance, s.mesh.positions);
    if (s.mesh.positions.size() < 2)
        throw Error(ErrorCode::Unprocessable, "every point of the point cloud is at the same place (" +
                                                  std::to_string(world.size()) + " points): nothing to frame");
    for (const auto& p : s.mesh.positions) s.bounds.add(p);
    s.boundingSphere = minimalBoundingSphere(s.mesh.positions);
    // The spacing welds at its own tolerance, computed in double: where it is this weld's (the
    // default options, nearly always), these welded points are its own, and its weld is skipped.
    s.pointSpacing = pointSpacing(world, s.mesh.positions, tolerance);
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
    s.mesh.positions.reserve(welded.size());
    s.mesh.triangles.reserve(triangles.size());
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
