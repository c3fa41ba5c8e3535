// Closest point on a triangle mesh: Embree's BVH point queries with an exact point-triangle test.
#include "vantage/engine/roi/surface_map.hpp"

#include "vantage/engine/mesh/embree_scene.hpp"

#include <tbb/blocked_range.h>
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

/// A triangle's plane: corner a and the normal n = (b − a) × (c − a) scaled by 1/|n|, so that
/// n · (p − a) is p's signed distance from the plane, up to `slack` of rounding. The normal is
/// found in double: in float, a sliver's cross product loses most of its digits (its direction
/// was off by up to 46 × the slack for slivers 1e5 times longer than high).
struct TrianglePlane {
    Vec3f a, unitNormal;
    float slack;
};

struct SurfaceLocator::Bvh : EmbreeScene {
    explicit Bvh(const TriangleMesh& mesh) : EmbreeScene(mesh) {
        planes.reserve(mesh.triangles.size());
        for (const auto& t : mesh.triangles) {
            const Vec3f a = mesh.positions[t[0]], b = mesh.positions[t[1]], c = mesh.positions[t[2]];
            const double ux = double(b.x) - a.x, uy = double(b.y) - a.y, uz = double(b.z) - a.z;
            const double vx = double(c.x) - a.x, vy = double(c.y) - a.y, vz = double(c.z) - a.z;
            const double nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
            const double len = std::sqrt(nx * nx + ny * ny + nz * nz);
            // The rounding of the float distance grows with the coordinates' size (a point on a
            // corner other than a is at a distance of a few ulps, not 0).
            const float size = std::max({std::fabs(a.x), std::fabs(a.y), std::fabs(a.z)}) + length(b - a) + length(c - a);
            // A degenerate triangle has no plane: a zero normal bounds nothing and never rejects.
            const Vec3f unit = len > 0 && std::isfinite(len) ? Vec3f{float(nx / len), float(ny / len), float(nz / len)} : Vec3f{0, 0, 0};
            planes.push_back({a, unit, 1e-5f * size});
        }
    }
    std::vector<TrianglePlane> planes;
};

namespace {

struct Query {
    const TriangleMesh* mesh;
    const std::vector<TrianglePlane>* planes;
    Vec3f p;
    float bestD2 = INFINITY;
    SurfacePoint best;
    bool found = false;
};

bool visitTriangle(RTCPointQueryFunctionArguments* args) {
    auto& q = *static_cast<Query*>(args->userPtr);
    const uint32_t t = args->primID;
    // The distance to a triangle's plane bounds the distance to the triangle from below: most
    // of the triangles whose boxes the search sphere touches are rejected by one dot product.
    // Strictly greater, so that a tie still reaches the exact test (the lowest index wins).
    const TrianglePlane& plane = (*q.planes)[t];
    const float h = std::fabs(dot(q.p - plane.a, plane.unitNormal)) - plane.slack;
    if (q.found && h > 0 && h * h > q.bestD2 * (1 + 1e-4f)) return false;
    const auto& tri = q.mesh->triangles[t];
    std::array<float, 3> w;
    float d2 = closestOnTriangle(q.p, q.mesh->positions[tri[0]], q.mesh->positions[tri[1]], q.mesh->positions[tri[2]], w);
    if (d2 < q.bestD2 || (d2 == q.bestD2 && t < q.best.triangle) || !q.found) {
        q.bestD2 = d2;
        q.best = {t, w};
        q.found = true;
        args->query->radius = std::sqrt(d2);  // shrink the search to what can still be closer
        return true;
    }
    return false;
}

}  // namespace

SurfaceLocator::SurfaceLocator(const TriangleMesh& mesh) : mesh_(mesh), bvh_(std::make_unique<Bvh>(mesh)) {}

SurfaceLocator::~SurfaceLocator() = default;

SurfacePoint SurfaceLocator::closest(Vec3f p, uint32_t hint) const {
    Query q;
    q.mesh = &mesh_, q.planes = &bvh_->planes, q.p = p;
    if (!bvh_->scene) return q.best;
    RTCPointQuery query;
    query.x = p.x, query.y = p.y, query.z = p.z, query.time = 0, query.radius = INFINITY;
    if (hint < mesh_.triangles.size()) {
        // The hint's distance bounds the answer, so the search starts small. The bound is
        // padded: a triangle exactly as close (a tie) is still visited, and the lowest wins.
        const auto& tri = mesh_.triangles[hint];
        std::array<float, 3> w;
        q.bestD2 = closestOnTriangle(p, mesh_.positions[tri[0]], mesh_.positions[tri[1]], mesh_.positions[tri[2]], w);
        q.best = {hint, w};
        q.found = true;
        query.radius = std::sqrt(q.bestD2) * (1 + 1e-4f) + 1e-30f;
    }
    RTCPointQueryContext context;
    rtcInitPointQueryContext(&context);
    rtcPointQuery(bvh_->scene, &query, &context, &visitTriangle, &q);
    return q.best;
}

std::vector<SurfacePoint> SurfaceLocator::locate(const std::vector<Vec3f>& points) const {
    std::vector<SurfacePoint> out(points.size());
    if (mesh_.triangles.empty()) return out;
    // Consecutive points (a mesh's vertices) are usually close: each run of points starts its
    // search from the previous answer. The answer is the closest triangle either way.
    tbb::parallel_for(tbb::blocked_range<size_t>(0, points.size(), 256), [&](const tbb::blocked_range<size_t>& r) {
        uint32_t hint = UINT32_MAX;
        for (size_t i = r.begin(); i != r.end(); ++i) hint = (out[i] = closest(points[i], hint)).triangle;
    });
    return out;
}

std::vector<float> SurfaceLocator::interpolate(const std::vector<float>& values, const std::vector<SurfacePoint>& at) const {
    std::vector<float> out(at.size(), 0.f);
    if (mesh_.triangles.empty()) return out;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, at.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i != r.end(); ++i) {
            const auto& tri = mesh_.triangles[at[i].triangle];
            out[i] = at[i].weight[0] * values[tri[0]] + at[i].weight[1] * values[tri[1]] + at[i].weight[2] * values[tri[2]];
        }
    });
    return out;
}

std::vector<float> SurfaceLocator::transfer(const std::vector<float>& values, const std::vector<Vec3f>& points) const {
    return interpolate(values, locate(points));
}

}  // namespace vantage::engine
