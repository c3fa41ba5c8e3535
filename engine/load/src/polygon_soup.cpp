// A polygon soup into a one-mesh Scene: index checks, n-gon triangulation, unused vertices.
#include "polygon_soup.hpp"

#include "text_scan.hpp"

#include "vantage/engine/mesh/polygon.hpp"

#include <cmath>

namespace vantage::engine {

float srgb8ToLinear(float c) {
    c = std::isfinite(c) ? std::fmin(std::fmax(c, 0.f), 1.f) : 0.f;
    return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

Material plainMaterial(bool vertexColors) {
    Material m;
    m.name = "default";
    m.metallicFactor = 0;
    m.roughnessFactor = 0.6f;
    float grey = vertexColors ? 1.f : 0.8f;
    m.baseColorFactor = {grey, grey, grey, 1};
    m.doubleSided = true;  // none of these formats says which side is out reliably
    return m;
}

namespace {

/// Vertices no face uses are left out; returns the new index of each old one (UINT32_MAX = dropped).
std::vector<uint32_t> compactUsed(PolygonSoup& soup, size_t& dropped) {
    const size_t n = soup.positions.size();
    std::vector<uint32_t> remap(n, UINT32_MAX);
    for (uint32_t c : soup.corners) remap[c] = 0;
    uint32_t next = 0;
    for (size_t v = 0; v < n; ++v)
        if (remap[v] == 0) {
            remap[v] = next;
            soup.positions[next] = soup.positions[v];
            if (!soup.normals.empty()) soup.normals[next] = soup.normals[v];
            if (!soup.colors.empty()) soup.colors[next] = soup.colors[v];
            ++next;
        }
    dropped = n - next;
    soup.positions.resize(next);
    if (!soup.normals.empty()) soup.normals.resize(next);
    if (!soup.colors.empty()) soup.colors.resize(next);
    for (uint32_t& c : soup.corners) c = remap[c];
    return remap;
}

bool sameColor(Vec4f a, Vec4f b) { return a.x == b.x && a.y == b.y && a.z == b.z && a.w == b.w; }

/// Face colours as vertex colours when every vertex's faces agree on its colour; false otherwise.
bool faceColorsAsVertexColors(PolygonSoup& soup) {
    std::vector<Vec4f> colors(soup.positions.size());
    std::vector<char> set(soup.positions.size(), 0);
    uint32_t start = 0;
    for (size_t f = 0; f < soup.faceEnd.size(); ++f) {
        for (uint32_t k = start; k < soup.faceEnd[f]; ++k) {
            uint32_t v = soup.corners[k];
            if (set[v] && !sameColor(colors[v], soup.faceColors[f])) return false;
            colors[v] = soup.faceColors[f];
            set[v] = 1;
        }
        start = soup.faceEnd[f];
    }
    soup.colors = std::move(colors);
    soup.faceColors.clear();
    return true;
}

/// Each face gets its own vertices carrying the face's colour.
void unshareForFaceColors(PolygonSoup& soup) {
    PolygonSoup out;
    out.positions.reserve(soup.corners.size());
    out.colors.reserve(soup.corners.size());
    if (!soup.normals.empty()) out.normals.reserve(soup.corners.size());
    uint32_t start = 0;
    for (size_t f = 0; f < soup.faceEnd.size(); ++f) {
        for (uint32_t k = start; k < soup.faceEnd[f]; ++k) {
            uint32_t v = soup.corners[k];
            out.positions.push_back(soup.positions[v]);
            if (!soup.normals.empty()) out.normals.push_back(soup.normals[v]);
            out.colors.push_back(soup.faceColors[f]);
            out.corners.push_back(uint32_t(out.positions.size() - 1));
        }
        out.faceEnd.push_back(soup.faceEnd[f]);
        start = soup.faceEnd[f];
    }
    soup = std::move(out);
}

/// `scene` holding `prim` alone: material 0 plain (vertex colours when it has them), one mesh,
/// placed once.
Scene withOnlyPrimitive(Scene scene, Primitive prim) {
    prim.material = 0;
    scene.materials.push_back(plainMaterial(!prim.colors.empty()));
    Mesh mesh;
    mesh.primitives.push_back(std::move(prim));
    scene.meshes.push_back(std::move(mesh));
    scene.instances.push_back({0, Mat4f::identity(), false});
    return scene;
}

}  // namespace

Scene pointCloudScene(PolygonSoup&& soup, ModelFormat format, const std::string& what) {
    Scene scene;
    scene.format = format;
    if (soup.positions.empty()) return scene;  // nothing at all: prepare says so
    Primitive prim;
    prim.points = true;
    prim.positions = std::move(soup.positions);
    prim.colors = std::move(soup.colors);
    return withOnlyPrimitive(std::move(scene), std::move(prim));
}

Scene sceneFromSoup(PolygonSoup&& soup, ModelFormat format, const std::string& what, const LoadLimits& limits) {
    SceneCounter counter(limits);
    counter.addVertices(soup.positions.size(), what);
    Scene scene;
    scene.format = format;
    const size_t nVertices = soup.positions.size();
    for (size_t v = 0; v < nVertices; ++v)
        if (!isFinite(soup.positions[v]))
            throw Error(ErrorCode::InvalidInput, what + ": vertex " + std::to_string(v) + " is not finite");

    // Triangle count and index checks first, so that nothing below can go out of range.
    size_t nTriangles = 0;
    uint32_t start = 0;
    for (size_t f = 0; f < soup.faceEnd.size(); ++f) {
        const uint32_t end = soup.faceEnd[f];
        if (end < start + 3)
            throw Error(ErrorCode::InvalidInput, what + ": face " + std::to_string(f) + " has " +
                                                     std::to_string(end - start) + " corners (at least 3 needed)");
        for (uint32_t k = start; k < end; ++k)
            if (soup.corners[k] >= nVertices)
                throw Error(ErrorCode::InvalidInput, what + ": face " + std::to_string(f) + " names vertex " +
                                                         std::to_string(soup.corners[k]) + " of " + std::to_string(nVertices));
        nTriangles += end - start - 2;
        start = end;
    }
    counter.addStoredTriangles(nTriangles, what);
    counter.addWorldTriangles(nTriangles, what);

    if (soup.faceEnd.empty()) return pointCloudScene(std::move(soup), format, what);
    size_t dropped = 0;
    compactUsed(soup, dropped);
    if (dropped > 0) scene.warnings.push_back(what + ": " + std::to_string(dropped) + " vertices that no face uses were dropped");
    if (!soup.faceColors.empty() && !faceColorsAsVertexColors(soup)) unshareForFaceColors(soup);

    Primitive prim;
    prim.triangles.reserve(nTriangles);
    std::vector<Vec3f> polygon;
    start = 0;
    for (const uint32_t end : soup.faceEnd) {
        const uint32_t* c = soup.corners.data() + start;
        if (end - start == 3) {
            if (c[0] != c[1] && c[1] != c[2] && c[0] != c[2]) prim.triangles.push_back({c[0], c[1], c[2]});
        } else {
            polygon.clear();
            for (uint32_t k = start; k < end; ++k) polygon.push_back(soup.positions[soup.corners[k]]);
            for (const auto& t : triangulatePolygon(polygon)) {
                uint32_t a = c[t[0]], b = c[t[1]], d = c[t[2]];
                if (a != b && b != d && a != d) prim.triangles.push_back({a, b, d});
            }
        }
        start = end;
    }
    prim.positions = std::move(soup.positions);
    prim.colors = std::move(soup.colors);
    bool normalsUsable = !soup.normals.empty();
    for (const Vec3f& n : soup.normals) normalsUsable &= isFinite(n) && length(n) > 0;
    if (normalsUsable) {
        prim.normals = std::move(soup.normals);
        for (Vec3f& n : prim.normals) n = normalizedOr(n, {0, 1, 0});
    } else if (!soup.normals.empty()) {
        scene.warnings.push_back(what + ": some vertex normals are zero or not finite; all were recomputed");
    }
    return withOnlyPrimitive(std::move(scene), std::move(prim));
}

}  // namespace vantage::engine
