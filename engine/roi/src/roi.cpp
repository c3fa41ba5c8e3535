// §2: distinctness over three scales, patch association, extremities, interest (Eq. 1–7).
#include "vantage/engine/roi/roi.hpp"

#include "vantage/engine/core/error.hpp"
#include "vantage/engine/roi/extremity.hpp"
#include "vantage/engine/roi/geodesic.hpp"
#include "vantage/engine/mesh/simplify.hpp"
#include "vantage/engine/roi/spin_image.hpp"
#include "vantage/engine/roi/surface_map.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <map>
#include <atomic>
#include <chrono>
#include <cmath>

namespace vantage::engine {
namespace {

/// Per-stage times; each lap is also where a cancelled job stops.
class StageTimer {
  public:
    StageTimer(std::map<std::string, double>& out, const std::atomic<bool>* cancel)
        : out_(out), cancel_(cancel), start_(Clock::now()) {}
    void lap(const std::string& stage) {
        auto now = Clock::now();
        out_[stage] += std::chrono::duration<double, std::milli>(now - start_).count();
        start_ = now;
        if (cancel_ && cancel_->load(std::memory_order_relaxed)) throw Error(ErrorCode::Cancelled, "cancelled during " + stage);
    }

  private:
    using Clock = std::chrono::steady_clock;
    std::map<std::string, double>& out_;
    const std::atomic<bool>* cancel_;
    Clock::time_point start_;
};

/// Eq. 5 and 6 share this: for each vertex, the normalised geodesic distance to the nearest of
/// `sources` and which source that is.
void nearestSource(const DistanceMatrix& g, const std::vector<uint32_t>& sources, std::vector<float>& distance,
                   std::vector<uint32_t>& which) {
    distance.assign(g.n, INFINITY);
    which.assign(g.n, 0);
    for (uint32_t s : sources) {
        const float* row = g.row(s);
        for (size_t v = 0; v < g.n; ++v)
            if (row[v] < distance[v]) distance[v] = row[v], which[v] = s;
    }
}

/// The mesh in an order and frame that do not depend on how it was given: vertices sorted by a
/// per-vertex key that is itself invariant (finest-scale distinctness), triangles sorted, and
/// positions centred and scaled to unit RMS radius. meshoptimizer breaks ties between equally
/// cheap collapses by input order, so without this the coarse scales (and interest) would
/// change with a vertex permutation or a rigid motion. Returns the mesh and its vertex order.
std::pair<TriangleMesh, std::vector<uint32_t>> canonicalMesh(const TriangleMesh& mesh, const std::vector<float>& key) {
    const size_t n = mesh.positions.size();
    std::vector<uint32_t> order(n);
    for (uint32_t v = 0; v < n; ++v) order[v] = v;
    std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return key[a] > key[b]; });
    std::vector<uint32_t> rank(n);
    for (uint32_t i = 0; i < n; ++i) rank[order[i]] = i;
    Vec3f centre{0, 0, 0};
    for (const auto& p : mesh.positions) centre += p;
    centre = centre * (1.f / float(std::max<size_t>(n, 1)));
    double rms = 0;
    for (const auto& p : mesh.positions) rms += double(dot(p - centre, p - centre));
    float scale = rms > 0 ? float(1 / std::sqrt(rms / double(n))) : 1.f;
    TriangleMesh out;
    out.positions.resize(n);
    for (uint32_t i = 0; i < n; ++i) out.positions[i] = (mesh.positions[order[i]] - centre) * scale;
    for (auto t : mesh.triangles) {
        std::array<uint32_t, 3> r{rank[t[0]], rank[t[1]], rank[t[2]]};
        // Rotate so the smallest index leads (keeps the winding).
        while (r[0] > r[1] || r[0] > r[2]) r = {r[1], r[2], r[0]};
        out.triangles.push_back(r);
    }
    std::sort(out.triangles.begin(), out.triangles.end());
    return {std::move(out), std::move(order)};
}

/// The vertices on cuts: open boundary loops at least `minLength` long (a mask's rim, the cut
/// base of a bust, a plinth), not the small holes of a scan or a mask's eyes.
std::vector<uint32_t> cutVertices(const TriangleMesh& m, float minLength) {
    std::vector<uint32_t> out;
    for (const BoundaryLoop& loop : boundaryLoops(m))
        if (loop.length >= minLength) out.insert(out.end(), loop.vertices.begin(), loop.vertices.end());
    std::sort(out.begin(), out.end());
    return out;
}

/// Distinctness fading to 0 on cuts: a spin image truncated at a rim is unlike every other
/// because of the rim, not because of the shape (ALGORITHM.md). Smoothstep over `fade`
/// (normalised geodesic) from the nearest cut vertex.
void fadeNearCuts(const TriangleMesh& m, const DistanceMatrix& geo, std::vector<float>& distinctness,
                  float minLengthFactor, float fade) {
    if (!(fade > 0) || m.positions.empty()) return;
    Bounds3f box;
    for (Vec3f p : m.positions) box.add(p);
    const std::vector<uint32_t> cuts = cutVertices(m, minLengthFactor * 0.5f * length(box.diagonal()));
    if (cuts.empty()) return;
    std::vector<float> distance;
    std::vector<uint32_t> nearest;
    nearestSource(geo, cuts, distance, nearest);
    for (size_t v = 0; v < distinctness.size(); ++v) {
        const float t = std::clamp(distance[v] / fade, 0.f, 1.f);
        distinctness[v] *= t * t * (3 - 2 * t);
    }
}

/// Maps values linearly so that `tail` of them lie at or below 0 and as many at or above 1,
/// clamped (tail 0: min–max); leaves them as they are for a negative tail or a flat field.
void stretchToUnitRange(std::vector<float>& values, float tail) {
    if (tail < 0 || values.size() < 2) return;
    std::vector<float> sorted = values;
    std::sort(sorted.begin(), sorted.end());
    const size_t k = std::min(sorted.size() / 2 - 1, size_t(tail * float(sorted.size() - 1)));
    const float lo = sorted[k], hi = sorted[sorted.size() - 1 - k];
    if (!(hi > lo)) return;
    for (float& v : values) v = std::clamp((v - lo) / (hi - lo), 0.f, 1.f);
}

/// Geodesics between the vertices of a coarser scale, read from the finer mesh's matrix (the
/// coarse vertices are vertices of it, and its geodesics are the closer to the surface's):
/// one all-pairs computation serves the three scales. Renormalised by the coarse set's largest.
DistanceMatrix subMatrix(const DistanceMatrix& fine, const std::vector<uint32_t>& sourceVertex,
                         const std::vector<uint32_t>& order) {
    DistanceMatrix m;
    m.n = sourceVertex.size();
    m.d.resize(m.n * m.n);
    for (size_t i = 0; i < m.n; ++i) {
        const float* row = fine.row(order[sourceVertex[i]]);
        for (size_t j = 0; j < m.n; ++j) m.d[i * m.n + j] = row[order[sourceVertex[j]]];
    }
    float largest = 0;
    for (float v : m.d) largest = std::max(largest, v);
    m.largest = largest * fine.largest;
    if (largest > 0)
        for (float& v : m.d) v /= largest;
    return m;
}

/// Σ of the k smallest values of a row of n other than its own entry (Eq. 3's sum over the K
/// nearest), as a double. The reference copies the n − 1 values, nth_element's them and adds
/// the first k in the order that leaves. The fast path finds the same k values among those at
/// or below a threshold taken from every 8th value (a few times k of them instead of n − 1),
/// and adds them in its own order, which gives the same double whenever their sum is exact:
/// k floats whose exponents lie within 53 − 24 − log2 k of each other (checked; it holds by far
/// on the shared models, the largest of the K distances within 200× the smallest). Otherwise,
/// and for NaNs or short rows, the reference.
class NearestSum {
  public:
    double operator()(const float* row, size_t n, size_t self, size_t k) {
        if (n >= 512) {
            double sum = 0;
            if (fast(row, n, self, k, sum)) return sum;
        }
        return reference(row, n, self, k);
    }

  private:
    double reference(const float* row, size_t n, size_t self, size_t k) {
        others_.resize(n - 1);
        std::copy(row, row + self, others_.begin());  // not its own neighbour
        std::copy(row + self + 1, row + n, others_.begin() + std::ptrdiff_t(self));
        std::nth_element(others_.begin(), others_.begin() + std::ptrdiff_t(k - 1), others_.end());
        double sum = 0;
        for (size_t q = 0; q < k; ++q) sum += others_[q];
        return sum;
    }

    bool fast(const float* row, size_t n, size_t self, size_t k, double& sum) {
        sample_.clear();
        for (size_t j = 0; j < n; j += 8)
            if (j != self) sample_.push_back(row[j]);
        // About 1.5 k / 8 of the sample lie below: the threshold keeps about 1.5 k values.
        const size_t rank = std::min(sample_.size() - 1, k * 3 / 16 + 2);
        std::nth_element(sample_.begin(), sample_.begin() + std::ptrdiff_t(rank), sample_.end());
        const float threshold = sample_[rank];
        others_.resize(n);
        size_t kept = 0;
        bool nan = !(threshold == threshold);
        for (size_t j = 0; j < n; ++j) {
            const float v = row[j];
            nan |= !(v == v);
            others_[kept] = v;
            kept += size_t(j != self && v <= threshold);
        }
        if (nan || kept < k) return false;
        std::nth_element(others_.begin(), others_.begin() + std::ptrdiff_t(k - 1), others_.begin() + std::ptrdiff_t(kept));
        float largest = 0, smallest = INFINITY;
        for (size_t q = 0; q < k; ++q) {
            if (others_[q] < 0) return false;  // the exactness bound below is for values >= 0
            largest = std::max(largest, others_[q]);
            if (others_[q] > 0) smallest = std::min(smallest, others_[q]);
        }
        if (std::isinf(largest)) return false;
        if (largest > 0) {
            int eMax = 0, eMin = 0, kBits = 0;
            std::frexp(largest, &eMax);
            std::frexp(smallest, &eMin);
            while ((size_t(1) << kBits) < k) ++kBits;
            if (eMax - eMin + 24 + kBits > 53) return false;  // the sum might round: the reference
        }
        sum = 0;
        for (size_t q = 0; q < k; ++q) sum += others_[q];
        return true;
    }

    std::vector<float> others_, sample_;
};

}  // namespace

std::vector<float> singleScaleDistinctness(const TriangleMesh& mesh, const std::vector<Vec3f>& normals,
                                           const DistanceMatrix& geodesics, const RoiOptions& o, float binScale) {
    const size_t n = mesh.positions.size();
    std::vector<float> out(n, 0.f);
    if (n < 2) return out;
    SpinImageOptions spin;
    spin.bins = o.spinBins;
    spin.binSize = medianEdgeLength(mesh) * binScale;
    spin.smoothing = o.spinSmoothing;
    spin.samplesPerVertex = o.spinSamplesPerVertex;
    const LargeVector<float> images = spinImages(mesh, normals, spin);
    DiffusionOptions diff{o.diffusionLevels, o.diffusionSigma};
    const size_t m = diffusionEmbeddingSize(o.spinBins, diff);
    const size_t bins2 = size_t(o.spinBins) * size_t(o.spinBins);
    LargeVector<float> embedded(n * m);
    tbb::parallel_for(size_t(0), n, [&](size_t i) { diffusionEmbedding(images.data() + i * bins2, o.spinBins, diff, embedded.data() + i * m); });
    const size_t k = std::clamp<size_t>(size_t(std::lround(o.neighbourFraction * float(n))), 1, n - 1);
    // d (Eq. 2) is symmetric: each pair is computed once, by the band of rows holding its lower
    // index, and stored for both. A band of kBand rows runs over tiles of kTile columns, eight
    // rows at a time (they share each read of a column's embedding); a tile stays in L2 for the
    // whole band, so the embeddings stream from memory once per band, not once per row.
    constexpr size_t kBand = 32, kTile = 128, kRows = 8;
    LargeVector<float> d(n * n);
    const size_t bands = (n + kBand - 1) / kBand;
    tbb::parallel_for(size_t(0), bands, [&](size_t band) {
        const size_t first = band * kBand, last = std::min(n, first + kBand);
        for (size_t tile = first; tile < n; tile += kTile)
            for (size_t block = first; block < last; block += kRows) {
                const float* rows[kRows];
                size_t ids[kRows];
                for (size_t r = 0; r < kRows; ++r) {
                    ids[r] = std::min(block + r, last - 1);  // a short block repeats its last row
                    rows[r] = embedded.data() + ids[r] * m;
                }
                for (size_t j = tile; j < std::min(n, tile + kTile); ++j) {
                    float l1[kRows];
                    l1Distance8(rows, embedded.data() + j * m, m, l1);
                    for (size_t r = 0; r < kRows; ++r) {
                        const size_t i = ids[r];
                        d[i * n + j] = d[j * n + i] = l1[r] / (1 + o.geodesicWeight * geodesics(i, j));
                    }
                }
            }
    });
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 16), [&](const tbb::blocked_range<size_t>& range) {
        NearestSum nearest;
        for (size_t i = range.begin(); i != range.end(); ++i)
            out[i] = float(1 - std::exp(-nearest(d.data() + i * n, n, i, k) / double(k)));  // Eq. 3
    });
    return out;
}

namespace {

/// Multi-scale distinctness (F, F/2, F/4, the coarser ones carried back by closest point),
/// stretched to [0, 1] and faded on cuts; then patch association (Eq. 5): the 20 % most
/// distinct vertices are the foci.
void distinctnessAndAssociation(const TriangleMesh& mesh, const std::vector<Vec3f>& normals, const DistanceMatrix& geo,
                                const RoiOptions& o, RoiResult& r, StageTimer& timer) {
    const size_t n = mesh.positions.size();
    const float binScale = o.descriptorReferenceVertices && n > o.descriptorReferenceVertices
                               ? std::sqrt(float(n) / float(o.descriptorReferenceVertices))
                               : 1.f;
    std::vector<float> d = singleScaleDistinctness(mesh, normals, geo, o, binScale);
    timer.lap("distinctness_f");
    std::vector<float> sum = d;
    int scales = 1;
    auto [canonical, canonicalOrder] = canonicalMesh(mesh, d);
    for (size_t divisor : {size_t(2), size_t(4)}) {
        Simplified coarse = simplify(canonical, std::max<size_t>(n / divisor, 16));
        // Back to the mesh's own frame (the coarse vertices are vertices of the mesh).
        for (size_t v = 0; v < coarse.mesh.positions.size(); ++v)
            coarse.mesh.positions[v] = mesh.positions[canonicalOrder[coarse.sourceVertex[v]]];
        if (coarse.mesh.triangles.empty() || coarse.mesh.positions.size() >= n) continue;
        DistanceMatrix cg = subMatrix(geo, coarse.sourceVertex, canonicalOrder);
        timer.lap("geodesics_f" + std::to_string(divisor));
        auto cd = singleScaleDistinctness(coarse.mesh, areaWeightedNormals(coarse.mesh), cg, o, binScale);
        auto mapped = SurfaceLocator(coarse.mesh).transfer(cd, mesh.positions);
        for (size_t v = 0; v < n; ++v) sum[v] += mapped[v];
        ++scales;
        timer.lap("distinctness_f" + std::to_string(divisor));
    }
    r.distinctness.resize(n);
    for (size_t v = 0; v < n; ++v) r.distinctness[v] = sum[v] / float(scales);
    stretchToUnitRange(r.distinctness, o.distinctnessRange);
    fadeNearCuts(mesh, geo, r.distinctness, o.cutLength, o.cutFade);

    std::vector<uint32_t> order(n);
    for (uint32_t v = 0; v < n; ++v) order[v] = v;
    const size_t nFoci = std::max<size_t>(1, size_t(std::lround(o.focusFraction * float(n))));
    std::partial_sort(order.begin(), order.begin() + std::ptrdiff_t(nFoci), order.end(), [&](uint32_t a, uint32_t b) {
        return r.distinctness[a] > r.distinctness[b] || (r.distinctness[a] == r.distinctness[b] && a < b);
    });
    std::vector<uint32_t> foci(order.begin(), order.begin() + std::ptrdiff_t(nFoci));
    std::vector<float> geodFoci;
    std::vector<uint32_t> nearestFocus;
    nearestSource(geo, foci, geodFoci, nearestFocus);
    const float s2 = 2 * o.associationSigma * o.associationSigma;
    r.association.resize(n);
    for (size_t v = 0; v < n; ++v)
        r.association[v] = r.distinctness[nearestFocus[v]] * std::exp(-geodFoci[v] * geodFoci[v] / s2);
    timer.lap("association");
}

/// Extremities (§2.2, Eq. 4 and 6): the straightened (MDS) mesh, whether it is limb-like, its
/// tips and the extremity field around them.
void extremities(const TriangleMesh& mesh, const DistanceMatrix& geo, const RoiOptions& o, RoiResult& r,
                 StageTimer& timer) {
    const size_t n = mesh.positions.size();
    std::vector<Vec3f> mds = classicalMds(geo);
    timer.lap("mds");
    Hull hull = convexHull(mds);
    // "The volume of a round shape is similar to that of its convex hull, whereas the volume of
    // a (straightened) limb-like object and that of its convex hull differ": both volumes are of
    // the straightened (MDS) mesh. Its enclosed volume is the voxel one, robust to open meshes
    // and to the self-intersections MDS can cause.
    TriangleMesh straightened{mds, mesh.triangles};
    r.hullVolume = hull.volume;
    r.objectVolume = enclosedVolume(straightened, o.volumeResolution, o.volumeClosing);
    r.limbLike = r.objectVolume > 0 && r.hullVolume / r.objectVolume > o.limbRatio;
    r.extremity.assign(n, 0.f);
    // The tips are found on every model (the up estimate stands a figure on them); only a
    // limb-like one gets interest from them (§2.2).
    r.extremeVertices = extremeVertices(mesh, geo, mds, hull, o.extremeNeighbourhood, o.extremeProminence);
    if (r.limbLike) {
        if (!r.extremeVertices.empty()) {
            std::vector<float> geodExt;
            std::vector<uint32_t> nearestExt;
            nearestSource(geo, r.extremeVertices, geodExt, nearestExt);
            const float s2 = 2 * o.associationSigma * o.associationSigma;
            for (size_t v = 0; v < n; ++v) r.extremity[v] = std::exp(-geodExt[v] * geodExt[v] / s2);
        }
    }
    timer.lap("extremities");
}

}  // namespace

RoiResult computeRoiOnMesh(const TriangleMesh& mesh, const RoiOptions& o) {
    RoiResult r;
    const size_t n = mesh.positions.size();
    if (n == 0) return r;
    const std::vector<Vec3f> normals = areaWeightedNormals(mesh);
    StageTimer timer(r.timingsMs, o.cancel);
    const DistanceMatrix geo = allPairsGeodesics(mesh, o.cancel);
    timer.lap("geodesics");
    // The two branches read only the geodesics and write disjoint fields of r. They run side by
    // side so that the serial parts of the extremities (the MDS eigensolver, Qhull, the voxel
    // volume: about a tenth of the stage on a 2,000-vertex mesh) overlap the distinctness's
    // parallel loops; each is deterministic alone, so the result does not depend on the order.
    // Each branch times its own stages (a std::map is not shared between threads).
    std::map<std::string, double> extremityTimes;
    tbb::parallel_invoke([&] { distinctnessAndAssociation(mesh, normals, geo, o, r, timer); },
                         [&] {
                             StageTimer own(extremityTimes, o.cancel);
                             extremities(mesh, geo, o, r, own);
                         });
    for (const auto& [stage, ms] : extremityTimes) r.timingsMs[stage] = ms;

    r.interest.resize(n);
    for (size_t v = 0; v < n; ++v)
        r.interest[v] = std::clamp(std::max((r.distinctness[v] + r.association[v]) / 2, r.extremity[v]), 0.f, 1.f);
    return r;
}

RoiResult computeRoi(const Surface& surface, const RoiOptions& o) { return computeRoi(surface, PaintSamples{}, o); }

RoiResult computeRoi(const Surface& surface, const PaintSamples& paint, const RoiOptions& o) {
    if (surface.isPointCloud())
        throw Error(ErrorCode::Unprocessable, "a point cloud has no surface for the regions of interest");
    auto start = std::chrono::steady_clock::now();
    Simplified working = simplify(surface.mesh, o.maxWorkingVertices);
    if (o.longEdgeFactor > 0 && working.mesh.positions.size() < o.maxWorkingVertices / 4)
        working = refineLongEdges(std::move(working), o.longEdgeFactor * evenEdgeLength(working.mesh, o.maxWorkingVertices),
                                  o.maxWorkingVertices);
    double simplifyMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (o.cancel && o.cancel->load()) throw Error(ErrorCode::Cancelled, "cancelled after simplification");
    RoiResult w;
    std::vector<float> appearance;
    double appearanceMs = 0;
    // The appearance term needs only the working mesh and the paint: it runs beside the
    // geometric interest, so that their serial parts overlap (both are deterministic alone).
    auto paintTerm = [&] {
        const auto begin = std::chrono::steady_clock::now();
        appearance = appearanceInterest(working.mesh, paint, o.appearance);
        appearanceMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - begin).count();
    };
    if (paint.empty()) w = computeRoiOnMesh(working.mesh, o);
    else tbb::parallel_invoke([&] { w = computeRoiOnMesh(working.mesh, o); }, paintTerm);
    if (!paint.empty()) {
        w.appearance = std::move(appearance);
        for (size_t v = 0; v < w.interest.size(); ++v)
            w.interest[v] = std::max(w.interest[v], std::clamp(o.appearanceWeight * w.appearance[v], 0.f, 1.f));
        w.timingsMs["appearance"] = appearanceMs;
    }
    start = std::chrono::steady_clock::now();
    SurfaceLocator locator(working.mesh);
    const auto at = locator.locate(surface.mesh.positions);  // once, for the four fields
    RoiResult r;
    r.interest = locator.interpolate(w.interest, at);
    r.distinctness = locator.interpolate(w.distinctness, at);
    r.association = locator.interpolate(w.association, at);
    r.extremity = locator.interpolate(w.extremity, at);
    if (!w.appearance.empty()) r.appearance = locator.interpolate(w.appearance, at);
    // Barycentric weights sum to 1 only up to rounding: keep every field inside [0, 1].
    for (auto* field : {&r.interest, &r.distinctness, &r.association, &r.extremity, &r.appearance})
        for (float& v : *field) v = std::clamp(v, 0.f, 1.f);
    r.limbLike = w.limbLike;
    r.hullVolume = w.hullVolume;
    r.objectVolume = w.objectVolume;
    for (uint32_t v : w.extremeVertices) r.extremeVertices.push_back(working.sourceVertex[v]);
    r.timingsMs = w.timingsMs;
    r.timingsMs["simplify"] = simplifyMs;
    r.timingsMs["map_back"] = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    r.working.interest = std::move(w.interest);
    r.working.mesh = working.mesh;  // a copy: the locator above refers to it until the return
    return r;
}

}  // namespace vantage::engine
