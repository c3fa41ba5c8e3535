// Closest point on a triangle mesh with a grid searched in growing shells.
#include "vantage/engine/surface_map.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace vantage::engine {
namespace {

/// Closest point of triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5) as
/// barycentric weights; returns the squared distance.
float closestOnTriangle(Vec3f p, Vec3f a, Vec3f b, Vec3f c, std::array<float, 3>& w) {
    Vec3f ab = b - a, ac = c - a, ap = p - a;
    float d1 = dot(ab, ap), d2 = dot(ac, ap);
    auto finish = [&](float u, float v, float t) {
        w = {u, v, t};
        Vec3f q = a * u + b * v + c * t;
        return dot(p - q, p - q);
    };
    if (d1 <= 0 && d2 <= 0) return finish(1, 0, 0);
    Vec3f bp = p - b;
    float d3 = dot(ab, bp), d4 = dot(ac, bp);
    if (d3 >= 0 && d4 <= d3) return finish(0, 1, 0);
    float vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) {
        float v = d1 / (d1 - d3);
        return finish(1 - v, v, 0);
    }
    Vec3f cp = p - c;
    float d5 = dot(ab, cp), d6 = dot(ac, cp);
    if (d6 >= 0 && d5 <= d6) return finish(0, 0, 1);
    float vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) {
        float t = d2 / (d2 - d6);
        return finish(1 - t, 0, t);
    }
    float va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
        float t = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return finish(0, 1 - t, t);
    }
    float denom = 1 / (va + vb + vc);
    if (!std::isfinite(denom)) return finish(1, 0, 0);  // degenerate triangle
    float v = vb * denom, t = vc * denom;
    return finish(1 - v - t, v, t);
}

}  // namespace

SurfaceLocator::SurfaceLocator(const TriangleMesh& mesh) : mesh_(mesh) {
    Bounds3f box;
    for (const auto& p : mesh.positions) box.add(p);
    Vec3f size = box.diagonal();
    // Cells about twice the typical triangle's size (from the area: flat meshes have no volume).
    double area = 0;
    for (const auto& t : mesh.triangles)
        area += 0.5 * length(cross(mesh.positions[t[1]] - mesh.positions[t[0]], mesh.positions[t[2]] - mesh.positions[t[0]]));
    cell_ = float(2 * std::sqrt(area / double(std::max<size_t>(mesh.triangles.size(), 1))));
    float longest = std::max({size.x, size.y, size.z, 1e-30f});
    if (!(cell_ > 0) || !std::isfinite(cell_)) cell_ = longest;
    cell_ = std::clamp(cell_, longest / 256.f, longest);
    origin_ = box.min;
    for (int k = 0; k < 3; ++k) dims_[size_t(k)] = std::max(1, int(std::ceil(size[k] / cell_)) + 1);
    const size_t nCells = size_t(dims_[0]) * size_t(dims_[1]) * size_t(dims_[2]);
    std::vector<std::pair<uint32_t, uint32_t>> entries;  // (cell, triangle)
    for (uint32_t t = 0; t < mesh.triangles.size(); ++t) {
        Bounds3f tb;
        for (uint32_t v : mesh.triangles[t]) tb.add(mesh.positions[v]);
        int lo[3], hi[3];
        for (int k = 0; k < 3; ++k) {
            lo[k] = std::clamp(int((tb.min[k] - origin_[k]) / cell_), 0, dims_[size_t(k)] - 1);
            hi[k] = std::clamp(int((tb.max[k] - origin_[k]) / cell_), 0, dims_[size_t(k)] - 1);
        }
        for (int z = lo[2]; z <= hi[2]; ++z)
            for (int y = lo[1]; y <= hi[1]; ++y)
                for (int x = lo[0]; x <= hi[0]; ++x)
                    entries.push_back({uint32_t((size_t(z) * size_t(dims_[1]) + size_t(y)) * size_t(dims_[0]) + size_t(x)), t});
    }
    std::sort(entries.begin(), entries.end());
    cellStart_.assign(nCells + 1, 0);
    for (const auto& e : entries) ++cellStart_[e.first + 1];
    for (size_t c = 0; c < nCells; ++c) cellStart_[c + 1] += cellStart_[c];
    cellTriangles_.resize(entries.size());
    for (size_t i = 0; i < entries.size(); ++i) cellTriangles_[i] = entries[i].second;
}

SurfacePoint SurfaceLocator::closest(Vec3f p) const {
    SurfacePoint best;
    float bestD2 = INFINITY;
    int c[3];
    for (int k = 0; k < 3; ++k) c[k] = std::clamp(int((p[k] - origin_[k]) / cell_), 0, dims_[size_t(k)] - 1);
    const int maxShell = std::max({dims_[0], dims_[1], dims_[2]});
    for (int shell = 0; shell <= maxShell; ++shell) {
        // Everything in shells beyond this one is at least (shell − 1) cells away.
        if (shell > 1 && std::isfinite(bestD2) && float(shell - 1) * cell_ * float(shell - 1) * cell_ > bestD2) break;
        bool any = false;
        for (int z = std::max(0, c[2] - shell); z <= std::min(dims_[2] - 1, c[2] + shell); ++z)
            for (int y = std::max(0, c[1] - shell); y <= std::min(dims_[1] - 1, c[1] + shell); ++y)
                for (int x = std::max(0, c[0] - shell); x <= std::min(dims_[0] - 1, c[0] + shell); ++x) {
                    bool onShell = std::max({std::abs(x - c[0]), std::abs(y - c[1]), std::abs(z - c[2])}) == shell;
                    // Inside the shell's faces only the two x ends are on it: jump across.
                    if (!onShell) {
                        x = c[0] + shell - 1;
                        continue;
                    }
                    any = true;
                    size_t cell = (size_t(z) * size_t(dims_[1]) + size_t(y)) * size_t(dims_[0]) + size_t(x);
                    for (uint32_t k = cellStart_[cell]; k < cellStart_[cell + 1]; ++k) {
                        uint32_t t = cellTriangles_[k];
                        const auto& tri = mesh_.triangles[t];
                        std::array<float, 3> w;
                        float d2 = closestOnTriangle(p, mesh_.positions[tri[0]], mesh_.positions[tri[1]],
                                                     mesh_.positions[tri[2]], w);
                        if (d2 < bestD2 || (d2 == bestD2 && t < best.triangle)) bestD2 = d2, best = {t, w};
                    }
                }
        if (!any) break;  // the shell lies wholly outside the grid: nothing farther either
    }
    return best;
}

std::vector<float> SurfaceLocator::transfer(const std::vector<float>& values, const std::vector<Vec3f>& points) const {
    std::vector<float> out(points.size(), 0.f);
    if (mesh_.triangles.empty()) return out;
    tbb::parallel_for(size_t(0), points.size(), [&](size_t i) {
        SurfacePoint s = closest(points[i]);
        const auto& tri = mesh_.triangles[s.triangle];
        out[i] = s.weight[0] * values[tri[0]] + s.weight[1] * values[tri[1]] + s.weight[2] * values[tri[2]];
    });
    return out;
}

}  // namespace vantage::engine
