// All-pairs geodesics by Dijkstra on an edge graph with unfolded diagonals and component bridges.
#include "vantage/engine/geodesic.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <map>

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

/// The edge a-b of a triangle and its third corner c, in the triangle's plane: a at the origin,
/// b at (len, 0), c at (cx, cy) with cy > 0. Precomputed once for every corner.
struct CornerFrame {
    float len = 0, cx = 0, cy = 0;
};

CornerFrame cornerFrame(Vec3f a, Vec3f b, Vec3f c) {
    Vec3f e = b - a;
    float len = length(e);
    if (!(len > 0)) return {};
    Vec3f ex = e * (1.f / len);
    return {len, dot(c - a, ex), length(cross(c - a, ex))};
}

/// Distance at the corner of a planar wavefront that has distance da at a and db at b, or
/// INFINITY when the ray from its virtual source to the corner misses the edge a-b. This is the
/// triangle update of fast marching: it removes the zig-zag bias of paths along edges.
float wavefrontUpdate(const CornerFrame& f, float da, float db) {
    if (!(f.len > 0) || std::fabs(da - db) >= f.len) return INFINITY;
    float sx = (da * da - db * db + f.len * f.len) / (2 * f.len);
    float sy2 = da * da - sx * sx;
    if (sy2 < 0) return INFINITY;
    float sy = -std::sqrt(sy2);  // the source lies across the edge from the corner
    float xCross = sx + (f.cx - sx) * (-sy / (f.cy - sy));
    if (xCross < 0 || xCross > f.len) return INFINITY;
    return std::sqrt((f.cx - sx) * (f.cx - sx) + (f.cy - sy) * (f.cy - sy));
}

/// Binary min-heap of vertices keyed by their distance, with decrease-key: each vertex is in
/// it at most once (a lazy heap with duplicates costs several times more here). Keys are kept
/// beside the vertices, so sifting reads one array.
class VertexHeap {
  public:
    explicit VertexHeap(size_t n) : pos_(n, kAbsent) { heap_.reserve(n); }
    bool empty() const { return heap_.empty(); }
    bool settled(uint32_t v) const { return pos_[v] == kSettled; }
    void pushOrDecrease(uint32_t v, float key) {
        if (pos_[v] == kAbsent) {
            pos_[v] = int32_t(heap_.size());
            heap_.push_back({key, v});
        }
        up(size_t(pos_[v]), {key, v});
    }
    uint32_t pop() {
        uint32_t top = heap_[0].vertex;
        pos_[top] = kSettled;
        Entry last = heap_.back();
        heap_.pop_back();
        if (!heap_.empty()) down(0, last);
        return top;
    }

  private:
    struct Entry {
        float key;
        uint32_t vertex;
    };
    static constexpr int32_t kAbsent = -1, kSettled = -2;
    void place(size_t i, Entry e) {
        heap_[i] = e;
        pos_[e.vertex] = int32_t(i);
    }
    void up(size_t i, Entry e) {
        while (i > 0) {
            size_t parent = (i - 1) / 2;
            if (!(e.key < heap_[parent].key)) break;
            place(i, heap_[parent]);
            i = parent;
        }
        place(i, e);
    }
    void down(size_t i, Entry e) {
        const size_t n = heap_.size();
        for (;;) {
            size_t child = 2 * i + 1;
            if (child >= n) break;
            if (child + 1 < n && heap_[child + 1].key < heap_[child].key) ++child;
            if (!(heap_[child].key < e.key)) break;
            place(i, heap_[child]);
            i = child;
        }
        place(i, e);
    }
    std::vector<Entry> heap_;
    std::vector<int32_t> pos_;
};

}  // namespace

DistanceMatrix allPairsGeodesics(const TriangleMesh& mesh, const std::atomic<bool>* cancel) {
    DistanceMatrix m;
    m.n = mesh.positions.size();
    m.d.assign(m.n * m.n, INFINITY);
    const GeodesicGraph g = buildGeodesicGraph(mesh);
    // For each vertex v and each triangle (v, a, b) around it: the frames of corner b against
    // the edge (v, a) and of corner a against the edge (b, v), stored contiguously per vertex
    // so the wavefront step reads one run of memory.
    struct Fan {
        uint32_t a, b;
        CornerFrame bFromVA, aFromBV;
    };
    std::vector<uint32_t> fanStart(m.n + 1, 0);
    for (const auto& t : mesh.triangles)
        for (uint32_t v : t) ++fanStart[v + 1];
    for (size_t i = 0; i < m.n; ++i) fanStart[i + 1] += fanStart[i];
    std::vector<Fan> fans(fanStart[m.n]);
    {
        std::vector<uint32_t> fill(fanStart.begin(), fanStart.end() - 1);
        for (const auto& t : mesh.triangles)
            for (int k = 0; k < 3; ++k) {
                uint32_t v = t[size_t(k)], a = t[size_t((k + 1) % 3)], b = t[size_t((k + 2) % 3)];
                const Vec3f &pv = mesh.positions[v], &pa = mesh.positions[a], &pb = mesh.positions[b];
                fans[fill[v]++] = {a, b, cornerFrame(pv, pa, pb), cornerFrame(pb, pv, pa)};
            }
    }
    tbb::parallel_for(size_t(0), m.n, [&](size_t source) {
        if (cancel && cancel->load(std::memory_order_relaxed)) return;  // the caller throws
        float* dist = m.d.data() + source * m.n;
        VertexHeap heap(m.n);
        auto relax = [&](uint32_t w, float nd) {
            if (nd < dist[w] && !heap.settled(w)) {
                dist[w] = nd;
                heap.pushOrDecrease(w, nd);
            }
        };
        dist[source] = 0;
        heap.pushOrDecrease(uint32_t(source), 0.f);
        while (!heap.empty()) {
            uint32_t v = heap.pop();
            const float d = dist[v];
            for (uint32_t k = g.offset[v]; k < g.offset[v + 1]; ++k) relax(g.target[k], d + g.length[k]);
            // Wavefront updates across the triangles that now have two settled corners.
            for (uint32_t k = fanStart[v]; k < fanStart[v + 1]; ++k) {
                const Fan& f = fans[k];
                bool aDone = heap.settled(f.a), bDone = heap.settled(f.b);
                if (aDone == bDone) continue;
                if (aDone) relax(f.b, wavefrontUpdate(f.bFromVA, d, dist[f.a]));
                else relax(f.a, wavefrontUpdate(f.aFromBV, dist[f.b], d));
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
