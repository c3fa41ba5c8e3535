// Spin images (§2.1) and the diffusion distance between them (Eq. 1), embedded so that it is an
// L1 distance between per-vertex vectors.
#pragma once

#include "vantage/engine/core/large_buffer.hpp"
#include "vantage/engine/mesh/mesh.hpp"

#include <cstddef>
#include <vector>

namespace vantage::engine {

struct SpinImageOptions {
    int bins = 16;       // bins × bins, §2.1
    float binSize = 0;   // 0: the median edge length of the mesh
    // Each image is smoothed by a Gaussian of this many bins (0: bilinear votes only). A working
    // mesh gives an image a few hundred votes over 256 bins; on smooth regions they fall on a
    // thin curve, and a tiny change of curvature moves them all to the next bins, so
    // neighbours on a flank looked as different as a face from a hoof. The smoothing makes
    // the histogram the density estimate it stands for.
    float smoothing = 1.f;
    // Who votes: 0 counts the mesh's vertices (the paper's definition, right for the evenly
    // sampled scans it used); k > 0 counts about k × #V points (at least one per triangle)
    // spread evenly over the surface by area,
    // so that an image measures surface, not how densely each region happens to be sampled.
    float samplesPerVertex = 0;
    bool vectorised = true;  // false: the scalar path (the same bits; for tests)
    // Grid cells that lie beyond the support or wholly above or below the image's rows are
    // skipped (false: every voter of the 5 × 5 × 5 cells is tested; the same bits, for tests).
    bool cullCells = true;
};

/// Points standing for the surface, each weighted by the area it stands for.
struct SurfaceSamples {
    std::vector<Vec3f> points;
    std::vector<float> weights;  // a triangle's weights sum to about its area × count / total area
};

/// About `count` points spread over the surface by area, deterministic: each triangle gets
/// its share rounded, at least one, at the points of a fixed low-discrepancy sequence on it,
/// and weights that sum to its share (up to rounding). A triangle's points depend on that triangle alone, and the
/// weights are continuous in its corners, so a rounding change moves no vote far.
SurfaceSamples surfaceSamples(const TriangleMesh&, size_t count);

/// Median edge length of the mesh (0 for no edges).
float medianEdgeLength(const TriangleMesh&);

/// #V spin images, each bins × bins floats ([r][h], r = distance to the normal line, h = signed
/// distance to the tangent plane, h's zero in the middle row), bilinear votes of every vertex
/// within the support, normalised to sum 1. Uses a uniform grid, not all pairs.
LargeVector<float> spinImages(const TriangleMesh&, const std::vector<Vec3f>& normals, const SpinImageOptions& = {});

struct DiffusionOptions {
    int levels = 5;      // L
    float sigma = 0.5f;  // Gaussian standard deviation, in bins
};

/// Length of one embedded vector for a bins × bins histogram.
size_t diffusionEmbeddingSize(int bins, const DiffusionOptions& = {});

/// The Gaussian pyramid of one histogram, concatenated: d_0 = h, d_l = (d_{l-1} * φ(σ))↓2.
/// Each layer is linear in h, so D(h1, h2) = ‖P h1 − P h2‖₁ (Eq. 1 with k = L1) exactly.
std::vector<float> diffusionEmbedding(const float* histogram, int bins, const DiffusionOptions& = {});
/// The same into `out` (diffusionEmbeddingSize floats), without allocating per layer.
void diffusionEmbedding(const float* histogram, int bins, const DiffusionOptions&, float* out);

/// Eq. 1 straight from its definition, on the difference h1 − h2 (the reference for tests).
float diffusionDistanceDirect(const float* h1, const float* h2, int bins, const DiffusionOptions& = {});

/// Σ |a_i − b_i| over n floats, vectorised.
float l1Distance(const float* a, const float* b, size_t n);

/// l1Distance of each of eight rows to b, bit for bit, b read once for the eight.
void l1Distance8(const float* const a[8], const float* b, size_t n, float out[8]);

}  // namespace vantage::engine
