// Turning a prepared model and its regions of interest, for measuring the up estimate under
// rotation (bench_upright, and the test that guards its rate): the interest is intrinsic, so it
// is computed once and carried along with the turned vertices.
#pragma once

#include "vantage/engine/mesh/prepare.hpp"
#include "vantage/engine/roi/roi.hpp"
#include "vantage/engine/views/views.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace vantage::test {

struct Rotation {
    std::array<std::array<float, 3>, 3> m{};  // rows
    engine::Vec3f apply(engine::Vec3f v) const {
        return {m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z, m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
                m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z};
    }
    engine::Vec3f applyTransposed(engine::Vec3f v) const {
        return {m[0][0] * v.x + m[1][0] * v.y + m[2][0] * v.z, m[0][1] * v.x + m[1][1] * v.y + m[2][1] * v.z,
                m[0][2] * v.x + m[1][2] * v.y + m[2][2] * v.z};
    }
};

/// The 24 rotations that map the file axes onto the file axes (signed permutations, det +1);
/// the identity first.
inline std::vector<Rotation> axisAlignedRotations() {
    std::vector<Rotation> out;
    const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    for (const auto& p : perms)
        for (int signs = 0; signs < 8; ++signs) {
            Rotation r;
            for (int i = 0; i < 3; ++i) r.m[size_t(i)][size_t(p[i])] = (signs >> i & 1) ? -1.f : 1.f;
            const auto& m = r.m;
            const float det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
                              m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
            if (det > 0) out.push_back(r);
        }
    return out;  // the identity (perm 0, signs 0) comes first
}

/// A uniformly random rotation (Shoemake), from a splitmix64 stream: the same on every platform.
inline Rotation randomRotation(uint64_t& state) {
    auto next = [&] {
        uint64_t z = (state += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return double((z ^ (z >> 31)) >> 11) * 0x1p-53;
    };
    const double u1 = next(), u2 = next(), u3 = next(), pi = 3.14159265358979323846;
    const double a = std::sqrt(1 - u1), b = std::sqrt(u1);
    const double w = a * std::sin(2 * pi * u2), x = a * std::cos(2 * pi * u2), y = b * std::sin(2 * pi * u3),
                 z = b * std::cos(2 * pi * u3);
    Rotation r;
    r.m = {{{float(1 - 2 * (y * y + z * z)), float(2 * (x * y - z * w)), float(2 * (x * z + y * w))},
            {float(2 * (x * y + z * w)), float(1 - 2 * (x * x + z * z)), float(2 * (y * z - x * w))},
            {float(2 * (x * z - y * w)), float(2 * (y * z + x * w)), float(1 - 2 * (x * x + y * y))}}};
    return r;
}

/// The up selectViews estimates for the model turned by `r`, as an OBJ of it would be read
/// (+Y convention, the geometry allowed to overturn it), turned back into the model's frame.
inline engine::ViewResult viewsTurned(const engine::Surface& s, const engine::RoiResult& roi, const Rotation& r,
                                      engine::ViewOptions o = {}) {
    engine::TriangleMesh mesh = s.mesh, working = roi.working.mesh;
    for (auto& p : mesh.positions) p = r.apply(p);
    for (auto& p : working.positions) p = r.apply(p);
    engine::Sphere bound = s.boundingSphere;
    bound.center = r.apply(bound.center);
    std::vector<engine::Vec3f> tips = engine::limbTips(s, roi);
    for (auto& p : tips) p = r.apply(p);
    o.up = {0, 1, 0};
    o.estimateUp = true;
    engine::ViewResult v = roi.working.mesh.positions.empty()
                               ? engine::selectViews(mesh, bound, mesh, roi.interest, o, tips)
                               : engine::selectViews(mesh, bound, working, roi.working.interest, o, tips);
    v.up = r.applyTransposed(v.up);
    v.upEstimate.runnerUp = r.applyTransposed(v.upEstimate.runnerUp);
    for (auto& view : v.views) view.direction = r.applyTransposed(view.direction);
    return v;
}

}  // namespace vantage::test
