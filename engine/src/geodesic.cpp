// All-pairs geodesics by Dijkstra on an edge graph with unfolded diagonals and component bridges.
#include "vantage/engine/geodesic.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <queue>

namespace vantage::engine {
namespace {

struct Edge {
    uint32_t a, b;
    float length;
};

/// Length of the straight line between p and q (opposite corners of the triangles on edge u-v)
/// in the plane the two triangles unfold into, or -1 when that line leaves the two triangles.
float unfoldedDistance(Vec3f u, Vec3f v, Vec3f p, Vec3f q) {
    Vec3f e = v - u;
    float len = length(e);
    if (!(len > 0)) return -1;
    Vec3f dir = e * (1.f / len);
    float px = dot(p - u, dir), py = length(cross(p - u, dir));
    float qx = dot(q - u, dir), qy = -length(cross(q - u, dir));
    if (!(py > 0) || !(qy < 0)) return -1;
    float cross0 = px + (qx - px) * py / (py - qy);  // where the line meets the shared edge
    if (!(cross0 > 0 && cross0 < len)) return -1;
    return std::sqrt((px - qx) * (px - qx) + (py - qy) * (py - qy));
}

/// Joins the components with shortest Euclidean vertex pairs, Borůvka style, until connected.
void bridgeComponents(const TriangleMesh& mesh, std::vector<Edge>& edges) {
    const size_t n = mesh.positions.size();
    Components comps = connectedComponents(mesh);
    std::vector<uint32_t> group(comps.count);
    for (size_t c = 0; c < comps.count; ++c) group[c] = uint32_t(c);
    auto find = [&](uint32_t g) {
        while (group[g] != g) g = group[g] = group[group[g]];
        return g;
    };
    for (size_t groups = comps.count; groups > 1;) {
        // For each group, its nearest vertex pair into another group.
        struct Best {
            float d2 = INFINITY;
            uint32_t a = 0, b = 0;
        };
        std::vector<Best> best(comps.count);
        for (uint32_t i = 0; i < n; ++i)
            for (uint32_t j = i + 1; j < n; ++j) {
                uint32_t gi = find(comps.label[i]), gj = find(comps.label[j]);
                if (gi == gj) continue;
                Vec3f d = mesh.positions[i] - mesh.positions[j];
                float d2 = dot(d, d);
                if (d2 < best[gi].d2) best[gi] = {d2, i, j};
                if (d2 < best[gj].d2) best[gj] = {d2, i, j};
            }
        for (size_t g = 0; g < comps.count; ++g) {
            if (find(uint32_t(g)) != g || !std::isfinite(best[g].d2)) continue;
            const Best& b = best[g];
            uint32_t ga = find(comps.label[b.a]), gb = find(comps.label[b.b]);
            if (ga == gb) continue;
            edges.push_back({b.a, b.b, std::sqrt(b.d2)});
            group[std::max(ga, gb)] = std::min(ga, gb);
            --groups;
        }
    }
}

}  // namespace

GeodesicGraph buildGeodesicGraph(const TriangleMesh& mesh) {
    const size_t n = mesh.positions.size();
    std::vector<Edge> edges;
    // Each undirected mesh edge with the corners opposite it.
    std::map<std::pair<uint32_t, uint32_t>, std::vector<uint32_t>> opposite;
    for (const auto& t : mesh.triangles)
        for (int k = 0; k < 3; ++k) {
            uint32_t a = t[size_t(k)], b = t[size_t((k + 1) % 3)], c = t[size_t((k + 2) % 3)];
            opposite[{std::min(a, b), std::max(a, b)}].push_back(c);
        }
    for (const auto& [e, corners] : opposite) {
        edges.push_back({e.first, e.second, length(mesh.positions[e.first] - mesh.positions[e.second])});
        if (corners.size() != 2) continue;  // borders and non-manifold edges: no unfolding
        float d = unfoldedDistance(mesh.positions[e.first], mesh.positions[e.second], mesh.positions[corners[0]],
                                   mesh.positions[corners[1]]);
        if (d > 0) edges.push_back({corners[0], corners[1], d});
    }
    bridgeComponents(mesh, edges);

    GeodesicGraph g;
    g.offset.assign(n + 1, 0);
    for (const auto& e : edges) ++g.offset[e.a + 1], ++g.offset[e.b + 1];
    for (size_t i = 0; i < n; ++i) g.offset[i + 1] += g.offset[i];
    g.target.resize(g.offset[n]);
    g.length.resize(g.offset[n]);
    std::vector<uint32_t> fill(g.offset.begin(), g.offset.end() - 1);
    for (const auto& e : edges) {
        g.target[fill[e.a]] = e.b, g.length[fill[e.a]++] = e.length;
        g.target[fill[e.b]] = e.a, g.length[fill[e.b]++] = e.length;
    }
    return g;
}

namespace {

/// Distance at c of a planar wavefront that has distance da at a and db at b (c across the
/// edge a-b from its virtual source), or INFINITY when the source's ray to c misses the edge.
/// This is the triangle update of fast marching: it removes the zig-zag bias of edge paths.
float wavefrontUpdate(Vec3f a, Vec3f b, Vec3f c, float da, float db) {
    Vec3f e = b - a;
    float len = length(e);
    if (!(len > 0) || std::fabs(da - db) >= len) return INFINITY;
    Vec3f ex = e * (1.f / len);
    // c in the triangle's plane: x along a→b, y > 0 towards c.
    float cx = dot(c - a, ex), cy = length(cross(c - a, ex));
    // The virtual source s: |s − a| = da, |s − b| = db, on the far side (y < 0).
    float sx = (da * da - db * db + len * len) / (2 * len);
    float sy2 = da * da - sx * sx;
    if (sy2 < 0) return INFINITY;
    float sy = -std::sqrt(sy2);
    // The ray from s to c must cross the edge between a and b.
    float t = -sy / (cy - sy);
    float xCross = sx + (cx - sx) * t;
    if (xCross < 0 || xCross > len) return INFINITY;
    return std::sqrt((cx - sx) * (cx - sx) + (cy - sy) * (cy - sy));
}

}  // namespace

DistanceMatrix allPairsGeodesics(const TriangleMesh& mesh) {
    DistanceMatrix m;
    m.n = mesh.positions.size();
    m.d.assign(m.n * m.n, INFINITY);
    const GeodesicGraph g = buildGeodesicGraph(mesh);
    // Triangles around each vertex, CSR.
    std::vector<uint32_t> triStart(m.n + 1, 0), triOf;
    for (const auto& t : mesh.triangles)
        for (uint32_t v : t) ++triStart[v + 1];
    for (size_t i = 0; i < m.n; ++i) triStart[i + 1] += triStart[i];
    triOf.resize(triStart[m.n]);
    {
        std::vector<uint32_t> fill(triStart.begin(), triStart.end() - 1);
        for (uint32_t t = 0; t < mesh.triangles.size(); ++t)
            for (uint32_t v : mesh.triangles[t]) triOf[fill[v]++] = t;
    }
    tbb::parallel_for(size_t(0), m.n, [&](size_t source) {
        float* dist = m.d.data() + source * m.n;
        std::vector<char> done(m.n, 0);
        using Item = std::pair<float, uint32_t>;
        std::priority_queue<Item, std::vector<Item>, std::greater<>> heap;
        auto relax = [&](uint32_t w, float nd) {
            if (nd < dist[w]) {
                dist[w] = nd;
                heap.push({nd, w});
            }
        };
        dist[source] = 0;
        heap.push({0.f, uint32_t(source)});
        while (!heap.empty()) {
            auto [d, v] = heap.top();
            heap.pop();
            if (done[v] || d > dist[v]) continue;
            done[v] = 1;
            for (uint32_t k = g.offset[v]; k < g.offset[v + 1]; ++k) relax(g.target[k], d + g.length[k]);
            // Wavefront updates across the triangles that now have two settled corners.
            for (uint32_t k = triStart[v]; k < triStart[v + 1]; ++k) {
                const auto& t = mesh.triangles[triOf[k]];
                for (int c = 0; c < 3; ++c) {
                    uint32_t a = t[size_t(c)], b = t[size_t((c + 1) % 3)], o = t[size_t((c + 2) % 3)];
                    if (done[a] && done[b] && !done[o] && (a == v || b == v))
                        relax(o, wavefrontUpdate(mesh.positions[a], mesh.positions[b], mesh.positions[o], dist[a], dist[b]));
                }
            }
        }
    });
    // Dijkstra from i and from j agree only up to rounding: keep the matrix exactly symmetric.
    for (size_t i = 0; i < m.n; ++i)
        for (size_t j = i + 1; j < m.n; ++j) m.d[i * m.n + j] = m.d[j * m.n + i] = std::min(m.d[i * m.n + j], m.d[j * m.n + i]);
    for (float v : m.d) m.largest = std::max(m.largest, v);
    if (m.largest > 0)
        for (float& v : m.d) v /= m.largest;
    return m;
}

}  // namespace vantage::engine
