// Matrix helpers for scene transforms.
#include "vantage/engine/core/math.hpp"

namespace vantage::engine {

Mat4f operator*(const Mat4f& a, const Mat4f& b) {
    Mat4f r;
    for (int c = 0; c < 4; ++c)
        for (int row = 0; row < 4; ++row) {
            float s = 0;
            for (int k = 0; k < 4; ++k) s += a(row, k) * b(k, c);
            r(row, c) = s;
        }
    return r;
}

Mat4f composeTrs(Vec3f t, Vec4f q, Vec3f s) {
    float n = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
    if (n > 0 && std::isfinite(n)) q = {q.x / n, q.y / n, q.z / n, q.w / n};
    else q = {0, 0, 0, 1};
    const float x = q.x, y = q.y, z = q.z, w = q.w;
    Mat4f m;
    m(0, 0) = (1 - 2 * (y * y + z * z)) * s.x;
    m(1, 0) = (2 * (x * y + z * w)) * s.x;
    m(2, 0) = (2 * (x * z - y * w)) * s.x;
    m(0, 1) = (2 * (x * y - z * w)) * s.y;
    m(1, 1) = (1 - 2 * (x * x + z * z)) * s.y;
    m(2, 1) = (2 * (y * z + x * w)) * s.y;
    m(0, 2) = (2 * (x * z + y * w)) * s.z;
    m(1, 2) = (2 * (y * z - x * w)) * s.z;
    m(2, 2) = (1 - 2 * (x * x + y * y)) * s.z;
    m(0, 3) = t.x;
    m(1, 3) = t.y;
    m(2, 3) = t.z;
    return m;
}

Vec3f transformPoint(const Mat4f& m, Vec3f p) {
    return {m(0, 0) * p.x + m(0, 1) * p.y + m(0, 2) * p.z + m(0, 3),
            m(1, 0) * p.x + m(1, 1) * p.y + m(1, 2) * p.z + m(1, 3),
            m(2, 0) * p.x + m(2, 1) * p.y + m(2, 2) * p.z + m(2, 3)};
}

Vec3f transformVector(const Mat4f& m, Vec3f v) {
    return {m(0, 0) * v.x + m(0, 1) * v.y + m(0, 2) * v.z, m(1, 0) * v.x + m(1, 1) * v.y + m(1, 2) * v.z,
            m(2, 0) * v.x + m(2, 1) * v.y + m(2, 2) * v.z};
}

Vec3f transformNormal(const Mat4f& m, Vec3f n) {
    // The cofactor matrix is the inverse transpose times the determinant; the scale is dropped
    // by the normalisation, and the sign is kept so that mirrored normals still point outwards.
    Vec3f c0{m(0, 0), m(1, 0), m(2, 0)}, c1{m(0, 1), m(1, 1), m(2, 1)}, c2{m(0, 2), m(1, 2), m(2, 2)};
    Vec3f r0 = cross(c1, c2), r1 = cross(c2, c0), r2 = cross(c0, c1);
    Vec3f out = r0 * n.x + r1 * n.y + r2 * n.z;
    return normalizedOr(out, n);
}

float determinant3x3(const Mat4f& m) {
    Vec3f c0{m(0, 0), m(1, 0), m(2, 0)}, c1{m(0, 1), m(1, 1), m(2, 1)}, c2{m(0, 2), m(1, 2), m(2, 2)};
    return dot(c0, cross(c1, c2));
}

bool isFinite(const Mat4f& m) {
    for (float v : m.m)
        if (!std::isfinite(v)) return false;
    return true;
}

}  // namespace vantage::engine
