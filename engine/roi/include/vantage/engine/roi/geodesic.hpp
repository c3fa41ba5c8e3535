// Geodesic distances on a working mesh: all pairs, finite across disconnected parts.
#pragma once

#include "vantage/engine/core/large_buffer.hpp"
#include "vantage/engine/mesh/mesh.hpp"

#include <atomic>
#include <cstddef>
#include <vector>

namespace vantage::engine {

/// #V × #V distances, row-major, symmetric.
struct DistanceMatrix {
    size_t n = 0;
    LargeVector<float> d;  // n * n
    float largest = 0;     // before normalisation
    float operator()(size_t i, size_t j) const { return d[i * n + j]; }
    const float* row(size_t i) const { return d.data() + i * n; }
};

/// The graph geodesics run on: mesh edges, plus for each edge between two triangles the
/// straight line across their unfolding when it stays inside them (a much closer approximation
/// of surface distance than edges alone), plus Euclidean bridges joining each connected
/// component to its nearest other one until all are connected.
struct GeodesicGraph {
    std::vector<uint32_t> offset;  // #V + 1, CSR
    std::vector<uint32_t> target;
    std::vector<float> length;
};
GeodesicGraph buildGeodesicGraph(const TriangleMesh&);

/// How all pairs are computed. A march (Dijkstra with the triangle update of fast marching) from
/// every vertex costs #V² log #V. Above exactUpTo vertices only anchors march over the whole
/// mesh: a maximal set of vertices at least anchorHops + 1 arcs apart (about 1/14 of the vertices
/// for 2 hops). Every other vertex marches over its neighbourhood until it has met
/// neighbourAnchors anchors, and reaches the rest through the best of them. The detour is below
/// two edge lengths, the accuracy of the marching itself. On armadillo's 4,000-vertex working
/// mesh this is 7× faster than marching from every vertex, with a mean difference of 0.13 % of
/// the largest distance.
struct GeodesicOptions {
    size_t exactUpTo = 1000;
    int anchorHops = 2;
    size_t neighbourAnchors = 16;
};

/// Geodesics between every pair of vertices (parallel over sources), normalised by the largest
/// distance so values are in [0, 1] (Eq. 2's GeodDist). With `cancel` set, the remaining sources
/// are skipped (the matrix is then incomplete: the caller must check the flag and stop).
DistanceMatrix allPairsGeodesics(const TriangleMesh&, const std::atomic<bool>* cancel = nullptr,
                                 const GeodesicOptions& = {});

}  // namespace vantage::engine
