#include "mesh_builders.hpp"

#include <algorithm>
#include <cmath>
#include <map>

namespace vantage::test {

using engine::TriangleMesh;
using engine::Vec3f;

void subdivideMidpoints(TriangleMesh& m, int rounds, bool onUnitSphere) {
    for (int l = 0; l < rounds; ++l) {
        std::map<std::pair<uint32_t, uint32_t>, uint32_t> mid;
        auto midpoint = [&](uint32_t a, uint32_t b) {
            auto key = std::make_pair(std::min(a, b), std::max(a, b));
            auto it = mid.find(key);
            if (it != mid.end()) return it->second;
            Vec3f p = (m.positions[a] + m.positions[b]) * 0.5f;
            m.positions.push_back(onUnitSphere ? engine::normalizedOr(p, {}) : p);
            return mid[key] = uint32_t(m.positions.size() - 1);
        };
        std::vector<std::array<uint32_t, 3>> next;
        for (auto [a, b, c] : m.triangles) {
            uint32_t ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
            next.insert(next.end(), {{a, ab, ca}, {b, bc, ab}, {c, ca, bc}, {ab, bc, ca}});
        }
        m.triangles = std::move(next);
    }
}

TriangleMesh icosphere(int levels) {
    const float t = (1 + std::sqrt(5.f)) / 2;
    TriangleMesh m;
    m.positions = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                   {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
    m.triangles = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                   {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
                   {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
    for (auto& p : m.positions) p = engine::normalizedOr(p, {});
    subdivideMidpoints(m, levels, /*onUnitSphere=*/true);
    return m;
}

TriangleMesh displacedSphere(int levels, const std::function<float(Vec3f)>& radius) {
    TriangleMesh m = icosphere(levels);
    for (auto& p : m.positions) p = p * radius(p);
    return m;
}

TriangleMesh grid(int n) {
    TriangleMesh m;
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) m.positions.push_back({float(x), float(y), 0});
    for (int y = 0; y + 1 < n; ++y)
        for (int x = 0; x + 1 < n; ++x) {
            uint32_t a = uint32_t(y * n + x), b = a + 1, c = a + uint32_t(n), d = c + 1;
            m.triangles.push_back({a, b, d});
            m.triangles.push_back({a, d, c});
        }
    return m;
}

TriangleMesh cube(int n) {
    TriangleMesh m;
    std::map<std::array<int, 3>, uint32_t> index;
    auto vertex = [&](std::array<int, 3> g) {
        auto it = index.find(g);
        if (it != index.end()) return it->second;
        m.positions.push_back({float(g[0]) / float(n) - 0.5f, float(g[1]) / float(n) - 0.5f, float(g[2]) / float(n) - 0.5f});
        return index[g] = uint32_t(m.positions.size() - 1);
    };
    for (int axis = 0; axis < 3; ++axis)
        for (int side = 0; side <= 1; ++side)
            for (int i = 0; i < n; ++i)
                for (int j = 0; j < n; ++j) {
                    auto at = [&](int u, int v) {
                        std::array<int, 3> g{};
                        g[size_t(axis)] = side * n;
                        g[size_t((axis + 1) % 3)] = u;
                        g[size_t((axis + 2) % 3)] = v;
                        return vertex(g);
                    };
                    uint32_t a = at(i, j), b = at(i + 1, j), c = at(i + 1, j + 1), d = at(i, j + 1);
                    if (side) m.triangles.push_back({a, b, c}), m.triangles.push_back({a, c, d});
                    else m.triangles.push_back({a, c, b}), m.triangles.push_back({a, d, c});
                }
    return m;
}

double pearson(const std::vector<float>& a, const std::vector<float>& b) {
    double ma = 0, mb = 0;
    for (size_t i = 0; i < a.size(); ++i) ma += a[i], mb += b[i];
    ma /= double(a.size()), mb /= double(b.size());
    double sab = 0, saa = 0, sbb = 0;
    for (size_t i = 0; i < a.size(); ++i) {
        sab += (a[i] - ma) * (b[i] - mb);
        saa += (a[i] - ma) * (a[i] - ma);
        sbb += (b[i] - mb) * (b[i] - mb);
    }
    return sab / std::sqrt(saa * sbb);
}

float angleTo(engine::Vec3f axis, engine::Vec3f p) {
    using namespace engine;
    return std::acos(std::clamp(dot(normalizedOr(axis, {}), normalizedOr(p, {})), -1.f, 1.f));
}

float bump(engine::Vec3f p, engine::Vec3f axis, float height, float width) {
    float a = angleTo(axis, p);
    return height * std::exp(-a * a / (2 * width * width));
}

}  // namespace vantage::test
