// Normals, connected components and the smallest enclosing sphere.
#include "vantage/engine/mesh/mesh.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <numeric>
#include <optional>
#include <random>

namespace vantage::engine {

std::vector<Vec3f> areaWeightedNormals(const TriangleMesh& mesh) {
    std::vector<Vec3f> sum(mesh.positions.size(), Vec3f{0, 0, 0});
    for (const auto& t : mesh.triangles) {
        const Vec3f &a = mesh.positions[t[0]], &b = mesh.positions[t[1]], &c = mesh.positions[t[2]];
        Vec3f n = cross(b - a, c - a);  // length = twice the area
        for (uint32_t v : t) sum[v] += n;
    }
    for (auto& n : sum) n = normalizedOr(n, Vec3f{0, 1, 0});
    return sum;
}

Components connectedComponents(const TriangleMesh& mesh) {
    const size_t n = mesh.positions.size();
    std::vector<uint32_t> parent(n);
    std::iota(parent.begin(), parent.end(), 0u);
    auto find = [&](uint32_t v) {
        while (parent[v] != v) v = parent[v] = parent[parent[v]];
        return v;
    };
    auto unite = [&](uint32_t a, uint32_t b) {
        a = find(a), b = find(b);
        if (a != b) parent[std::max(a, b)] = std::min(a, b);
    };
    for (const auto& t : mesh.triangles) {
        unite(t[0], t[1]);
        unite(t[1], t[2]);
    }
    Components out;
    out.label.assign(n, 0);
    std::vector<uint32_t> labelOfRoot(n, UINT32_MAX);
    for (size_t v = 0; v < n; ++v) {
        uint32_t r = find(uint32_t(v));
        if (labelOfRoot[r] == UINT32_MAX) labelOfRoot[r] = uint32_t(out.count++);
        out.label[v] = labelOfRoot[r];
    }
    return out;
}

std::vector<BoundaryLoop> boundaryLoops(const TriangleMesh& mesh) {
    // Undirected edges as sorted 64-bit keys: an edge that occurs once is on the boundary. A
    // sort is a few times faster than a map over a large mesh's millions of edges.
    std::vector<uint64_t> keys;
    keys.reserve(mesh.triangles.size() * 3);
    for (const auto& t : mesh.triangles)
        for (int k = 0; k < 3; ++k) {
            const uint32_t a = t[size_t(k)], b = t[size_t((k + 1) % 3)];
            keys.push_back(uint64_t(std::min(a, b)) << 32 | std::max(a, b));
        }
    std::sort(keys.begin(), keys.end());
    std::vector<std::array<uint32_t, 2>> boundary;
    for (size_t i = 0; i < keys.size();) {
        size_t j = i;
        while (j < keys.size() && keys[j] == keys[i]) ++j;
        if (j - i == 1) boundary.push_back({uint32_t(keys[i] >> 32), uint32_t(keys[i])});
        i = j;
    }
    std::vector<uint32_t> parent(mesh.positions.size());
    std::iota(parent.begin(), parent.end(), 0u);
    auto find = [&](uint32_t v) {
        while (parent[v] != v) v = parent[v] = parent[parent[v]];
        return v;
    };
    for (const auto& [a, b] : boundary) {
        const uint32_t ra = find(a), rb = find(b);
        if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
    }
    std::vector<BoundaryLoop> loops;
    std::vector<uint32_t> loopOfRoot(mesh.positions.size(), UINT32_MAX);
    for (const auto& e : boundary) {  // sorted by smaller vertex, so loops come in that order
        uint32_t& l = loopOfRoot[find(e[0])];
        if (l == UINT32_MAX) l = uint32_t(loops.size()), loops.emplace_back();
        BoundaryLoop& loop = loops[l];
        loop.edges.push_back(e);
        loop.vertices.insert(loop.vertices.end(), e.begin(), e.end());
        loop.length += double(length(mesh.positions[e[0]] - mesh.positions[e[1]]));
    }
    for (auto& loop : loops) {
        std::sort(loop.vertices.begin(), loop.vertices.end());
        loop.vertices.erase(std::unique(loop.vertices.begin(), loop.vertices.end()), loop.vertices.end());
    }
    return loops;
}

namespace {

struct Ball {
    double c[3] = {0, 0, 0};
    double r2 = -1;  // empty
};

struct D3 {
    double x, y, z;
};
D3 d3(Vec3f p) { return {p.x, p.y, p.z}; }
D3 sub(D3 a, D3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
double dotd(D3 a, D3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
D3 crossd(D3 a, D3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }

bool contains(const Ball& b, D3 p) {
    if (b.r2 < 0) return false;
    double dx = p.x - b.c[0], dy = p.y - b.c[1], dz = p.z - b.c[2];
    double d2 = dx * dx + dy * dy + dz * dz;
    return d2 <= b.r2 * (1 + 1e-9) + 1e-300;
}

Ball ballOf(D3 center, D3 onSurface) {
    Ball b;
    b.c[0] = center.x, b.c[1] = center.y, b.c[2] = center.z;
    D3 d = sub(onSurface, center);
    b.r2 = dotd(d, d);
    return b;
}

Ball ball2(D3 a, D3 b) { return ballOf({(a.x + b.x) / 2, (a.y + b.y) / 2, (a.z + b.z) / 2}, a); }

std::optional<Ball> ball3(D3 a, D3 b, D3 c) {
    D3 ab = sub(b, a), ac = sub(c, a);
    D3 n = crossd(ab, ac);
    double n2 = dotd(n, n);
    if (n2 <= 1e-24 * dotd(ab, ab) * dotd(ac, ac)) return std::nullopt;  // collinear
    // Circumcentre: a + ((|ac|² (n × ab)) + (|ab|² (ac × n))) / (2 |n|²)
    D3 t1 = crossd(n, ab), t2 = crossd(ac, n);
    double s1 = dotd(ac, ac), s2 = dotd(ab, ab);
    D3 o{a.x + (s1 * t1.x + s2 * t2.x) / (2 * n2), a.y + (s1 * t1.y + s2 * t2.y) / (2 * n2),
         a.z + (s1 * t1.z + s2 * t2.z) / (2 * n2)};
    return ballOf(o, a);
}

std::optional<Ball> ball4(D3 a, D3 b, D3 c, D3 d) {
    D3 u = sub(b, a), v = sub(c, a), w = sub(d, a);
    double det = dotd(u, crossd(v, w));
    double scale = std::sqrt(dotd(u, u) * dotd(v, v) * dotd(w, w));
    if (std::fabs(det) <= 1e-12 * scale) return std::nullopt;  // coplanar
    D3 t = crossd(v, w), s = crossd(w, u), q = crossd(u, v);
    double a2 = dotd(u, u), b2 = dotd(v, v), c2 = dotd(w, w);
    D3 o{a.x + (a2 * t.x + b2 * s.x + c2 * q.x) / (2 * det), a.y + (a2 * t.y + b2 * s.y + c2 * q.y) / (2 * det),
         a.z + (a2 * t.z + b2 * s.z + c2 * q.z) / (2 * det)};
    return ballOf(o, a);
}

/// The smallest ball with the fixed points on its boundary; for degenerate sets (collinear,
/// coplanar) the smallest ball through a subset that still holds them all.
Ball ballThrough(const D3* fixed, int n) {
    if (n == 0) return {};
    if (n == 1) return ballOf(fixed[0], fixed[0]);
    if (n == 2) return ball2(fixed[0], fixed[1]);
    auto holdsAll = [&](const Ball& b) {
        for (int i = 0; i < n; ++i)
            if (!contains(b, fixed[i])) return false;
        return true;
    };
    if (n == 3) {
        if (auto b = ball3(fixed[0], fixed[1], fixed[2])) return *b;
    } else if (auto b = ball4(fixed[0], fixed[1], fixed[2], fixed[3])) {
        return *b;
    }
    Ball best;
    for (int i = 0; i < n; ++i)
        for (int j = i + 1; j < n; ++j) {
            Ball b = ball2(fixed[i], fixed[j]);
            if (holdsAll(b) && (best.r2 < 0 || b.r2 < best.r2)) best = b;
            for (int k = j + 1; k < n; ++k)
                if (auto b3 = ball3(fixed[i], fixed[j], fixed[k]); b3 && holdsAll(*b3) && (best.r2 < 0 || b3->r2 < best.r2))
                    best = *b3;
        }
    return best;
}

Ball welzl(const std::vector<D3>& p, size_t end, D3* fixed, int nFixed) {
    Ball b = ballThrough(fixed, nFixed);
    if (nFixed == 4) return b;
    for (size_t i = 0; i < end; ++i)
        if (!contains(b, p[i])) {
            fixed[nFixed] = p[i];
            b = welzl(p, i, fixed, nFixed + 1);
        }
    return b;
}

}  // namespace

Sphere minimalBoundingSphere(const std::vector<Vec3f>& points) {
    if (points.empty()) return {};
    std::vector<D3> p(points.size());
    std::transform(points.begin(), points.end(), p.begin(), d3);
    // Welzl's expected linear time needs a random order; a fixed seed keeps it deterministic.
    // The swaps' partners are drawn a batch ahead and prefetched: a million points' swaps were
    // cache misses paid one at a time, half of this function's time. The same draws in the
    // same order, so the same shuffle.
    std::mt19937_64 rng(0x5eed);
    constexpr size_t kBatch = 32;
    for (size_t i = p.size() - 1; i > 0;) {
        const size_t count = std::min(kBatch, i);
        std::array<size_t, kBatch> partner;
        for (size_t k = 0; k < count; ++k) {
            partner[k] = size_t(rng() % (i - k + 1));
            __builtin_prefetch(&p[partner[k]], 1);
        }
        for (size_t k = 0; k < count; ++k) std::swap(p[i - k], p[partner[k]]);
        i -= count;
    }
    D3 fixed[4];
    Ball b = welzl(p, p.size(), fixed, 0);
    Sphere s;
    s.center = {float(b.c[0]), float(b.c[1]), float(b.c[2])};
    // Float rounding of the centre: grow the radius until every input point is inside.
    double r2 = 0;
    for (const auto& q : points) {
        double dx = double(q.x) - s.center.x, dy = double(q.y) - s.center.y, dz = double(q.z) - s.center.z;
        r2 = std::max(r2, dx * dx + dy * dy + dz * dz);
    }
    s.radius = std::nextafter(float(std::sqrt(r2)), INFINITY);
    return s;
}

}  // namespace vantage::engine
