// The appearance term (appearance.hpp): paint sampled from the scene's materials and textures,
// carried to the working mesh by closest surface point, and its rarity on the model.
//
// Texture lookups here are nearest-texel: the term compares colours of regions, and a
// renderer's filtering (render/) is a layer above the engine that the engine may not use.
#include "vantage/engine/roi/appearance.hpp"

#include "vantage/engine/core/sample_stream.hpp"
#include "vantage/engine/roi/surface_map.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>

namespace vantage::engine {
namespace {

float srgbToLinear(float c) { return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f); }

float wrap(float t, Wrap mode) {
    switch (mode) {
        case Wrap::ClampToEdge: return std::clamp(t, 0.f, 1.f);
        case Wrap::MirroredRepeat: {
            const float f = t - 2 * std::floor(t / 2);
            return f <= 1 ? f : 2 - f;
        }
        case Wrap::Repeat: return t - std::floor(t);
    }
    return t;
}

/// The texel of `ref` at `uv` (KHR_texture_transform applied), linear RGB; white without one.
Vec3f texel(const Scene& scene, const TextureRef& ref, Vec2f uv, bool srgb) {
    if (!ref.present() || size_t(ref.texture) >= scene.textures.size()) return {1, 1, 1};
    const Texture& tex = scene.textures[size_t(ref.texture)];
    if (tex.image < 0 || size_t(tex.image) >= scene.images.size()) return {1, 1, 1};
    const Image& img = scene.images[size_t(tex.image)];
    if (img.width <= 0 || img.height <= 0 || img.channels <= 0 ||
        img.pixels.size() < size_t(img.width) * size_t(img.height) * size_t(img.channels))
        return {1, 1, 1};
    const TextureTransform& t = ref.transform;
    const float c = std::cos(t.rotation), s = std::sin(t.rotation);
    const float su = uv.x * t.scale.x, sv = uv.y * t.scale.y;
    const float u = wrap(t.offset.x + c * su + s * sv, tex.sampler.wrapS);
    const float v = wrap(t.offset.y - s * su + c * sv, tex.sampler.wrapT);
    if (!std::isfinite(u) || !std::isfinite(v)) return {1, 1, 1};
    const size_t x = size_t(std::min(img.width - 1, std::max(0, int(u * float(img.width)))));
    const size_t y = size_t(std::min(img.height - 1, std::max(0, int(v * float(img.height)))));
    const uint8_t* p = img.pixels.data() + (y * size_t(img.width) + x) * size_t(img.channels);
    auto channel = [&](int k) {
        const float value = float(p[img.channels >= 3 ? k : 0]) / 255.f;
        return srgb ? srgbToLinear(value) : value;
    };
    return {channel(0), channel(1), channel(2)};
}

Vec3f mul(Vec3f a, Vec3f b) { return {a.x * b.x, a.y * b.y, a.z * b.z}; }

struct Corner {
    Vec3f position;
    Vec2f uv[2];
    Vec3f color{1, 1, 1};
};

/// What is painted at barycentric (b1, b2) of a triangle of `prim`, linear RGB.
Vec3f paintAt(const Scene& scene, const Primitive& prim, const std::array<uint32_t, 3>& tri, float b1, float b2) {
    const float b0 = 1 - b1 - b2;
    auto uvOf = [&](const std::vector<Vec2f>& uvs) {
        if (uvs.size() != prim.positions.size()) return Vec2f{};
        const Vec2f a = uvs[tri[0]], b = uvs[tri[1]], c = uvs[tri[2]];
        return Vec2f{a.x * b0 + b.x * b1 + c.x * b2, a.y * b0 + b.y * b1 + c.y * b2};
    };
    const Material& m = scene.materials[size_t(prim.material)];
    auto uvFor = [&](const TextureRef& ref) { return uvOf(ref.texCoord == 1 ? prim.texcoords1 : prim.texcoords0); };
    Vec3f base = mul({m.baseColorFactor.x, m.baseColorFactor.y, m.baseColorFactor.z},
                     texel(scene, m.baseColorTexture, uvFor(m.baseColorTexture), true));
    if (prim.colors.size() == prim.positions.size()) {
        const Vec4f a = prim.colors[tri[0]], b = prim.colors[tri[1]], c = prim.colors[tri[2]];
        base = mul(base, {a.x * b0 + b.x * b1 + c.x * b2, a.y * b0 + b.y * b1 + c.y * b2, a.z * b0 + b.z * b1 + c.z * b2});
    }
    const Vec3f emission = mul(m.emissiveFactor * m.emissiveStrength, m.emissiveTexture.present()
                                                                         ? texel(scene, m.emissiveTexture, uvFor(m.emissiveTexture), true)
                                                                         : Vec3f{1, 1, 1});
    return base + emission;
}

/// For each vertex, the first vertex whose feature has the same bits (itself when none before).
std::vector<uint32_t> firstWithSameFeature(const std::vector<std::array<float, 4>>& feature) {
    std::map<std::array<uint32_t, 4>, uint32_t> first;
    std::vector<uint32_t> out(feature.size());
    for (uint32_t i = 0; i < feature.size(); ++i) {
        std::array<uint32_t, 4> bits;
        std::memcpy(bits.data(), feature[i].data(), sizeof bits);
        out[i] = first.try_emplace(bits, i).first->second;
    }
    return out;
}

}  // namespace

Vec3f linearToOklab(Vec3f c) {
    // Björn Ottosson's OKLab (2020): LMS by a fixed matrix, a cube root, a second matrix.
    c = {std::max(c.x, 0.f), std::max(c.y, 0.f), std::max(c.z, 0.f)};
    const float l = std::cbrt(0.4122214708f * c.x + 0.5363325363f * c.y + 0.0514459929f * c.z);
    const float m = std::cbrt(0.2119034982f * c.x + 0.6806995451f * c.y + 0.1073969566f * c.z);
    const float s = std::cbrt(0.0883024619f * c.x + 0.2817188376f * c.y + 0.6299787005f * c.z);
    return {0.2104542553f * l + 0.7936177850f * m - 0.0040720468f * s,
            1.9779984951f * l - 2.4285922050f * m + 0.4505937099f * s,
            0.0259040371f * l + 0.7827717662f * m - 0.8086757660f * s};
}

PaintSamples samplePaint(const Scene& scene, const AppearanceOptions& o) {
    struct Piece {
        const Primitive* prim;
        const Instance* instance;
        uint32_t triangle;
    };
    std::vector<Piece> pieces;
    std::vector<double> cumulative;
    double total = 0;
    for (const auto& inst : scene.instances)
        for (const auto& prim : scene.meshes[size_t(inst.mesh)].primitives) {
            if (prim.material < 0 || size_t(prim.material) >= scene.materials.size()) continue;
            for (uint32_t t = 0; t < prim.triangles.size(); ++t) {
                const auto& tri = prim.triangles[t];
                const Vec3f a = transformPoint(inst.transform, prim.positions[tri[0]]);
                const Vec3f b = transformPoint(inst.transform, prim.positions[tri[1]]);
                const Vec3f c = transformPoint(inst.transform, prim.positions[tri[2]]);
                const double area = 0.5 * double(length(cross(b - a, c - a)));
                if (!(area > 0) || !std::isfinite(area)) continue;
                pieces.push_back({&prim, &inst, t});
                cumulative.push_back(total += area);
            }
        }
    PaintSamples out;
    if (pieces.empty() || o.samples < 1) return out;
    SampleStream rng{0xC0105EED};
    bool varies = false;
    for (int i = 0; i < o.samples; ++i) {
        const double target = (double(i) + rng.next()) / o.samples * total;  // stratified by area
        const size_t k = std::min(pieces.size() - 1, size_t(std::lower_bound(cumulative.begin(), cumulative.end(), target) -
                                                            cumulative.begin()));
        const Piece& piece = pieces[k];
        const auto& tri = piece.prim->triangles[piece.triangle];
        const float r1 = std::sqrt(rng.next()), r2 = rng.next();
        const float b1 = r1 * (1 - r2), b2 = r1 * r2;
        const Vec3f a = piece.prim->positions[tri[0]], b = piece.prim->positions[tri[1]], c = piece.prim->positions[tri[2]];
        out.positions.push_back(transformPoint(piece.instance->transform, a * (1 - b1 - b2) + b * b1 + c * b2));
        out.colors.push_back(linearToOklab(paintAt(scene, *piece.prim, tri, b1, b2)));
        varies = varies || length(out.colors.back() - out.colors.front()) > o.justNoticeable;
    }
    if (!varies) return {};
    return out;
}

std::vector<float> appearanceInterest(const TriangleMesh& mesh, const PaintSamples& paint, const AppearanceOptions& o) {
    const size_t n = mesh.positions.size();
    std::vector<float> out(n, 0.f);
    if (paint.empty() || n < 2 || mesh.triangles.empty()) return out;
    // Each vertex's paint: the samples around it, weighted by their barycentric share of it.
    SurfaceLocator locator(mesh);
    const std::vector<SurfacePoint> at = locator.locate(paint.positions);
    std::vector<double> weight(n, 0), sum(3 * n, 0), square(3 * n, 0);
    for (size_t s = 0; s < at.size(); ++s)
        for (int k = 0; k < 3; ++k) {
            const uint32_t v = mesh.triangles[at[s].triangle][size_t(k)];
            const double w = at[s].weight[size_t(k)];
            const Vec3f c = paint.colors[s];
            weight[v] += w;
            for (int d = 0; d < 3; ++d) {
                const double x = d == 0 ? c.x : d == 1 ? c.y : c.z;
                sum[3 * v + size_t(d)] += w * x, square[3 * v + size_t(d)] += w * x * x;
            }
        }
    // (L, a, b, spread): a label's letters and a plain patch of its colour differ by the spread.
    std::vector<std::array<float, 4>> feature(n);
    std::array<double, 3> mean{0, 0, 0};
    double all = 0;
    for (size_t v = 0; v < n; ++v)
        for (int d = 0; d < 3; ++d) mean[size_t(d)] += sum[3 * v + size_t(d)], all += d == 0 ? weight[v] : 0;
    for (double& m : mean) m = all > 0 ? m / all : 0;
    for (size_t v = 0; v < n; ++v) {
        double variance = 0;
        for (int d = 0; d < 3; ++d) {
            const double m = weight[v] > 0 ? sum[3 * v + size_t(d)] / weight[v] : mean[size_t(d)];
            feature[v][size_t(d)] = float(m);
            if (weight[v] > 0) variance += std::max(0.0, square[3 * v + size_t(d)] / weight[v] - m * m);
        }
        feature[v][3] = float(std::sqrt(variance));
    }
    // Rarity: the share of the surface (by its samples) whose paint is unlike this vertex's,
    // under a Gaussian of width `scale`; then relative to the most common paint, so that a
    // model of two colours half and half has no rare paint, and a label on it has.
    double totalWeight = 0;
    for (double w : weight) totalWeight += w;
    if (!(totalWeight > 0)) return out;
    const float inv = 1 / (o.scale * o.scale);
    // A vertex's rarity depends on it only through its feature: vertices with the same feature
    // (bit for bit) share one sum, computed once (a texture's flat areas: 466 features for
    // Duck's 2,108 vertices), and get the same bits they would get alone.
    const std::vector<uint32_t> representative = firstWithSameFeature(feature);
    std::vector<double> rarity(n);
    tbb::parallel_for(size_t(0), n, [&](size_t i) {
        if (representative[i] != i) return;
        double alike = 0;
        for (size_t j = 0; j < n; ++j) {
            if (!(weight[j] > 0)) continue;
            float d2 = 0;
            for (int c = 0; c < 4; ++c) d2 += (feature[i][size_t(c)] - feature[j][size_t(c)]) * (feature[i][size_t(c)] - feature[j][size_t(c)]);
            if (d2 * inv < 9) alike += weight[j] * std::exp(-double(d2 * inv));
        }
        rarity[i] = 1 - alike / totalWeight;
    });
    for (size_t i = 0; i < n; ++i) rarity[i] = rarity[representative[i]];
    const double common = *std::min_element(rarity.begin(), rarity.end());
    if (!(common < 1)) return out;
    for (size_t v = 0; v < n; ++v) out[v] = float(std::clamp((rarity[v] - common) / (1 - common), 0.0, 1.0));
    return out;
}

}  // namespace vantage::engine
