// MDS (Eigen + Spectra), the convex hull (Qhull, reentrant C API: its C++ API does not compile
// as C++20), a voxel volume for open meshes, and Eq. 4.
#include "vantage/engine/roi/extremity.hpp"

#include <Eigen/Core>
#include <Spectra/MatOp/DenseSymMatProd.h>
#include <Spectra/SymEigsSolver.h>
#include <tbb/parallel_for.h>

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cmath>

namespace vantage::engine {
namespace {

/// `count` landmarks spread by farthest-point sampling over the matrix, starting from the most
/// eccentric vertex (largest row sum, lowest index on ties), so the choice does not depend on
/// the vertex order.
std::vector<uint32_t> farthestPointLandmarks(const DistanceMatrix& m, size_t count) {
    std::vector<uint32_t> out;
    double bestSum = -1;
    uint32_t first = 0;
    for (size_t i = 0; i < m.n; ++i) {
        double s = 0;
        const float* row = m.row(i);
        for (size_t j = 0; j < m.n; ++j) s += row[j];
        if (s > bestSum) bestSum = s, first = uint32_t(i);
    }
    std::vector<float> nearest(m.n, INFINITY);
    for (uint32_t next = first; out.size() < count;) {
        out.push_back(next);
        const float* row = m.row(next);
        float far = -1;
        for (size_t j = 0; j < m.n; ++j) {
            nearest[j] = std::min(nearest[j], row[j]);
            if (nearest[j] > far) far = nearest[j], next = uint32_t(j);
        }
        if (!(far > 0)) break;  // every vertex is a landmark already
    }
    return out;
}

}  // namespace

std::vector<Vec3f> classicalMds(const DistanceMatrix& m, size_t landmarkCount) {
    std::vector<Vec3f> out(m.n, Vec3f{0, 0, 0});
    if (m.n < 5) return out;
    std::vector<uint32_t> landmarks;
    if (landmarkCount == 0 || landmarkCount >= m.n) {
        for (uint32_t i = 0; i < m.n; ++i) landmarks.push_back(i);
    } else {
        landmarks = farthestPointLandmarks(m, landmarkCount);
    }
    const Eigen::Index l = Eigen::Index(landmarks.size());
    if (l < 5) return out;
    // B = −½ J Δ² J over the landmarks, with each landmark column's mean of Δ².
    Eigen::MatrixXd sq(l, l);
    for (Eigen::Index i = 0; i < l; ++i) {
        const float* row = m.row(landmarks[size_t(i)]);
        for (Eigen::Index j = 0; j < l; ++j) sq(i, j) = double(row[landmarks[size_t(j)]]) * row[landmarks[size_t(j)]];
    }
    const Eigen::VectorXd columnMean = sq.colwise().mean().transpose();
    const double grandMean = columnMean.mean();
    Eigen::MatrixXd b(l, l);
    for (Eigen::Index i = 0; i < l; ++i)
        for (Eigen::Index j = 0; j < l; ++j) b(i, j) = -0.5 * (sq(i, j) - columnMean[i] - columnMean[j] + grandMean);
    Spectra::DenseSymMatProd<double> op(b);
    const Eigen::Index nev = 3, ncv = std::min<Eigen::Index>(l, 20);
    Spectra::SymEigsSolver<Spectra::DenseSymMatProd<double>> eigs(op, nev, ncv);
    eigs.init();
    eigs.compute(Spectra::SortRule::LargestAlge, 1000, 1e-8);
    if (eigs.info() != Spectra::CompInfo::Successful) return out;
    const Eigen::VectorXd values = eigs.eigenvalues();
    const Eigen::MatrixXd vectors = eigs.eigenvectors();
    // Landmark MDS (de Silva and Tenenbaum 2004): a point with squared distances δ to the
    // landmarks sits at −½ v_k·(δ − mean) / sqrt(λ_k) on axis k. For a landmark that is
    // sqrt(λ_k) v_k, so with every vertex a landmark this is classical MDS.
    Eigen::Matrix<double, 3, Eigen::Dynamic> project(3, l);
    for (int k = 0; k < 3; ++k) {
        // An eigenvector's sign is arbitrary: fix it so the result is deterministic.
        double sign = 1;
        for (Eigen::Index i = 0; i < l; ++i)
            if (std::fabs(vectors(i, k)) > 1e-12) {
                sign = vectors(i, k) > 0 ? 1 : -1;
                break;
            }
        const double scale = values[k] > 0 ? -0.5 * sign / std::sqrt(values[k]) : 0.0;
        project.row(k) = scale * vectors.col(k).transpose();
    }
    tbb::parallel_for(size_t(0), m.n, [&](size_t v) {
        Eigen::VectorXd delta(l);
        const float* row = m.row(v);
        for (Eigen::Index i = 0; i < l; ++i)
            delta[i] = double(row[landmarks[size_t(i)]]) * row[landmarks[size_t(i)]] - columnMean[i];
        const Eigen::Vector3d y = project * delta;
        out[v] = {float(y[0]), float(y[1]), float(y[2])};
    });
    return out;
}

Hull convexHull(const std::vector<Vec3f>& points) {
    Hull hull;
    if (points.size() < 4) return hull;
    std::vector<coordT> coords;
    coords.reserve(points.size() * 3);
    for (const auto& p : points) coords.insert(coords.end(), {coordT(p.x), coordT(p.y), coordT(p.z)});
    qhT qh_qh;
    qhT* qh = &qh_qh;
    QHULL_LIB_CHECK
    qh_zero(qh, nullptr);
    char options[] = "qhull Qt";
    // Qhull reports to a stream; a library never prints, so its messages go to memory and away
    // (a flat point set, which has no hull, is an ordinary outcome here).
    char* messages = nullptr;
    size_t messagesSize = 0;
    FILE* sink = open_memstream(&messages, &messagesSize);
    int exitcode = qh_new_qhull(qh, 3, int(points.size()), coords.data(), False, options, nullptr, sink);
    if (exitcode == 0) {
        qh_getarea(qh, qh->facet_list);
        hull.volume = qh->totvol;
        vertexT* vertex;
        FORALLvertices hull.vertices.push_back(uint32_t(qh_pointid(qh, vertex->point)));
        std::sort(hull.vertices.begin(), hull.vertices.end());
        facetT* facet;
        FORALLfacets {
            hull.planes.push_back({facet->normal[0], facet->normal[1], facet->normal[2], facet->offset});
            hull.areas.push_back(facet->f.area);
        }
    }
    qh_freeqhull(qh, !qh_ALL);
    int curlong, totlong;
    qh_memfreeshort(qh, &curlong, &totlong);
    if (sink) fclose(sink);
    free(messages);
    return hull;
}

double enclosedVolume(const TriangleMesh& mesh, int resolution, int closing) {
    Bounds3f box;
    for (const auto& p : mesh.positions) box.add(p);
    Vec3f size = box.diagonal();
    float longest = std::max({size.x, size.y, size.z});
    if (!(longest > 0)) return 0;
    const float voxel = longest / float(resolution);
    // Empty margin on each side, wider than the closing's dilation, so that the outside stays
    // connected around the model.
    closing = std::max(0, closing);
    const int margin = closing + 1;
    const int nx = int(std::ceil(size.x / voxel)) + 1 + 2 * margin, ny = int(std::ceil(size.y / voxel)) + 1 + 2 * margin,
              nz = int(std::ceil(size.z / voxel)) + 1 + 2 * margin;
    const Vec3f origin = box.min - Vec3f{voxel, voxel, voxel} * float(margin);
    std::vector<uint8_t> state(size_t(nx) * size_t(ny) * size_t(nz), 0);  // 1 surface, 2 outside
    auto index = [&](int x, int y, int z) { return (size_t(z) * size_t(ny) + size_t(y)) * size_t(nx) + size_t(x); };
    for (const auto& t : mesh.triangles) {
        Vec3f a = mesh.positions[t[0]], b = mesh.positions[t[1]], c = mesh.positions[t[2]];
        float longestEdge = std::max({length(b - a), length(c - a), length(c - b)});
        int steps = std::max(1, int(std::ceil(2 * longestEdge / voxel)));
        for (int i = 0; i <= steps; ++i)
            for (int j = 0; j <= steps - i; ++j) {
                float u = float(i) / float(steps), v = float(j) / float(steps);
                Vec3f p = a + (b - a) * u + (c - a) * v - origin;
                int x = std::clamp(int(p.x / voxel), 0, nx - 1), y = std::clamp(int(p.y / voxel), 0, ny - 1),
                    z = std::clamp(int(p.z / voxel), 0, nz - 1);
                state[index(x, y, z)] = 1;
            }
    }
    const int d[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    // Morphological closing, so that holes smaller than about 2·closing voxels do not let the
    // outside in: dilate the surface (3: grown), flood the outside around the grown surface,
    // then grow the outside back by the same amount (the erosion of the closed solid).
    std::vector<uint8_t> grown = state;
    for (int step = 0; step < closing; ++step) {
        std::vector<uint8_t> next = grown;
        for (int z = 0; z < nz; ++z)
            for (int y = 0; y < ny; ++y)
                for (int x = 0; x < nx; ++x) {
                    if (!grown[index(x, y, z)]) continue;
                    for (const auto& s : d) {
                        int X = x + s[0], Y = y + s[1], Z = z + s[2];
                        if (X >= 0 && Y >= 0 && Z >= 0 && X < nx && Y < ny && Z < nz) next[index(X, Y, Z)] = 1;
                    }
                }
        grown.swap(next);
    }
    std::vector<uint8_t> outside(state.size(), 0);
    std::vector<std::array<int, 3>> queue{{0, 0, 0}};
    outside[index(0, 0, 0)] = 1;
    while (!queue.empty()) {
        auto [x, y, z] = queue.back();
        queue.pop_back();
        for (const auto& s : d) {
            int X = x + s[0], Y = y + s[1], Z = z + s[2];
            if (X < 0 || Y < 0 || Z < 0 || X >= nx || Y >= ny || Z >= nz) continue;
            size_t k = index(X, Y, Z);
            if (!outside[k] && !grown[k]) {
                outside[k] = 1;
                queue.push_back({X, Y, Z});
            }
        }
    }
    for (int step = 0; step < closing; ++step) {
        std::vector<uint8_t> next = outside;
        for (int z = 0; z < nz; ++z)
            for (int y = 0; y < ny; ++y)
                for (int x = 0; x < nx; ++x) {
                    size_t k = index(x, y, z);
                    if (!outside[k]) continue;
                    for (const auto& s : d) {
                        int X = x + s[0], Y = y + s[1], Z = z + s[2];
                        if (X >= 0 && Y >= 0 && Z >= 0 && X < nx && Y < ny && Z < nz && !state[index(X, Y, Z)])
                            next[index(X, Y, Z)] = 1;
                    }
                }
        outside.swap(next);
    }
    double inside = 0;
    for (size_t k = 0; k < state.size(); ++k) inside += outside[k] ? 0.0 : (state[k] ? 0.5 : 1.0);
    return inside * double(voxel) * voxel * voxel;
}

std::vector<double> maximumPersistence(const std::vector<double>& f, const std::vector<std::vector<uint32_t>>& ring) {
    const size_t n = f.size();
    std::vector<uint32_t> order(n);
    for (uint32_t v = 0; v < n; ++v) order[v] = v;
    auto higher = [&](uint32_t a, uint32_t b) { return f[a] > f[b] || (f[a] == f[b] && a < b); };
    std::sort(order.begin(), order.end(), higher);
    std::vector<uint32_t> parent(n, UINT32_MAX), peak(n);
    std::vector<double> out(n, 0.0);
    auto find = [&](uint32_t v) {
        while (parent[v] != v) v = parent[v] = parent[parent[v]];
        return v;
    };
    for (uint32_t v : order) {
        parent[v] = v, peak[v] = v;
        for (uint32_t w : ring[v]) {
            if (parent[w] == UINT32_MAX) continue;  // not yet in the superlevel set
            uint32_t a = find(v), b = find(w);
            if (a == b) continue;
            if (higher(peak[b], peak[a])) std::swap(a, b);  // a keeps the higher peak
            out[peak[b]] = f[peak[b]] - f[v];
            parent[b] = a;
        }
    }
    for (uint32_t v = 0; v < n; ++v)
        if (parent[v] == v && peak[v] == v) out[v] = INFINITY;  // the highest peak of a part
    return out;
}

double hullDepth(const Hull& hull, Vec3f p) {
    double outside = -INFINITY;
    for (const auto& f : hull.planes) outside = std::max(outside, f[0] * p.x + f[1] * p.y + f[2] * p.z + f[3]);
    return hull.planes.empty() ? INFINITY : std::max(0.0, -outside);
}

std::vector<uint32_t> extremeVertices(const TriangleMesh& mesh, const DistanceMatrix& geo, const std::vector<Vec3f>& mds,
                                      const Hull& mdsHull, float neighbourhood, float minProminence) {
    const size_t n = mesh.positions.size();
    std::vector<double> sum(n, 0.0);
    for (size_t i = 0; i < n; ++i) {
        const float* r = geo.row(i);
        for (size_t j = 0; j < n; ++j) sum[i] += r[j];
    }
    std::vector<std::vector<uint32_t>> ring(n);
    for (const auto& t : mesh.triangles)
        for (int k = 0; k < 3; ++k) ring[t[size_t(k)]].push_back(t[size_t((k + 1) % 3)]), ring[t[size_t((k + 1) % 3)]].push_back(t[size_t(k)]);
    // Prominence: a tip is far from everything, so its summed distance is above the mesh's
    // mean. This drops the other maxima of the functional, at the centre of a symmetric body
    // (between four legs, say), which are on the MDS hull too but are no extremity.
    double mean = 0;
    for (double v : sum) mean += v;
    mean /= double(std::max<size_t>(n, 1));
    // Eq. 4 asks for a hull vertex that is a local maximum. On a sampled mesh the maximum at a
    // tip is often a vertex just inside the hull rather than on it, and which one is on it
    // changes with the sampling. So: the local maxima within half the neighbourhood of the
    // hull's surface in MDS space (whose units are the normalised geodesic's), or on the hull
    // when there is no neighbourhood.
    std::vector<char> onHull(n, 0);
    for (uint32_t v : mdsHull.vertices)
        if (v < n) onHull[v] = 1;
    const std::vector<double> prominence = maximumPersistence(sum, ring);
    std::vector<uint32_t> out;
    for (uint32_t v = 0; v < n; ++v) {
        if (ring[v].empty() || sum[v] <= mean) continue;
        if (!std::all_of(ring[v].begin(), ring[v].end(), [&](uint32_t w) { return sum[v] > sum[w]; })) continue;
        const float* r = geo.row(v);
        bool strict = true;
        if (neighbourhood > 0)
            for (size_t w = 0; w < n && strict; ++w)
                if (w != v && r[w] <= neighbourhood && sum[w] >= sum[v]) strict = false;
        const bool nearHull = onHull[v] || (neighbourhood > 0 && hullDepth(mdsHull, mds[v]) <= neighbourhood / 2);
        if (strict && nearHull && prominence[v] / double(n) >= minProminence) out.push_back(v);
    }
    return out;
}

}  // namespace vantage::engine
