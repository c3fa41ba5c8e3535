// All-pairs geodesics by Dijkstra on an edge graph with unfolded diagonals and component bridges.
#include "vantage/engine/roi/geodesic.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#if defined(__x86_64__)
#include <immintrin.h>
#endif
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
        std::vector<uint32_t> groupOf(n);
        for (uint32_t i = 0; i < n; ++i) groupOf[i] = find(comps.label[i]);
        // Each vertex's nearest vertex in another group, in parallel; then per group.
        std::vector<Best> nearest(n);
        tbb::parallel_for(uint32_t(0), uint32_t(n), [&](uint32_t i) {
            const Vec3f p = mesh.positions[i];
            Best b;
            for (uint32_t j = 0; j < n; ++j) {
                if (groupOf[j] == groupOf[i]) continue;
                const Vec3f d = mesh.positions[j] - p;
                const float d2 = dot(d, d);
                if (d2 < b.d2) b = {d2, std::min(i, j), std::max(i, j)};
            }
            nearest[i] = b;
        });
        std::vector<Best> best(comps.count);
        for (uint32_t i = 0; i < n; ++i) {
            const Best& b = nearest[i];
            Best& g = best[groupOf[i]];
            // Ties go to the lowest pair, so the bridges do not depend on the scan order.
            if (b.d2 < g.d2 || (b.d2 == g.d2 && std::pair(b.a, b.b) < std::pair(g.a, g.b))) g = b;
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
[[gnu::always_inline]] inline float wavefrontUpdate(const CornerFrame& f, float da, float db) {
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
/// beside the vertices, so sifting reads one array. Reused across sources: reset() clears only
/// the vertices the last march reached (a march over a neighbourhood touches a few hundred).
class VertexHeap {
  public:
    explicit VertexHeap(size_t n) : pos_(n, kAbsent) { heap_.reserve(n); }
    /// Forgets the last march, and sets its vertices' distances back to INFINITY.
    void reset(std::vector<float>& dist) {
        for (uint32_t v : touched_) pos_[v] = kAbsent, dist[v] = INFINITY;
        touched_.clear();
        heap_.clear();
    }
    bool empty() const { return heap_.empty(); }
    bool settled(uint32_t v) const { return pos_[v] == kSettled; }
    void pushOrDecrease(uint32_t v, float key) {
        if (pos_[v] == kAbsent) {
            touched_.push_back(v);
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
    std::vector<uint32_t> touched_;
};

/// Breadth-first order of the (connected) graph from vertex 0: the order anchors are chosen in,
/// so that they spread out from one place instead of following the input's vertex order.
std::vector<uint32_t> breadthFirstOrder(const GeodesicGraph& g) {
    const size_t n = g.offset.size() - 1;
    std::vector<uint32_t> order;
    order.reserve(n);
    std::vector<char> seen(n, 0);
    for (uint32_t start = 0; start < n; ++start) {  // the graph is connected; this is a guard
        if (seen[start]) continue;
        seen[start] = 1;
        order.push_back(start);
        for (size_t head = order.size() - 1; head < order.size(); ++head)
            for (uint32_t k = g.offset[order[head]]; k < g.offset[order[head] + 1]; ++k)
                if (!seen[g.target[k]]) seen[g.target[k]] = 1, order.push_back(g.target[k]);
    }
    return order;
}

/// The graph and the triangle fans, packed for the marching inner loops.
struct MarchingGraph {
    struct Arc {
        uint32_t target;
        float length;
    };
    // For each vertex v and each triangle (v, a, b) around it: the frames of corner b against
    // the edge (v, a) and of corner a against the edge (b, v).
    struct Fan {
        uint32_t a, b;
        CornerFrame bFromVA, aFromBV;
    };
    std::vector<uint32_t> arcStart, fanStart;  // #V + 1 each
    std::vector<Arc> arcs;
    std::vector<Fan> fans;
    std::vector<uint32_t> breadthFirst;
};

MarchingGraph marchingGraph(const TriangleMesh& mesh) {
    const GeodesicGraph g = buildGeodesicGraph(mesh);
    const size_t n = mesh.positions.size();
    MarchingGraph mg;
    mg.breadthFirst = breadthFirstOrder(g);
    mg.arcStart = g.offset;
    mg.arcs.resize(g.target.size());
    for (size_t k = 0; k < g.target.size(); ++k) mg.arcs[k] = {g.target[k], g.length[k]};
    mg.fanStart.assign(n + 1, 0);
    for (const auto& t : mesh.triangles)
        for (uint32_t v : t) ++mg.fanStart[v + 1];
    for (size_t i = 0; i < n; ++i) mg.fanStart[i + 1] += mg.fanStart[i];
    mg.fans.resize(mg.fanStart[n]);
    std::vector<uint32_t> fill(mg.fanStart.begin(), mg.fanStart.end() - 1);
    for (const auto& t : mesh.triangles)
        for (int k = 0; k < 3; ++k) {
            uint32_t v = t[size_t(k)], a = t[size_t((k + 1) % 3)], b = t[size_t((k + 2) % 3)];
            const Vec3f &pv = mesh.positions[v], &pa = mesh.positions[a], &pb = mesh.positions[b];
            mg.fans[fill[v]++] = {a, b, cornerFrame(pv, pa, pb), cornerFrame(pb, pv, pa)};
        }
    return mg;
}

/// Dijkstra with wavefront updates from `source` into `dist`, calling
/// settle(v) for each vertex as it is settled; marching stops when settle returns false (the
/// distances of the settled vertices are then final, the others upper bounds or INFINITY).
template <typename Settle>
void marchFrom(const MarchingGraph& g, uint32_t source, VertexHeap& heap, std::vector<float>& dist, Settle&& settle) {
    heap.reset(dist);
    dist[source] = 0;
    heap.pushOrDecrease(source, 0.f);
    while (!heap.empty()) {
        const uint32_t v = heap.pop();
        if (!settle(v)) return;
        const float d = dist[v];
        // A wavefront update can settle a vertex below an already settled one, so arcs test too.
        for (uint32_t k = g.arcStart[v]; k < g.arcStart[v + 1]; ++k) {
            const MarchingGraph::Arc arc = g.arcs[k];
            const float nd = d + arc.length;
            if (nd < dist[arc.target] && !heap.settled(arc.target)) {
                dist[arc.target] = nd;
                heap.pushOrDecrease(arc.target, nd);
            }
        }
        // Wavefront updates across the triangles that now have two settled corners; the
        // corner they update is the unsettled one.
        for (uint32_t k = g.fanStart[v]; k < g.fanStart[v + 1]; ++k) {
            const MarchingGraph::Fan& f = g.fans[k];
            const bool aDone = heap.settled(f.a), bDone = heap.settled(f.b);
            if (aDone == bDone) continue;
            const uint32_t w = aDone ? f.b : f.a;
            const float nd = aDone ? wavefrontUpdate(f.bFromVA, d, dist[f.a]) : wavefrontUpdate(f.aFromBV, dist[f.b], d);
            if (nd < dist[w]) {
                dist[w] = nd;
                heap.pushOrDecrease(w, nd);
            }
        }
    }
}

/// Anchors: a maximal set of vertices no two of which are within `hops` arcs of each other,
/// chosen greedily in breadth-first order. Every other vertex has an anchor within `hops` arcs.
std::vector<char> independentAnchors(const MarchingGraph& g, int hops) {
    const size_t n = g.arcStart.size() - 1;
    std::vector<char> anchor(n, 0), blocked(n, 0);
    std::vector<uint32_t> ring, next;
    for (uint32_t v : g.breadthFirst) {
        if (blocked[v]) continue;
        anchor[v] = 1;
        blocked[v] = 1;
        ring.assign(1, v);
        for (int h = 0; h < hops; ++h) {
            next.clear();
            for (uint32_t u : ring)
                for (uint32_t k = g.arcStart[u]; k < g.arcStart[u + 1]; ++k)
                    if (!blocked[g.arcs[k].target]) blocked[g.arcs[k].target] = 1, next.push_back(g.arcs[k].target);
            ring.swap(next);
        }
    }
    return anchor;
}

/// out[j] = min over k of offsets[k] + rows[k][j]: each entry one addition and exact minima, so
/// the SIMD and scalar paths give the same bits.
void minPlusScalar(const float* offsets, const float* const* rows, size_t count, size_t n, float* out, size_t from) {
    for (size_t j = from; j < n; ++j) {
        float best = INFINITY;
        for (size_t k = 0; k < count; ++k) best = std::min(best, offsets[k] + rows[k][j]);
        out[j] = best;
    }
}

#if defined(__x86_64__)
__attribute__((target("avx2"))) void minPlusAvx2(const float* offsets, const float* const* rows, size_t count, size_t n, float* out) {
    size_t j = 0;
    for (; j + 8 <= n; j += 8) {
        __m256 best = _mm256_set1_ps(INFINITY);
        for (size_t k = 0; k < count; ++k)
            best = _mm256_min_ps(best, _mm256_add_ps(_mm256_set1_ps(offsets[k]), _mm256_loadu_ps(rows[k] + j)));
        _mm256_storeu_ps(out + j, best);
    }
    minPlusScalar(offsets, rows, count, n, out, j);
}
#endif

void minPlus(const float* offsets, const float* const* rows, size_t count, size_t n, float* out) {
#if defined(__x86_64__)
    static const bool avx2 = __builtin_cpu_supports("avx2");
    if (avx2) return minPlusAvx2(offsets, rows, count, n, out);
#endif
    minPlusScalar(offsets, rows, count, n, out, 0);
}

/// Makes the matrix exactly symmetric (Dijkstra from i and from j agree only up to rounding)
/// by the smaller of each pair, in cache-sized tiles; returns the largest entry.
float symmetriseByMinimum(DistanceMatrix& m) {
    constexpr size_t kTile = 64;
    const size_t tiles = (m.n + kTile - 1) / kTile;
    std::vector<float> largest(tiles, 0.f);
    tbb::parallel_for(size_t(0), tiles, [&](size_t ti) {
        float top = 0;
        for (size_t tj = ti; tj < tiles; ++tj)
            for (size_t i = ti * kTile; i < std::min(m.n, (ti + 1) * kTile); ++i)
                for (size_t j = std::max(i + 1, tj * kTile); j < std::min(m.n, (tj + 1) * kTile); ++j) {
                    float& a = m.d[i * m.n + j];
                    float& b = m.d[j * m.n + i];
                    a = b = std::min(a, b);
                    top = std::max(top, a);
                }
        largest[ti] = top;
    });
    return tiles ? *std::max_element(largest.begin(), largest.end()) : 0.f;
}

}  // namespace

DistanceMatrix allPairsGeodesics(const TriangleMesh& mesh, const std::atomic<bool>* cancel, const GeodesicOptions& o) {
    DistanceMatrix m;
    m.n = mesh.positions.size();
    if (m.n == 0) return m;
    const size_t n = m.n;
    const MarchingGraph g = marchingGraph(mesh);
    const std::vector<char> anchor = n > o.exactUpTo ? independentAnchors(g, o.anchorHops) : std::vector<char>(n, 1);
    std::vector<uint32_t> anchors, others;
    for (uint32_t v = 0; v < n; ++v) (anchor[v] ? anchors : others).push_back(v);
    m.d.resize(n * n);
    auto cancelled = [&] { return cancel && cancel->load(std::memory_order_relaxed); };
    // Full marches from the anchors: their rows are exact.
    tbb::parallel_for(tbb::blocked_range<size_t>(0, anchors.size(), 8), [&](const tbb::blocked_range<size_t>& r) {
        VertexHeap heap(n);
        std::vector<float> dist(n, INFINITY);
        for (size_t q = r.begin(); q != r.end() && !cancelled(); ++q) {
            marchFrom(g, anchors[q], heap, dist, [](uint32_t) { return true; });
            std::copy(dist.begin(), dist.end(), m.d.begin() + std::ptrdiff_t(size_t(anchors[q]) * n));
        }
    });
    // Every other vertex: an exact march over its neighbourhood until it has settled
    // o.neighbourAnchors anchors, then d(i, j) = min over those anchors a of d(i, a) + d(a, j),
    // and the exact local distance where that is shorter. The detour through the best anchor
    // is at most about twice the distance from the path to it, under two edges.
    tbb::parallel_for(tbb::blocked_range<size_t>(0, others.size(), 8), [&](const tbb::blocked_range<size_t>& r) {
        VertexHeap heap(n);
        std::vector<float> dist(n, INFINITY);
        std::vector<uint32_t> settled, near;
        std::vector<float> via;
        std::vector<const float*> viaRows;
        for (size_t q = r.begin(); q != r.end() && !cancelled(); ++q) {
            const uint32_t i = others[q];
            settled.clear(), near.clear();
            marchFrom(g, i, heap, dist, [&](uint32_t v) {
                settled.push_back(v);
                if (anchor[v]) near.push_back(v);
                return near.size() < o.neighbourAnchors;
            });
            float* row = m.d.data() + size_t(i) * n;
            via.clear(), viaRows.clear();
            for (uint32_t a : near) via.push_back(dist[a]), viaRows.push_back(m.d.data() + size_t(a) * n);
            minPlus(via.data(), viaRows.data(), via.size(), n, row);
            for (uint32_t v : settled) row[v] = std::min(row[v], dist[v]);
        }
    });
    m.largest = symmetriseByMinimum(m);
    if (m.largest > 0) {
        const float scale = 1 / m.largest;
        tbb::parallel_for(tbb::blocked_range<size_t>(0, m.d.size()), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t i = r.begin(); i != r.end(); ++i) m.d[i] *= scale;
        });
    }
    return m;
}

}  // namespace vantage::engine
