// Small value types for geometry: vectors and a column-major 4×4 matrix.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

namespace vantage::engine {

struct Vec2f {
    float x = 0, y = 0;
};

struct Vec3f {
    float x = 0, y = 0, z = 0;
    float& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
    float operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
};

struct Vec4f {
    float x = 0, y = 0, z = 0, w = 0;
};

inline Vec3f operator+(Vec3f a, Vec3f b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline Vec3f operator-(Vec3f a, Vec3f b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Vec3f operator*(Vec3f a, float s) { return {a.x * s, a.y * s, a.z * s}; }
inline Vec3f operator*(float s, Vec3f a) { return a * s; }
inline Vec3f& operator+=(Vec3f& a, Vec3f b) { return a = a + b; }
inline bool operator==(Vec3f a, Vec3f b) { return a.x == b.x && a.y == b.y && a.z == b.z; }
inline float dot(Vec3f a, Vec3f b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3f cross(Vec3f a, Vec3f b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline float length(Vec3f a) { return std::sqrt(dot(a, a)); }
inline Vec3f normalizedOr(Vec3f a, Vec3f fallback) {
    float l = length(a);
    return l > 0 && std::isfinite(l) ? a * (1.f / l) : fallback;
}
inline bool isFinite(Vec3f a) { return std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z); }

/// Column-major 4×4 matrix (glTF's order): m[col * 4 + row].
struct Mat4f {
    std::array<float, 16> m{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

    static Mat4f identity() { return {}; }
    float operator()(int row, int col) const { return m[col * 4 + row]; }
    float& operator()(int row, int col) { return m[col * 4 + row]; }
};

Mat4f operator*(const Mat4f& a, const Mat4f& b);
/// T * R * S from glTF's translation, rotation quaternion (x, y, z, w) and scale.
Mat4f composeTrs(Vec3f translation, Vec4f rotation, Vec3f scale);
Vec3f transformPoint(const Mat4f&, Vec3f);
Vec3f transformVector(const Mat4f&, Vec3f);
/// Normals transform by the inverse transpose of the upper 3×3.
Vec3f transformNormal(const Mat4f&, Vec3f);
float determinant3x3(const Mat4f&);
bool isFinite(const Mat4f&);

/// Axis-aligned box; empty() until a point is added.
struct Bounds3f {
    Vec3f min{INFINITY, INFINITY, INFINITY};
    Vec3f max{-INFINITY, -INFINITY, -INFINITY};

    bool empty() const { return !(min.x <= max.x); }
    void add(Vec3f p) {
        min = {std::fmin(min.x, p.x), std::fmin(min.y, p.y), std::fmin(min.z, p.z)};
        max = {std::fmax(max.x, p.x), std::fmax(max.y, p.y), std::fmax(max.z, p.z)};
    }
    Vec3f diagonal() const { return empty() ? Vec3f{} : max - min; }
};

struct Sphere {
    Vec3f center;
    float radius = 0;
};

}  // namespace vantage::engine
