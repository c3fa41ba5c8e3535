// Ear-clipping triangulation. Written here rather than taken from tinyobjloader, whose Debian
// build only fans polygons (wrong for concave ones) and reads positions by unchecked indices.
#include "vantage/engine/mesh/polygon.hpp"

#include <cmath>

namespace vantage::engine {
namespace {

// Ear clipping is quadratic to cubic in the corner count; beyond this a fan bounds the work.
constexpr size_t kMaxEarClippingCorners = 512;

struct P2 {
    double x, y;
};

double cross2(P2 o, P2 a, P2 b) { return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x); }

bool insideTriangle(P2 p, P2 a, P2 b, P2 c) {
    double d1 = cross2(a, b, p), d2 = cross2(b, c, p), d3 = cross2(c, a, p);
    bool hasNeg = d1 < 0 || d2 < 0 || d3 < 0, hasPos = d1 > 0 || d2 > 0 || d3 > 0;
    return !(hasNeg && hasPos);
}

std::vector<std::array<uint32_t, 3>> fan(size_t n) {
    std::vector<std::array<uint32_t, 3>> out;
    for (size_t i = 1; i + 1 < n; ++i) out.push_back({0, uint32_t(i), uint32_t(i + 1)});
    return out;
}

}  // namespace

std::vector<std::array<uint32_t, 3>> triangulatePolygon(std::span<const Vec3f> corners) {
    const size_t n = corners.size();
    if (n < 3) return {};
    if (n == 3) return {{0, 1, 2}};
    if (n > kMaxEarClippingCorners) return fan(n);

    // Newell's normal, then project onto the plane's two dominant axes.
    double nx = 0, ny = 0, nz = 0;
    for (size_t i = 0; i < n; ++i) {
        const Vec3f& a = corners[i];
        const Vec3f& b = corners[(i + 1) % n];
        nx += (double(a.y) - b.y) * (double(a.z) + b.z);
        ny += (double(a.z) - b.z) * (double(a.x) + b.x);
        nz += (double(a.x) - b.x) * (double(a.y) + b.y);
    }
    double ax = std::fabs(nx), ay = std::fabs(ny), az = std::fabs(nz);
    if (ax + ay + az == 0 || !std::isfinite(ax + ay + az)) return fan(n);
    std::vector<P2> p(n);
    for (size_t i = 0; i < n; ++i) {
        const Vec3f& c = corners[i];
        if (az >= ax && az >= ay) p[i] = {c.x, nz > 0 ? c.y : -double(c.y)};
        else if (ax >= ay) p[i] = {c.y, nx > 0 ? c.z : -double(c.z)};
        else p[i] = {c.z, ny > 0 ? c.x : -double(c.x)};
    }
    // After the projection the polygon winds counter-clockwise: ears are convex corners.
    std::vector<uint32_t> ring(n);
    for (size_t i = 0; i < n; ++i) ring[i] = uint32_t(i);
    std::vector<std::array<uint32_t, 3>> out;
    out.reserve(n - 2);
    size_t guard = 0;
    size_t i = 0;
    while (ring.size() > 3) {
        if (guard++ > 2 * ring.size() + 2) return fan(n);  // no ear found: not a simple polygon
        size_t m = ring.size();
        uint32_t a = ring[(i + m - 1) % m], b = ring[i % m], c = ring[(i + 1) % m];
        bool ear = cross2(p[a], p[b], p[c]) > 0;
        for (size_t k = 0; ear && k < m; ++k) {
            uint32_t q = ring[k];
            if (q == a || q == b || q == c) continue;
            // Repeated positions (bridges to holes) touch the ear without blocking it.
            if ((p[q].x == p[a].x && p[q].y == p[a].y) || (p[q].x == p[b].x && p[q].y == p[b].y) ||
                (p[q].x == p[c].x && p[q].y == p[c].y))
                continue;
            if (insideTriangle(p[q], p[a], p[b], p[c])) ear = false;
        }
        if (ear) {
            out.push_back({a, b, c});
            ring.erase(ring.begin() + std::ptrdiff_t(i % m));
            guard = 0;
            if (i >= ring.size()) i = 0;
        } else {
            i = (i + 1) % m;
        }
    }
    out.push_back({ring[0], ring[1], ring[2]});
    return out;
}

}  // namespace vantage::engine
