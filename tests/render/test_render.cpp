// The path tracer: known answers (furnace, emission, alpha mask, texture), tone mapping values,
// determinism across thread counts, golden images and framing of every shared model.
#include "mesh_builders.hpp"

#include "vantage/engine/core/error.hpp"
#include "vantage/engine/core/sample_stream.hpp"
#include "vantage/engine/load/load.hpp"
#include "vantage/engine/mesh/embree_scene.hpp"
#include "vantage/render/render.hpp"

#include "bsdf.hpp"
#include "denoise.hpp"
#include "render_math.hpp"
#include "render_scene.hpp"

#include "vantage/engine/image/image_codec.hpp"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <fstream>
#include <optional>

using namespace vantage;
using engine::Vec3f;
using engine::Vec4f;
namespace fs = std::filesystem;

namespace {

fs::path sharedModels() {
    if (const char* env = std::getenv("VANTAGE_SHARED_MODELS")) return env;
    return fs::path(VANTAGE_SOURCE_DIR) / ".." / "shared" / "models";
}

/// A scene of one mesh with one material, placed once.
engine::Scene sceneOf(const engine::TriangleMesh& m, const engine::Material& material, bool smoothNormals = true) {
    engine::Scene s;
    engine::Primitive p;
    p.positions = m.positions;
    p.triangles = m.triangles;
    if (smoothNormals) p.normals = engine::areaWeightedNormals(m);
    p.material = 0;
    s.materials.push_back(material);
    s.meshes.push_back({"mesh", {p}});
    engine::Instance inst;
    inst.mesh = 0;
    s.instances.push_back(inst);
    return s;
}

/// A unit quad in the XY plane facing +Z, UVs (0,0) top-left to (1,1) bottom-right.
engine::Primitive quad() {
    engine::Primitive p;
    p.positions = {{-1, 1, 0}, {1, 1, 0}, {1, -1, 0}, {-1, -1, 0}};
    p.texcoords0 = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    p.normals.assign(4, {0, 0, 1});
    p.triangles = {{0, 3, 2}, {0, 2, 1}};
    p.material = 0;
    return p;
}

engine::Scene quadScene(const engine::Material& material) {
    engine::Scene s;
    s.materials.push_back(material);
    s.meshes.push_back({"quad", {quad()}});
    engine::Instance inst;
    inst.mesh = 0;
    s.instances.push_back(inst);
    return s;
}

/// `img` as the scene's next texture, nearest-filtered and clamped to its edges.
void addNearestTexture(engine::Scene& s, engine::Image img) {
    s.images.push_back(std::move(img));
    engine::Texture t;
    t.image = int(s.images.size() - 1);
    t.sampler.magFilter = engine::Filter::Nearest;
    t.sampler.wrapS = t.sampler.wrapT = engine::Wrap::ClampToEdge;
    s.textures.push_back(t);
}

/// Texture 0 of the scene: a 4 × 4 RGBA image whose left half (u < 0.5) is `left` and right
/// half `right`, nearest-filtered and clamped, so texels map to the quad's halves exactly.
void addHalvesTexture(engine::Scene& s, std::array<uint8_t, 4> left, std::array<uint8_t, 4> right) {
    engine::Image img;
    img.width = 4, img.height = 4, img.channels = 4;
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 4; ++x) {
            const auto& c = x < 2 ? left : right;
            img.pixels.insert(img.pixels.end(), c.begin(), c.end());
        }
    addNearestTexture(s, std::move(img));
}

/// A quad lit only by its own emission, image `img` as its emissive texture (texture 0),
/// and options for it under a black sky.
engine::Scene emissiveTextureQuad(engine::Image img, Vec4f baseColor, engine::Filter magFilter) {
    engine::Scene s = quadScene({});
    s.images.push_back(std::move(img));
    engine::Texture t;
    t.image = 0;
    t.sampler.magFilter = magFilter;
    s.textures.push_back(t);
    s.materials[0].baseColorFactor = baseColor;
    s.materials[0].emissiveFactor = {1, 1, 1};
    s.materials[0].emissiveTexture.texture = 0;
    return s;
}

render::RenderOptions underABlackSky(int size, int samplesPerPixel) {
    render::RenderOptions o;
    o.width = o.height = size;
    o.samplesPerPixel = samplesPerPixel;
    o.lighting = render::Lighting::Uniform;
    o.uniformRadiance = {0, 0, 0};
    return o;
}

struct Stats {
    double mean = 0, maxDeviation = 0;
    size_t pixels = 0;
};

/// Mean of channel c over pixels whose alpha is 1 (fully covered), and the largest deviation.
Stats coveredStats(const render::FloatImage& img, int c, float expected) {
    Stats s;
    for (size_t i = 0; i < size_t(img.width) * size_t(img.height); ++i) {
        if (img.rgba[4 * i + 3] < 1) continue;
        float v = img.rgba[4 * i + size_t(c)];
        s.mean += v, ++s.pixels;
        s.maxDeviation = std::max(s.maxDeviation, double(std::fabs(v - expected)));
    }
    if (s.pixels) s.mean /= double(s.pixels);
    return s;
}

render::RenderResult renderFrom(const engine::Scene& scene, Vec3f dir, const render::RenderOptions& o) {
    render::Renderer r(scene);
    return r.render(r.frame(dir, o), o);
}

/// The 8-bit values as floats in [0, 1] (not linearised), missing channels 1, colour
/// premultiplied by alpha: a pixel's colour counts as much as it covers (and the goldens, which
/// OpenImageIO wrote dividing by alpha once more, compare as they always did: OpenImageIO's
/// reader premultiplied).
render::FloatImage decodePng(const std::vector<uint8_t>& bytes) {
    render::FloatImage img;
    std::string problem;
    auto decoded = engine::decodeImage(bytes, problem);
    if (!decoded) return img;
    const size_t n = size_t(decoded->width) * size_t(decoded->height), channels = size_t(decoded->channels);
    img.width = decoded->width, img.height = decoded->height;
    img.rgba.assign(n * 4, 1.f);
    for (size_t i = 0; i < n; ++i)
        for (size_t c = 0; c < std::min<size_t>(4, channels); ++c) img.rgba[4 * i + c] = decoded->pixels[i * channels + c] / 255.f;
    for (size_t i = 0; i < n; ++i)
        for (size_t c = 0; c < 3; ++c) img.rgba[4 * i + c] *= img.rgba[4 * i + 3];
    return img;
}

}  // namespace

// White furnace: a closed convex polyhedron (an icosphere with flat facets: no shading normal
// differs from its facet's) under a constant environment L. Every direction a facet reflects
// into leaves the object (convex), so a pixel's radiance is L × R(ω_o), R the BSDF's directional
// albedo, after one bounce: a path of two segments (camera ray + the bounce that escapes, with
// the shadow ray at the hit) is already exact and longer ones add nothing. For a white base colour every
// glTF material here must have R = 1 (energy conserved, none created): the diffuse base takes
// what the specular lobe leaves, Kulla-Conty returns what single scattering loses. Raw linear
// radiance: RenderResult::image is linear before encodeImage applies a tone curve, and the
// denoiser is off. 1024 Sobol samples per pixel; the 1 % bound is on every fully covered pixel.
struct FurnaceCase {
    const char* name;
    float metallic, roughness;
    int samplesPerPixel;  // to bring each pixel's noise (σ) under 0.25 %
};
// Rough metal's estimates vary most (σ ≈ 1.3 % per pixel at 1,024 samples against 0.3 % for
// diffuse): f·cos ∝ 1 / cos θo at grazing views with α = 1, whichever strategy samples it.
const FurnaceCase kFurnaceCases[] = {{"white diffuse", 0, 1, 4096},         {"white dielectric 0.05", 0, 0.05f, 4096},
                                     {"white dielectric 1", 0, 1, 4096},    {"white metal 0.05", 1, 0.05f, 1024},
                                     {"white metal 0.3", 1, 0.3f, 4096},     {"white metal 1", 1, 1, 32768}};

render::RenderOptions furnaceOptions(float environment, int samplesPerPixel) {
    render::RenderOptions o;
    o.width = o.height = 12;
    o.samplesPerPixel = samplesPerPixel;
    o.maxPathLength = 64;
    o.denoise = false;
    o.lighting = render::Lighting::Uniform;
    o.uniformRadiance = {environment, environment, environment};
    return o;
}

/// Fully covered pixels' channel values of a furnace render, with the largest |v / expected − 1|.
struct FurnaceStats {
    size_t pixels = 0;
    double worst = 0;
};
FurnaceStats furnaceStats(const render::FloatImage& img, const std::function<double(size_t pixel, int c)>& expected) {
    FurnaceStats s;
    for (size_t i = 0; i < size_t(img.width) * size_t(img.height); ++i) {
        if (img.rgba[4 * i + 3] < 1) continue;
        ++s.pixels;
        for (int c = 0; c < 3; ++c) s.worst = std::max(s.worst, std::fabs(double(img.rgba[4 * i + size_t(c)]) / expected(i, c) - 1));
    }
    return s;
}

TEST(RenderFurnace, WhiteMaterialsReflectExactlyTheConstantEnvironmentAtEveryPixel) {
#ifdef __SANITIZE_ADDRESS__
    GTEST_SKIP() << "the furnace's figures are the Release build's: millions of paths take minutes under ASan, "
                    "and the other render tests run the same BSDF code there";
#endif
    const engine::TriangleMesh sphere = test::icosphere(3);
    const float environment = 0.5f;
    for (const FurnaceCase& fc : kFurnaceCases) {
        const render::RenderOptions o = furnaceOptions(environment, fc.samplesPerPixel);
        SCOPED_TRACE(fc.name);
        engine::Material m;
        m.baseColorFactor = {1, 1, 1, 1};
        m.metallicFactor = fc.metallic, m.roughnessFactor = fc.roughness;
        const render::RenderResult r = renderFrom(sceneOf(sphere, m, false), {0.3f, 0.4f, 1}, o);
        const FurnaceStats s = furnaceStats(r.image, [&](size_t, int) { return double(environment); });
        ASSERT_GT(s.pixels, 60u);
        EXPECT_LT(s.worst, 0.01) << fc.name;
    }
}

// Grey diffuse furnace on the same convex polyhedron: R is again all there is, and for a glTF
// dielectric of base colour a it is R(ω_o) = S(ω_o) + a (1 − S(ω_o)), S the specular lobe's
// albedo (F0 = 0.04, its Fresnel share reflected whatever the base), the base taking what S leaves.
// A Lambert surface (S = 0) gives a L; on a non-convex object the bounces between its parts
// would add a geometric series (a + a² + …), which convexity rules out. S is measured, not
// assumed: the black base (a = 0) renders L S, at the same samples, so L_a = L_0 + a (L − L_0)
// per pixel. Each side of that relation is a separate render; the diffuse normalisation, the
// lobe selection and their MIS weights all enter it.
TEST(RenderFurnace, AGreyDiffuseSphereReflectsItsAlbedosShareOfTheEnvironment) {
#ifdef __SANITIZE_ADDRESS__
    GTEST_SKIP() << "the furnace's figures are the Release build's: millions of paths take minutes under ASan, "
                    "and the other render tests run the same BSDF code there";
#endif
    const engine::TriangleMesh sphere = test::icosphere(3);
    const float environment = 0.5f, a = 0.5f;
    const render::RenderOptions o = furnaceOptions(environment, 4096);
    auto renderBase = [&](float base) {
        engine::Material m;
        m.baseColorFactor = {base, base, base, 1};
        m.metallicFactor = 0, m.roughnessFactor = 1;
        return renderFrom(sceneOf(sphere, m, false), {0.3f, 0.4f, 1}, o).image;
    };
    const render::FloatImage black = renderBase(0), grey = renderBase(a);
    const FurnaceStats s = furnaceStats(grey, [&](size_t i, int c) {
        const double specular = black.rgba[4 * i + size_t(c)];
        return specular + a * (environment - specular);
    });
    ASSERT_GT(s.pixels, 60u);
    EXPECT_LT(s.worst, 0.01);
    // and S is the small share it should be at roughness 1: F0 = 0.04 times what masking and
    // shadowing let through (0.31 head-on), plus Fresnel's rise towards grazing views.
    const Stats specular = coveredStats(black, 1, 0);
    EXPECT_GT(specular.mean, 0.01 * environment);
    EXPECT_LT(specular.mean, 0.05 * environment);
}

TEST(RenderBsdf, SamplesAgreeWithEvalAndPdfAverageTheAlbedoAndWeighNearIt) {
    // White and black dielectrics and white metal over roughness, 32 outgoing angles × 2048
    // samples each. A sample's weight must be eval / pdf of its direction; the weights average
    // the directional albedo (for white, 1 within the energy compensation's error, never above);
    // white metal's weights stay near that albedo (sampling its multiple scattering by visible
    // normals gave weights up to 4.1 at roughness 1, fireflies in a cluster of white metal cubes;
    // sampling it by cosine, 100 at roughness 0.1 and grazing angles); and a
    // smooth material spends next to no samples on a lobe it hardly has (a fixed 5 % share for
    // the cosine lobe came back with almost no weight: speckle on chrome).
    const render::EnergyTables& tables = render::EnergyTables::shared();
    struct Case {
        float metallic;
        Vec3f base;
    };
    for (const Case& kind : {Case{0, {1, 1, 1}}, Case{0, {0, 0, 0}}, Case{1, {1, 1, 1}}})
        for (float roughness : {0.05f, 0.1f, 0.3f, 0.6f, 1.f}) {
            render::Material m;
            m.metallic = kind.metallic, m.roughness = roughness, m.baseColor = kind.base;
            const render::MaterialTerms terms(m, tables);
            double sum = 0, albedo = 0;
            float heaviest = 0;
            int samples = 0, mismatched = 0, light = 0;
            for (int k = 0; k < 32; ++k) {
                const float c = (float(k) + 0.5f) / 32;
                const render::Bsdf bsdf(terms, render::Frame({0, 0, 1}), {std::sqrt(1 - c * c), 0, c}, tables);
                albedo += render::luminance(bsdf.albedo()) / 32;
                for (int i = 0; i < 2048; ++i, ++samples) {
                    render::Sampler sampler{uint32_t(k), uint32_t(i)};
                    const engine::Vec2f u = sampler.next2();
                    const render::Bsdf::Sample s = bsdf.sample(u, sampler.next1());
                    if (!s.valid) continue;
                    sum += render::luminance(s.weight);
                    heaviest = std::max(heaviest, render::maxComponent(s.weight));
                    if (render::luminance(s.weight) < 0.2f * render::luminance(bsdf.albedo())) ++light;
                    float pdf = 0;
                    const Vec3f expected = bsdf.evalWithPdf(s.wi, pdf) * (1 / pdf);
                    const float scale = render::maxComponent(expected);
                    if (std::fabs(pdf - s.pdf) > 1e-4f * pdf || std::fabs(bsdf.pdf(s.wi) - pdf) > 1e-4f * pdf ||
                        render::maxComponent(expected - s.weight) > 1e-4f * scale || render::maxComponent(s.weight - expected) > 1e-4f * scale)
                        ++mismatched;
                }
            }
            SCOPED_TRACE(testing::Message() << "metallic " << kind.metallic << ", base " << kind.base.x << ", roughness " << roughness);
            EXPECT_EQ(mismatched, 0);
            const double mean = sum / samples;
            if (kind.base.x == 1) {
                EXPECT_GT(mean, 0.97);
            }
            EXPECT_LT(mean, 1.01);
            EXPECT_NEAR(mean, albedo, 0.03);  // the albedo the denoiser is given
            if (kind.metallic == 1) {
                EXPECT_LT(heaviest, 2.5f);
            }
            if (roughness <= 0.1f && (kind.metallic == 1 || kind.base.x == 0)) {
                EXPECT_LT(double(light) / samples, 0.01);
            }
        }
}

TEST(RenderMaterials, ARedEmissiveQuadRendersRed) {
    engine::Material m;
    m.baseColorFactor = {0, 0, 0, 1};
    m.metallicFactor = 0;
    m.emissiveFactor = {1, 0, 0};
    render::RenderOptions o;
    o.width = o.height = 32;
    o.samplesPerPixel = 8;
    o.lighting = render::Lighting::Uniform;
    o.uniformRadiance = {0, 0, 0};
    render::RenderResult r = renderFrom(quadScene(m), {0, 0, 1}, o);
    EXPECT_NEAR(coveredStats(r.image, 0, 1).mean, 1.0, 1e-3);
    EXPECT_NEAR(coveredStats(r.image, 1, 0).mean, 0.0, 1e-3);
    EXPECT_NEAR(coveredStats(r.image, 2, 0).mean, 0.0, 1e-3);
    auto png = decodePng(render::encodeImage(r.image, render::ImageFormat::Png));
    ASSERT_EQ(png.width, 32);
    const size_t centre = size_t(16 * 32 + 16);
    // PBR Neutral desaturates a peak of 1 slightly towards white: still plainly red.
    EXPECT_GT(png.rgba[4 * centre], 0.9f);
    EXPECT_LT(png.rgba[4 * centre + 1], 0.2f);
    EXPECT_LT(png.rgba[4 * centre + 2], 0.2f);
}

TEST(RenderDenoiser, LeavesWhatTheCameraSeesEmittedAsItIs) {
    // An emissive 11 × 11 checkerboard of red and green texels, under a black sky, seen at 40²
    // pixels (3.3 per texel): texel edges cross pixels, so their jittered samples vary. The light is all
    // emission the camera sees, which has no transport noise: the denoiser must return it as
    // rendered, not blur it across the checker's edges.
    engine::Image img;
    img.width = img.height = 11, img.channels = 3;
    for (int y = 0; y < 11; ++y)
        for (int x = 0; x < 11; ++x) img.pixels.insert(img.pixels.end(), {uint8_t((x + y) % 2 ? 255 : 0), uint8_t((x + y) % 2 ? 0 : 255), 0});
    const engine::Scene s = emissiveTextureQuad(std::move(img), {0.8f, 0.8f, 0.8f, 1}, engine::Filter::Nearest);
    render::RenderOptions o = underABlackSky(40, 16);
    o.denoise = false;
    const render::RenderResult raw = renderFrom(s, {0, 0, 1}, o);
    o.denoise = true;
    const render::RenderResult denoised = renderFrom(s, {0, 0, 1}, o);
    ASSERT_EQ(raw.image.rgba.size(), denoised.image.rgba.size());
    float worst = 0;
    int edges = 0;
    for (size_t i = 0; i < raw.image.rgba.size(); i += 4) {
        const float r = raw.image.rgba[i], g = raw.image.rgba[i + 1];
        if (raw.image.rgba[i + 3] == 1 && r > 0.05f && g > 0.05f) ++edges;  // red and green mixed
        for (size_t c = 0; c < 4; ++c) worst = std::max(worst, std::fabs(raw.image.rgba[i + c] - denoised.image.rgba[i + c]));
    }
    EXPECT_GT(edges, 100) << "the checker's edges should cross many pixels";
    EXPECT_LT(worst, 1e-6f);
}

TEST(RenderMaterials, AnAlphaMaskedQuadIsTransparentWhereTheMaskSays) {
    engine::Scene s = quadScene({});
    addHalvesTexture(s, {200, 200, 200, 0}, {200, 200, 200, 255});
    s.materials[0].baseColorTexture.texture = 0;
    s.materials[0].alphaMode = engine::AlphaMode::Mask;
    // The framing sees the whole quad (its geometry), so columns map to u linearly.
    render::RenderOptions o;
    o.width = o.height = 40;
    o.samplesPerPixel = 4;
    o.margin = 0;
    render::RenderResult r = renderFrom(s, {0, 0, 1}, o);
    for (int y = 4; y < 36; ++y) {
        EXPECT_EQ(r.image.rgba[4 * size_t(y * 40 + 8) + 3], 0.f) << y;   // u ≈ 0.2: masked out
        EXPECT_EQ(r.image.rgba[4 * size_t(y * 40 + 31) + 3], 1.f) << y;  // u ≈ 0.8: opaque
    }
}

TEST(RenderMaterials, BoxTexturedShowsItsTextureWhereExpected) {
    const fs::path path = sharedModels() / "gltf-sample-assets/BoxTextured/glTF-Binary/BoxTextured.glb";
    if (!fs::exists(path)) GTEST_SKIP() << "../shared/models is absent: BoxTextured skipped";
    std::ifstream in(path, std::ios::binary);
    engine::MemoryFileSet files;
    files.add("BoxTextured.glb", std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), {}));
    engine::Scene scene = engine::loadScene(files, "BoxTextured.glb");
    ASSERT_EQ(scene.images.size(), 1u);
    const engine::Image& tex = scene.images[0];
    // A white sky on a diffuse surface shows its albedo: the texture itself (plus the small,
    // uniform specular share), on the face looking at +Z, framed edge to edge.
    render::RenderOptions o;
    o.width = o.height = 32;
    o.samplesPerPixel = 16;
    o.margin = 0;
    o.lighting = render::Lighting::Uniform;
    render::RenderResult r = renderFrom(scene, {0, 0, 1}, o);
    std::vector<float> rendered, expected;
    for (int y = 2; y < 30; ++y)
        for (int x = 2; x < 30; ++x) {
            size_t i = size_t(y * 32 + x);
            rendered.push_back(0.2126f * r.image.rgba[4 * i] + 0.7152f * r.image.rgba[4 * i + 1] + 0.0722f * r.image.rgba[4 * i + 2]);
            // The +Z face (the mesh's −Y face turned by the node) runs u from 3 at x = +0.5 to
            // 4 at x = −0.5 and v from 0 at the top: the logo mirrored left to right.
            int tx = int((1 - (float(x) + 0.5f) / 32) * float(tex.width)), ty = int((float(y) + 0.5f) / 32 * float(tex.height));
            const uint8_t* p = &tex.pixels[(size_t(ty) * size_t(tex.width) + size_t(tx)) * size_t(tex.channels)];
            auto lin = [](uint8_t v) { return render::srgbToLinear(float(v) / 255); };
            expected.push_back(0.2126f * lin(p[0]) + 0.7152f * lin(p[1]) + 0.0722f * lin(p[2]));
        }
    EXPECT_GT(test::pearson(rendered, expected), 0.85);
}

TEST(RenderToneMapping, KnownValues) {
    EXPECT_NEAR(render::linearToSrgb(0.5f), 0.7354f, 1e-4f);
    EXPECT_NEAR(render::srgbToLinear(0.5f), 0.2140f, 1e-4f);
    EXPECT_NEAR(render::srgbToLinear(render::linearToSrgb(0.3f)), 0.3f, 1e-5f);
    EXPECT_EQ(render::linearToSrgb(0.f), 0.f);
    EXPECT_NEAR(render::linearToSrgb(2.f), 1.f, 1e-6f);
    // PBR Neutral: below the compression start only the 0.04 offset is taken.
    Vec3f mid = render::toneMap({0.5f, 0.5f, 0.5f}, render::ToneMap::PbrNeutral);
    EXPECT_NEAR(mid.x, 0.46f, 1e-5f);
    Vec3f black = render::toneMap({0, 0, 0}, render::ToneMap::PbrNeutral);
    EXPECT_EQ(black.x, 0.f);
    Vec3f bright = render::toneMap({100, 50, 10}, render::ToneMap::PbrNeutral);
    EXPECT_LE(bright.x, 1.f);
    EXPECT_GT(bright.x, 0.95f);
    EXPECT_GT(bright.x, bright.y);  // hue order kept
    Vec3f aces = render::toneMap({1, 1, 1}, render::ToneMap::Aces);
    EXPECT_NEAR(aces.x, 0.6733f, 1e-3f);
}

namespace {

/// The determinism tests' scene: a bumped sphere of a rough, partly metallic red.
engine::Scene determinismScene() {
    engine::Material m;
    m.baseColorFactor = {0.8f, 0.3f, 0.2f, 1};
    m.metallicFactor = 0.3f, m.roughnessFactor = 0.4f;
    return sceneOf(test::displacedSphere(3, [](Vec3f p) { return 1 + 0.2f * test::bump(p, {0, 1, 0}, 1, 0.3f); }), m);
}

/// The PNG bytes of `s` seen from (1, 1, 1), on all threads or on one.
std::vector<uint8_t> pngFrom(const engine::Scene& s, const render::RenderOptions& o, bool oneThread = false) {
    std::optional<tbb::global_control> single;
    if (oneThread) single.emplace(tbb::global_control::max_allowed_parallelism, 1);
    return render::encodeImage(renderFrom(s, {1, 1, 1}, o).image, render::ImageFormat::Png);
}

}  // namespace

TEST(RenderDeterminism, TheSameBytesForOneAndTwoThreads) {
    const engine::Scene s = determinismScene();
    render::RenderOptions o;
    o.width = o.height = 48;
    o.samplesPerPixel = 8;
    const auto two = pngFrom(s, o);
    EXPECT_EQ(pngFrom(s, o, true), two);
}

// bench_render --rays replays a recorded frame through Embree alone: the record must hold every
// ray the render counted, leave the image as it was, and its camera rays must find the hits the
// image shows (each camera ray that hits is one sample of a pixel's coverage).
TEST(RenderRays, ARecordedFrameHoldsEveryRayItTracedAndChangesNoPixel) {
    engine::Material m;
    m.baseColorFactor = {0.7f, 0.6f, 0.5f, 1};
    m.roughnessFactor = 0.5f;
    const engine::TriangleMesh mesh = test::displacedSphere(3, [](Vec3f p) { return 1 + 0.2f * test::bump(p, {0, 1, 0}, 1, 0.3f); });
    const engine::Scene s = sceneOf(mesh, m);
    render::Renderer renderer(s);
    render::RenderOptions o;
    o.width = o.height = 32;
    o.samplesPerPixel = 4;
    o.silhouetteSampleFactor = 4;  // the silhouette's extra samples recorded too
    const render::CameraView cam = renderer.frame({1, 0.5f, 1}, o);
    const render::RenderResult plain = renderer.render(cam, o);
    std::vector<render::TracedRay> rays;
    render::RenderOptions recording = o;
    recording.rayLog = &rays;
    const render::RenderResult recorded = renderer.render(cam, recording);
    EXPECT_EQ(plain.image.rgba, recorded.image.rgba);
    ASSERT_EQ(rays.size(), recorded.stats.rays);
    const engine::EmbreeScene flat(mesh);
    auto fromEye = [&](const render::TracedRay& r) { return !r.shadow && r.org.x == cam.eye.x && r.org.y == cam.eye.y && r.org.z == cam.eye.z; };
    auto cameraHits = [&](const std::vector<render::TracedRay>& log) {  // Embree alone, closest hits
        size_t hits = 0;
        for (const auto& r : log) {
            if (!fromEye(r)) continue;
            RTCIntersectContext context;
            rtcInitIntersectContext(&context);
            RTCRayHit rh{};
            rh.ray.org_x = r.org.x, rh.ray.org_y = r.org.y, rh.ray.org_z = r.org.z;
            rh.ray.dir_x = r.dir.x, rh.ray.dir_y = r.dir.y, rh.ray.dir_z = r.dir.z;
            rh.ray.tfar = INFINITY, rh.ray.mask = ~0u;
            rh.hit.geomID = rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
            rtcIntersect1(flat.scene, &context, &rh);
            hits += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
        }
        return hits;
    };
    const size_t shadow = size_t(std::count_if(rays.begin(), rays.end(), [](const render::TracedRay& r) { return r.shadow; }));
    const size_t camera = size_t(std::count_if(rays.begin(), rays.end(), fromEye));
    EXPECT_GT(shadow, 0u);
    EXPECT_GT(rays.size(), camera + shadow);  // bounces too
    EXPECT_GT(cameraHits(rays), 0u);
    // Each camera ray that hits is a sample of its pixel's alpha; with the silhouette's pixels
    // taking more samples than the others, the hits are Σ alpha × samples: known without them.
    render::RenderOptions even = recording;
    even.silhouetteSampleFactor = 1;
    rays.clear();
    const render::RenderResult evenly = renderer.render(cam, even);
    double covered = 0;
    for (size_t i = 0; i < size_t(o.width) * size_t(o.height); ++i) covered += evenly.image.rgba[4 * i + 3];
    EXPECT_EQ(double(cameraHits(rays)), std::round(covered * o.samplesPerPixel));
    EXPECT_LT(evenly.stats.rays, recorded.stats.rays);  // the silhouette's extra samples
}

// The edge pixels' extra samples stay within edgeSampleBudget of the first pass's over the
// covered pixels: a sphere ridged all over (creases in most pixels) gets fewer per edge pixel,
// a smooth one (edges only at its silhouette) the whole factor either way. Camera rays count
// the samples (each sample of a pixel is one ray from the eye).
TEST(RenderSampling, AFrameOfEdgesKeepsItsExtraSamplesWithinTheBudget) {
    engine::Material m;
    m.baseColorFactor = {0.7f, 0.6f, 0.5f, 1};
    m.roughnessFactor = 0.5f;
    auto cameraRays = [](const engine::Scene& s, float budget, float factor, size_t* covered = nullptr) {
        render::Renderer renderer(s);
        render::RenderOptions o;
        o.width = o.height = 48;
        o.samplesPerPixel = 4, o.silhouetteSampleFactor = factor, o.edgeSampleBudget = budget;
        const render::CameraView cam = renderer.frame({0.3f, 0.5f, 1}, o);
        std::vector<render::TracedRay> rays;
        o.rayLog = &rays;
        const render::RenderResult r = renderer.render(cam, o);
        if (covered) {
            *covered = 0;
            for (size_t i = 0; i < size_t(o.width) * size_t(o.height); ++i) *covered += r.image.rgba[4 * i + 3] > 0;
        }
        return size_t(std::count_if(rays.begin(), rays.end(), [&](const render::TracedRay& t) {
            return !t.shadow && t.org.x == cam.eye.x && t.org.y == cam.eye.y && t.org.z == cam.eye.z;
        }));
    };
    const engine::Scene ridged = sceneOf(test::displacedSphere(4, [](Vec3f p) { return 1 + 0.06f * std::sin(40 * std::atan2(p.z, p.x)); }), m, false);
    size_t covered = 0;
    const size_t first = cameraRays(ridged, 0, 1, &covered), all = cameraRays(ridged, 0, 4), budgeted = cameraRays(ridged, 0.5f, 4);
    ASSERT_GT(all, 2 * first) << "most of the ridged sphere's pixels are edges";
    EXPECT_LT(budgeted, all);
    // Within the budget, up to rounding each edge pixel's share to whole samples.
    EXPECT_LE(double(budgeted - first), 0.5 * 4 * double(covered) * 1.15);
    EXPECT_GT(budgeted, first);
    const engine::Scene smooth = sceneOf(test::icosphere(4), m);
    // Its silhouette is a fifth of its pixels at 48²: three more samples each are 0.6 of the pass.
    EXPECT_EQ(cameraRays(smooth, 1, 4), cameraRays(smooth, 0, 4)) << "a smooth sphere's few edges are within the budget";
}

// The silhouette's pixels take silhouetteSampleFactor × the samples: their alpha (the share of
// camera rays that hit, which the denoiser leaves alone) comes closer to a 256-spp one's, and
// only the pixels around the silhouette change.
TEST(RenderSampling, TheSilhouettesExtraSamplesBringItsAlphaCloserAndLeaveTheInsideAlone) {
    engine::Material m;
    m.baseColorFactor = {0.6f, 0.6f, 0.6f, 1};
    const engine::Scene s = sceneOf(test::icosphere(3), m);
    render::Renderer renderer(s);
    render::RenderOptions o;
    o.width = o.height = 40;
    o.samplesPerPixel = 4;
    o.silhouetteSampleFactor = 4;
    o.denoise = false;
    const render::CameraView cam = renderer.frame({0, 0, 1}, o);
    render::RenderOptions even = o, reference = o;
    even.silhouetteSampleFactor = 1;
    reference.silhouetteSampleFactor = 1, reference.samplesPerPixel = 256;
    const render::FloatImage extra = renderer.render(cam, o).image, plain = renderer.render(cam, even).image,
                             ref = renderer.render(cam, reference).image;
    double extraError = 0, plainError = 0;
    size_t changed = 0;
    for (size_t i = 0; i < size_t(o.width) * size_t(o.height); ++i) {
        const float a = ref.rgba[4 * i + 3];
        extraError += std::pow(extra.rgba[4 * i + 3] - a, 2), plainError += std::pow(plain.rgba[4 * i + 3] - a, 2);
        const bool differs = std::memcmp(&extra.rgba[4 * i], &plain.rgba[4 * i], 4 * sizeof(float)) != 0;
        changed += differs;
    }
    EXPECT_LT(extraError, 0.5 * plainError);
    EXPECT_GT(changed, 0u);
    EXPECT_LT(changed, size_t(o.width) * size_t(o.height) / 4);  // the silhouette's ring, not the disc
}

TEST(RenderEncode, EveryFormatEncodesAndBadNamesAreRejected) {
    render::FloatImage img;
    img.width = 8, img.height = 4;
    img.rgba.assign(8 * 4 * 4, 0.5f);
    for (auto f : {render::ImageFormat::Png, render::ImageFormat::Jpeg, render::ImageFormat::Webp, render::ImageFormat::Exr}) {
        auto bytes = render::encodeImage(img, f);
        EXPECT_GT(bytes.size(), 20u) << render::mimeType(f);
    }
    EXPECT_EQ(render::parseImageFormat("JPG"), render::ImageFormat::Jpeg);
    EXPECT_THROW(render::parseImageFormat("gif"), engine::Error);
    render::RenderOptions o;
    o.width = 0;
    engine::Scene s = quadScene({});
    render::Renderer r(s);
    EXPECT_THROW(r.render({{0, 0, 5}, {0, 0, 0}, {0, 1, 0}, 30}, o), engine::Error);
}

TEST(RenderFraming, TheSilhouetteFillsTheFrameToTheMargin) {
    engine::Material m;
    engine::TriangleMesh box = test::cube(2);
    for (auto& p : box.positions) p = {p.x * 3, p.y, p.z * 0.5f};  // a wide, flat box
    engine::Scene s = sceneOf(box, m, false);
    render::RenderOptions o;
    o.width = 80, o.height = 60;
    o.samplesPerPixel = 2;
    for (Vec3f dir : {Vec3f{0, 0, 1}, Vec3f{1, 1, 1}, Vec3f{0, 1, 0}, Vec3f{-1, -0.5f, -1}}) {
        render::RenderResult r = renderFrom(s, dir, o);
        int minX = o.width, maxX = -1, minY = o.height, maxY = -1;
        for (int y = 0; y < o.height; ++y)
            for (int x = 0; x < o.width; ++x)
                if (r.image.rgba[4 * size_t(y * o.width + x) + 3] > 0)
                    minX = std::min(minX, x), maxX = std::max(maxX, x), minY = std::min(minY, y), maxY = std::max(maxY, y);
        // 5 % of the frame on each side of the tighter axis, centred (within 2 pixels).
        float fillX = float(maxX - minX + 1) / float(o.width), fillY = float(maxY - minY + 1) / float(o.height);
        EXPECT_NEAR(std::max(fillX, fillY), 0.9f, 2.5f / 60) << dir.x << "," << dir.y << "," << dir.z;
        EXPECT_NEAR(float(minX + maxX + 1) / 2, float(o.width) / 2, 2.f);
        EXPECT_NEAR(float(minY + maxY + 1) / 2, float(o.height) / 2, 2.f);
    }
}

namespace {

std::vector<fs::path> sharedModelFiles() {
    std::vector<fs::path> out;
    std::error_code ec;
    for (auto it = fs::recursive_directory_iterator(sharedModels(), ec); !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
        const auto ext = it->path().extension().string();
        if (it->is_regular_file() && (ext == ".glb" || ext == ".gltf" || ext == ".obj")) out.push_back(it->path());
    }
    std::sort(out.begin(), out.end());
    return out;
}

engine::Scene loadShared(const fs::path& path) {
    engine::MemoryFileSet files;
    for (const auto& e : fs::directory_iterator(path.parent_path())) {
        if (!e.is_regular_file() || e.file_size() > (64u << 20)) continue;
        std::ifstream in(e.path(), std::ios::binary);
        files.add(e.path().filename().string(), std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), {}));
    }
    return engine::loadScene(files, path.filename().string());
}

}  // namespace

TEST(RenderSharedModels, EveryModelRendersFilledToTheMargin) {
    auto models = sharedModelFiles();
    if (models.empty()) GTEST_SKIP() << "../shared/models is absent: shared-model renders skipped";
    render::RenderOptions o;
    o.width = o.height = 64;
    o.samplesPerPixel = 2;
    for (const auto& path : models) {
        SCOPED_TRACE(path.string());
        engine::Scene scene = loadShared(path);
        if (scene.worldTriangleCount() == 0 && scene.worldPointCount() == 0) {
            render::Renderer r(scene);
            EXPECT_THROW(r.frame({0, 0, 1}, o), engine::Error);  // nothing to show: a clear error
            continue;
        }
        render::RenderResult r = renderFrom(scene, {0.3f, 0.35f, 1}, o);
        int minX = 64, maxX = -1, minY = 64, maxY = -1;
        for (int y = 0; y < 64; ++y)
            for (int x = 0; x < 64; ++x) {
                const float* px = &r.image.rgba[4 * size_t(y * 64 + x)];
                ASSERT_TRUE(std::isfinite(px[0]) && std::isfinite(px[1]) && std::isfinite(px[2]) && px[3] >= 0 && px[3] <= 1);
                if (px[3] > 0) minX = std::min(minX, x), maxX = std::max(maxX, x), minY = std::min(minY, y), maxY = std::max(maxY, y);
            }
        ASSERT_GE(maxX, 0) << "empty frame";
        float fill = std::max(float(maxX - minX + 1), float(maxY - minY + 1)) / 64;
        EXPECT_NEAR(fill, 0.9f, 3.f / 64);
    }
}

TEST(RenderGolden, SmallImagesOfSharedModelsMatchTheirGoldens) {
    // Refresh: VANTAGE_UPDATE_GOLDEN=1 build/tests/render/render_tests --gtest_filter=RenderGolden.*
    // (writes tests/render/golden/*.png; look at them before committing).
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"duck", "gltf-sample-assets/Duck/glTF-Binary/Duck.glb"},
        {"box-textured", "gltf-sample-assets/BoxTextured/glTF-Binary/BoxTextured.glb"},
        {"bunny", "npm-bunny/bunny.obj"},
        {"milk-truck", "gltf-sample-assets/CesiumMilkTruck/glTF-Binary/CesiumMilkTruck.glb"}};
    if (!fs::exists(sharedModels())) GTEST_SKIP() << "../shared/models is absent: golden images skipped";
    const bool update = std::getenv("VANTAGE_UPDATE_GOLDEN") != nullptr;
    render::RenderOptions o;
    o.width = o.height = 64;
    for (const auto& [name, rel] : cases) {
        SCOPED_TRACE(name);
        engine::Scene scene = loadShared(sharedModels() / rel);
        auto png = render::encodeImage(renderFrom(scene, {0.5f, 0.4f, 1}, o).image, render::ImageFormat::Png);
        const fs::path golden = fs::path(VANTAGE_SOURCE_DIR) / "tests/render/golden" / (name + ".png");
        if (update) {
            fs::create_directories(golden.parent_path());
            std::ofstream(golden, std::ios::binary).write(reinterpret_cast<const char*>(png.data()), std::streamsize(png.size()));
            continue;
        }
        std::ifstream in(golden, std::ios::binary);
        ASSERT_TRUE(in) << "no golden " << golden << " (see the refresh note above)";
        render::FloatImage want = decodePng(std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), {}));
        render::FloatImage got = decodePng(png);
        ASSERT_EQ(want.width, got.width);
        ASSERT_EQ(want.rgba.size(), got.rgba.size());
        double sum = 0;
        size_t far = 0;
        for (size_t i = 0; i < got.rgba.size(); ++i) {
            double d = std::fabs(double(got.rgba[i]) - double(want.rgba[i]));
            sum += d;
            far += d > 0.1;
        }
        EXPECT_LT(sum / double(got.rgba.size()), 0.01);
        EXPECT_LT(double(far) / double(got.rgba.size()), 0.01);
    }
}

TEST(RenderEnvironmentMap, AConstantMapIsAFurnaceAndAHalfSkyGivesItsKnownAnswer) {
    const engine::TriangleMesh sphere = test::icosphere(4);
    engine::Material m;
    m.metallicFactor = 0, m.roughnessFactor = 1;
    engine::Scene s = sceneOf(sphere, m);
    auto map = std::make_shared<render::EnvironmentMap>();
    map->width = 64, map->height = 32;
    map->rgb.assign(64 * 32 * 3, 1.f);
    // A constant sky: a white diffuse convex surface shows 1 (the map's pdf and sampling agree).
    render::RenderOptions o;
    o.width = o.height = 32;
    o.samplesPerPixel = 128;
    o.denoise = false;
    o.lighting = render::Lighting::Map;
    o.environmentMap = map;
    Stats st = coveredStats(renderFrom(s, {0.2f, 0.5f, 1}, o).image, 1, 1);
    EXPECT_NEAR(st.mean, 1.0, 0.02);
    // Upper half 2, lower half 0: a point facing up sees 2, one at angle α from up sees 1 + cos α.
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 64 * 3; ++x) map->rgb[size_t(y * 64 * 3 + x)] = y < 16 ? 2.f : 0.f;
    render::RenderResult top = renderFrom(s, {0, 1, 0}, o);
    const float* centre = &top.image.rgba[4 * size_t(16 * 32 + 16)];
    EXPECT_NEAR(centre[1], 2.f, 0.06f);
    EXPECT_THROW(render::loadEnvironmentMap("/nonexistent/map.exr"), engine::Error);
}

TEST(RenderTextures, AFarCheckerboardFiltersToItsAverageInsteadOfAliasing) {
    // A 256 × 256 one-texel checkerboard on a quad seen at 24² pixels: about ten texels per pixel.
    // With mip levels each pixel shows the average grey; point-sampled, pixels would scatter
    // between black and white.
    engine::Image img;
    img.width = img.height = 256, img.channels = 3;
    for (int y = 0; y < 256; ++y)
        for (int x = 0; x < 256; ++x) {
            uint8_t v = (x + y) % 2 ? 255 : 0;
            img.pixels.insert(img.pixels.end(), {v, v, v});
        }
    // Emission only, under a black sky: each pixel is exactly what the texture lookup gives.
    engine::Scene s = emissiveTextureQuad(std::move(img), {0, 0, 0, 1}, engine::Filter::Linear);
    render::RenderOptions o = underABlackSky(24, 1);
    o.denoise = false;
    o.margin = 0;
    render::RenderResult r = renderFrom(s, {0, 0, 1}, o);
    double sum = 0, sum2 = 0;
    int n = 0;
    for (int y = 3; y < 21; ++y)
        for (int x = 3; x < 21; ++x) {
            float v = r.image.rgba[4 * size_t(y * 24 + x) + 1];
            sum += v, sum2 += double(v) * v, ++n;
        }
    double mean = sum / n, var = sum2 / n - mean * mean;
    EXPECT_NEAR(mean, 0.5, 0.03);  // half black, half white, averaged in linear light
    EXPECT_LT(var, 0.001) << "pixels scatter: the texture aliases";
    // The same with the sampler's mipmaps off: point samples of black and white.
    s.textures[0].sampler.mipmaps = false;
    render::RenderResult aliased = renderFrom(s, {0, 0, 1}, o);
    sum = sum2 = 0;
    for (int y = 3; y < 21; ++y)
        for (int x = 3; x < 21; ++x) {
            float v = aliased.image.rgba[4 * size_t(y * 24 + x) + 1];
            sum += v, sum2 += double(v) * v;
        }
    EXPECT_GT(sum2 / n - (sum / n) * (sum / n), 0.02);
}

TEST(RenderMaterials, AnOcclusionMapDarkensTheEnvironmentLightItMarks) {
    // A white diffuse quad under a uniform sky of 1, seen from the front with direct light
    // only: 1 everywhere without a map. An occlusion texture of 0.25 on the left half and 1 on
    // the right makes the left half 0.25 at strength 1, and 1 − 0.5·0.75 at strength 0.5.
    engine::Scene s = quadScene({});
    addHalvesTexture(s, {64, 0, 0, 255}, {255, 0, 0, 255});
    s.materials[0].roughnessFactor = 1, s.materials[0].metallicFactor = 0;
    s.materials[0].occlusionTexture.texture = 0;
    render::RenderOptions o;
    o.width = o.height = 40;
    o.samplesPerPixel = 64;
    o.margin = 0;
    o.denoise = false;
    o.maxPathLength = 1;
    o.lighting = render::Lighting::Uniform;
    for (float strength : {1.f, 0.5f}) {
        s.materials[0].occlusionStrength = strength;
        render::RenderResult r = renderFrom(s, {0, 0, 1}, o);
        const float occluded = 1 + strength * (64.f / 255.f - 1);
        double left = 0, right = 0;
        int count = 0;
        for (int y = 4; y < 36; ++y, ++count) left += r.image.rgba[4 * size_t(y * 40 + 8)], right += r.image.rgba[4 * size_t(y * 40 + 31)];
        EXPECT_NEAR(right / count, 1.0, 0.03) << strength;
        EXPECT_NEAR(left / count, occluded, 0.03) << strength;
    }
}

TEST(RenderShadowCatcher, ASphereShadowsThePlaneByItsViewFactor) {
    // A unit sphere resting on the catcher, seen from straight above. A point of the plane at
    // distance D from the sphere's centre sees the sphere fill R³/D³ of its cosine-weighted
    // sky (the view factor of a sphere above a plane element), so that is the shadow's alpha.
    engine::TriangleMesh sphere = test::icosphere(4);
    float lowest = INFINITY;
    for (const auto& p : sphere.positions) lowest = std::min(lowest, p.y);
    for (auto& p : sphere.positions) p.y -= lowest;  // resting on y = 0, centre near y = 1
    engine::Material m;
    m.metallicFactor = 0;
    render::RenderOptions o;
    o.width = o.height = 96;
    o.samplesPerPixel = 4;
    o.margin = 0.3f;
    o.shadowCatcher = true;
    const engine::Scene scene = sceneOf(sphere, m);  // outlives the renderer
    render::Renderer renderer(scene);
    const render::RenderResult r = renderer.render(renderer.frame({0, 1, 0.001f}, o), o);
    const render::CameraView& cam = r.camera;
    const Vec3f forward = engine::normalizedOr(cam.target - cam.eye, {0, -1, 0});
    const Vec3f right = engine::normalizedOr(engine::cross(forward, cam.up), {1, 0, 0});
    const Vec3f up = engine::cross(right, forward);
    const float ty = std::tan(cam.verticalFovDeg * float(M_PI) / 360), tx = ty;
    const Vec3f centre{0, -lowest, 0};
    double err = 0;
    int count = 0;
    for (int y = 0; y < o.height; ++y)
        for (int x = 0; x < o.width; ++x) {
            const float sx = (2 * (float(x) + 0.5f) / float(o.width) - 1) * tx, sy = (1 - 2 * (float(y) + 0.5f) / float(o.height)) * ty;
            const Vec3f dir = engine::normalizedOr(forward + right * sx + up * sy, forward);
            const Vec3f p = cam.eye + dir * (-cam.eye.y / dir.y);  // on y = 0
            const float d = engine::length(Vec3f{p.x - centre.x, 0, p.z - centre.z});
            if (d < 1.3f || d > 2.2f) continue;  // clear of the silhouette, inside the frame
            const float distance = engine::length(p - centre);
            const float expected = 1 / (distance * distance * distance);
            err += std::fabs(r.image.rgba[4 * size_t(y * o.width + x) + 3] - expected), ++count;
        }
    ASSERT_GT(count, 500);
    EXPECT_LT(err / count, 0.03);

    o.shadowCatcher = false;
    const render::RenderResult plain = renderer.render(renderer.frame({0, 1, 0.001f}, o), o);
    float outside = 0;
    for (int y = 0; y < o.height; ++y) outside = std::max(outside, plain.image.rgba[4 * size_t(y * o.width) + 3]);
    EXPECT_EQ(outside, 0.f) << "without the catcher the plane is not there";
}

TEST(RenderSampling, EachPairIsStratifiedAndSharedSeedsGiveTheSameNumbers) {
    // A scrambled (0,2)-sequence: the first 16 samples of any pixel's pair put one point in
    // each cell of every 16-cell grid of elementary intervals (16 × 1, 8 × 2, 4 × 4, 2 × 8, 1 × 16).
    for (uint32_t pixel : {0u, 1u, 777u, 65535u}) {
        render::PixelSeeds seeds(pixel);
        std::vector<engine::Vec2f> points[24];
        for (uint32_t sample = 0; sample < 16; ++sample) {
            render::Sampler plain(pixel, sample), shared(seeds, sample);
            for (int pair = 0; pair < 24; ++pair) {  // past PixelSeeds::kPairs as well
                const engine::Vec2f a = plain.next2(), b = shared.next2();
                ASSERT_EQ(a.x, b.x) << pixel << " " << sample << " " << pair;
                ASSERT_EQ(a.y, b.y) << pixel << " " << sample << " " << pair;
                points[pair].push_back(a);
            }
        }
        for (int pair = 0; pair < 24; ++pair)
            for (int bits = 0; bits <= 4; ++bits) {
                const int nx = 1 << bits, ny = 16 >> bits;
                std::vector<int> count(16, 0);
                for (engine::Vec2f p : points[pair]) ++count[size_t(int(p.y * float(ny)) * nx + int(p.x * float(nx)))];
                for (int c : count) EXPECT_EQ(c, 1) << "pixel " << pixel << " pair " << pair << " grid " << nx << "x" << ny;
            }
    }
    // Different pixels and pairs are scrambled differently.
    render::Sampler a(5, 0), b(6, 0);
    const engine::Vec2f a0 = a.next2(), a1 = a.next2(), b0 = b.next2();
    EXPECT_NE(a0.x, b0.x);
    EXPECT_NE(a0.x, a1.x);
}

TEST(RenderSampling, CosSin2PiIsWithin2e7OfCosAndSin) {
    double worst = 0;
    for (int i = 0; i <= 1 << 20; ++i) {
        const float u = float(i) / float(1 << 20);
        const engine::Vec2f cs = render::cosSin2Pi(u);
        const double angle = 2 * 3.14159265358979323846 * double(u);
        worst = std::max({worst, std::fabs(double(cs.x) - std::cos(angle)), std::fabs(double(cs.y) - std::sin(angle))});
    }
    EXPECT_LT(worst, 2e-7);
    // Directions built on it stay unit length.
    for (float v : {0.f, 0.13f, 0.5f, 0.87f, 1.f}) {
        const engine::Vec3f d = render::uniformSphere({0.3f, v});
        EXPECT_NEAR(engine::length(d), 1.f, 1e-6f);
    }
}

namespace {

/// The renderer's camera for a view, as a projection (its basis as Renderer::render builds it).
render::PixelProjection projectionOf(const render::CameraView& cam, int width, int height) {
    render::PixelProjection p;
    p.eye = cam.eye;
    p.forward = engine::normalizedOr(cam.target - cam.eye, {0, 0, -1});
    p.right = engine::normalizedOr(engine::cross(p.forward, cam.up), {1, 0, 0});
    p.up = engine::cross(p.right, p.forward);
    p.ty = std::tan(cam.verticalFovDeg * 3.14159265f / 360), p.tx = p.ty * float(width) / float(height);
    p.width = width, p.height = height;
    return p;
}

/// Calls visit(renderScene, projection) for each shared model with triangles, seen as the
/// renderer frames it from (0.3, 0.35, 1) at o's size. False when ../shared/models is absent.
template <class Visit>
bool forEachFramedSharedModel(const render::RenderOptions& o, Visit&& visit) {
    const auto models = sharedModelFiles();
    for (const auto& path : models) {
        SCOPED_TRACE(path.string());
        engine::Scene scene = loadShared(path);
        if (scene.worldTriangleCount() == 0) continue;
        render::Renderer renderer(scene);
        render::RenderScene rs(scene);
        visit(rs, projectionOf(renderer.frame({0.3f, 0.35f, 1}, o), o.width, o.height));
    }
    return !models.empty();
}

}  // namespace

TEST(RenderCulling, TheCoveredCellsOfAQuadAreTheCellsOfItsImage) {
    engine::Material m;
    const engine::Scene scene = quadScene(m);
    render::RenderScene rs(scene);
    // From (0, 0, 4) down −z with tan(half fov) = 0.5, the quad's ±1 lands at ±0.5 of the half
    // frame: pixels 16 to 48 of 64. Cells of 4 pixels: 3 to 12 (one pixel of slack each side).
    render::PixelProjection p{{0, 0, 4}, {0, 0, -1}, {1, 0, 0}, {0, 1, 0}, 0.5f, 0.5f, 64, 64};
    const std::vector<uint8_t> cells = rs.coveredCells(p, 4);
    ASSERT_EQ(cells.size(), 256u);
    for (int cy = 0; cy < 16; ++cy)
        for (int cx = 0; cx < 16; ++cx) {
            const bool inside = cx >= 3 && cx <= 12 && cy >= 3 && cy <= 12;
            EXPECT_EQ(cells[size_t(cy * 16 + cx)], inside ? 1 : 0) << cx << "," << cy;
        }
    // Looking along +x from the quad's centre, it crosses the eye's plane: its image is
    // unbounded and every cell counts as covered.
    p.eye = {0, 0, 0}, p.forward = {1, 0, 0}, p.right = {0, 0, -1};
    for (uint8_t c : rs.coveredCells(p, 4)) EXPECT_EQ(c, 1);
    // Looking away from it, it is wholly behind the eye: nothing is covered.
    p = {{0, 0, 4}, {0, 0, 1}, {-1, 0, 0}, {0, 1, 0}, 0.5f, 0.5f, 64, 64};
    for (uint8_t c : rs.coveredCells(p, 4)) EXPECT_EQ(c, 0);
}

TEST(RenderCulling, AWideCameraLosesNoHitToRounding) {
    // 8192 × 1 pixels, 157° across (tx = 5), the eye away from the origin: a fence of 4,000
    // small triangles on a circle round the eye, from −78.6° to 78.6°, each a few pixels wide,
    // where a pixel's angle is finest.
    engine::Material m;
    engine::TriangleMesh fence;
    const Vec3f eye{10, 5, 7};
    for (int k = 0; k < 4000; ++k) {
        const float a = (-78.6f + 157.2f * float(k) / 3999) * 3.14159265f / 180;
        const Vec3f c = eye + Vec3f{5 * std::sin(a), 0, -5 * std::cos(a)}, side{0.002f * std::cos(a), 0, 0.002f * std::sin(a)};
        const auto base = uint32_t(fence.positions.size());
        fence.positions.insert(fence.positions.end(), {c - side + Vec3f{0, -0.01f, 0}, c + side + Vec3f{0, -0.01f, 0}, c + Vec3f{0, 0.01f, 0}});
        fence.triangles.push_back({base, base + 1, base + 2});
    }
    const engine::Scene scene = sceneOf(fence, m, false);
    render::RenderScene rs(scene);
    render::PixelProjection p{eye, {0, 0, -1}, {1, 0, 0}, {0, 1, 0}, 5, 5.f / 8192, 8192, 1};
    const std::vector<uint8_t> cells = rs.coveredCells(p, 4);
    size_t hits = 0, lost = 0, marked = 0;
    for (uint8_t c : cells) marked += c;
    for (int x = 0; x < p.width; ++x)
        for (float j : {0.f, 0.25f, 0.5f, 0.75f, 0.999f}) {
            const float sx = (2 * (float(x) + j) / float(p.width) - 1) * p.tx;
            RTCRayHit hit;
            if (!rs.intersect(p.eye, engine::normalizedOr(p.forward + p.right * sx, p.forward), INFINITY, hit)) continue;
            ++hits;
            lost += cells[size_t(x / 4)] == 0;
        }
    EXPECT_GT(hits, 1000u);
    EXPECT_EQ(lost, 0u);
    EXPECT_LT(marked, cells.size()) << "culling is on at 157°";
    // Wider than 160°: no culling.
    p.tx = 6;
    for (uint8_t c : rs.coveredCells(p, 4)) EXPECT_EQ(c, 1);
}

TEST(RenderCulling, NoCameraRayOfASharedModelHitsOutsideItsCoveredCells) {
    render::RenderOptions o;
    o.width = 96, o.height = 64;
    const bool any = forEachFramedSharedModel(o, [&](const render::RenderScene& rs, const render::PixelProjection& p) {
        const std::vector<uint8_t> cells = rs.coveredCells(p, 4);
        size_t hits = 0;
        // Rays through each pixel's opposite corners: a hit must lie in a covered cell.
        for (int y = 0; y < o.height; ++y)
            for (int x = 0; x < o.width; ++x)
                for (Vec3f j : {Vec3f{0, 0, 0}, Vec3f{0.999f, 0.999f, 0}}) {
                    const float sx = (2 * (float(x) + j.x) / float(o.width) - 1) * p.tx, sy = (1 - 2 * (float(y) + j.y) / float(o.height)) * p.ty;
                    const Vec3f dir = engine::normalizedOr(p.forward + p.right * sx + p.up * sy, p.forward);
                    RTCRayHit hit;
                    if (!rs.intersect(p.eye, dir, INFINITY, hit)) continue;
                    ++hits;
                    ASSERT_EQ(cells[size_t(y / 4) * size_t((o.width + 3) / 4) + size_t(x / 4)], 1) << x << "," << y;
                }
        EXPECT_GT(hits, 0u);
    });
    if (!any) GTEST_SKIP() << "../shared/models is absent: culling property skipped";
}

TEST(RenderCamera, PacketsAndSingleRaysFindTheSameHits) {
    render::RenderOptions o;
    o.width = 64, o.height = 48;
    const bool any = forEachFramedSharedModel(o, [&](render::RenderScene& rs, const render::PixelProjection& p) {
        size_t hits = 0, same = 0;
        for (int by = 0; by < o.height; by += 4)
            for (int bx = 0; bx < o.width; bx += 4) {
                Vec3f dirs[16];
                int valid[16];
                for (int k = 0; k < 16; ++k) {
                    const float sx = (2 * (float(bx + (k & 3)) + 0.5f) / float(o.width) - 1) * p.tx;
                    const float sy = (1 - 2 * (float(by + (k >> 2)) + 0.5f) / float(o.height)) * p.ty;
                    dirs[k] = engine::normalizedOr(p.forward + p.right * sx + p.up * sy, p.forward);
                    valid[k] = k != 5;  // one lane off: it must stay a miss
                }
                RTCRayHit packed[16], single[16];
                rs.setCameraPackets(true);
                rs.intersect16(p.eye, dirs, valid, packed);
                rs.setCameraPackets(false);
                rs.intersect16(p.eye, dirs, valid, single);
                for (int k = 0; k < 16; ++k) {
                    ASSERT_EQ(packed[k].hit.geomID, single[k].hit.geomID) << bx << "," << by << " lane " << k;
                    if (single[k].hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
                    ++hits;
                    EXPECT_EQ(packed[k].hit.instID[0], single[k].hit.instID[0]);
                    EXPECT_NEAR(packed[k].ray.tfar, single[k].ray.tfar, 1e-5f * single[k].ray.tfar);
                    // Shading reads the triangle, its barycentrics and Embree's normal. Two
                    // kernels may split a ray through a shared edge differently: then only the
                    // distance has to agree.
                    if (packed[k].hit.primID != single[k].hit.primID) continue;
                    EXPECT_NEAR(packed[k].hit.u, single[k].hit.u, 1e-4f);
                    EXPECT_NEAR(packed[k].hit.v, single[k].hit.v, 1e-4f);
                    const Vec3f a{packed[k].hit.Ng_x, packed[k].hit.Ng_y, packed[k].hit.Ng_z}, b{single[k].hit.Ng_x, single[k].hit.Ng_y, single[k].hit.Ng_z};
                    EXPECT_GT(engine::dot(engine::normalizedOr(a, {}), engine::normalizedOr(b, {})), 0.9999f);
                    ++same;
                }
                EXPECT_EQ(single[5].hit.geomID, RTC_INVALID_GEOMETRY_ID);
            }
        EXPECT_GT(hits, 0u);
        EXPECT_GT(same, hits * 9 / 10) << "nearly every ray finds the same triangle";
    });
    if (!any) GTEST_SKIP() << "../shared/models is absent: camera packets compared on no model";
}

TEST(RenderShading, TheGeometricNormalIsTheHitTrianglesWorldNormalFacingTheRay) {
    // A faceted sphere placed three ways: once as it is, once flattened with a mirroring,
    // scaling and rotating transform, and twice as Embree instances with that transform. Plain
    // shading takes the hit's normal from Embree, textured shading from the triangle's corners:
    // both must be the world normal of the triangle, turned towards the ray.
    for (bool textured : {false, true}) {
        SCOPED_TRACE(textured ? "textured" : "plain");
        engine::Material m;
        const engine::TriangleMesh sphere = test::icosphere(1);
        engine::Scene s = sceneOf(sphere, m, false);
        if (textured) {
            addHalvesTexture(s, {200, 100, 50, 255}, {50, 100, 200, 255});
            s.materials[0].baseColorTexture.texture = 0;
            s.meshes[0].primitives[0].texcoords0.assign(sphere.positions.size(), {0.25f, 0.5f});
        }
        const engine::Mat4f twisted = engine::composeTrs({0, 0, 0}, {0.2f, 0.3f, 0.1f, 0.927f}, {-1.5f, 0.7f, 1.2f});
        engine::Scene flattened = s, instanced = s;
        flattened.instances[0].transform = twisted;
        instanced.instances[0].transform = twisted;
        instanced.instances.push_back(instanced.instances[0]);
        instanced.instances[1].transform = engine::composeTrs({40, 0, 0}, {0, 0, 0, 1}, {1, 1, 1}) * twisted;
        for (const engine::Scene* scene : {&s, &flattened, &instanced}) {
            const engine::Mat4f& toWorld = scene->instances[0].transform;
            render::RenderScene rs(*scene);
            int hits = 0;
            for (int k = 0; k < 200; ++k) {
                const float a = 0.7f * float(k), z = 1 - 2 * (float(k) + 0.5f) / 200;
                const Vec3f from = Vec3f{std::cos(a) * std::sqrt(1 - z * z), z, std::sin(a) * std::sqrt(1 - z * z)} * 6.f;
                const Vec3f dir = engine::normalizedOr(Vec3f{0.1f, -0.2f, 0.05f} - from, {0, 0, 1});
                RTCRayHit hit;
                if (!rs.intersect(from, dir, INFINITY, hit)) continue;
                ASSERT_EQ(hit.hit.instID[0] != RTC_INVALID_GEOMETRY_ID, scene == &instanced);
                ++hits;
                const auto& t = sphere.triangles[hit.hit.primID];
                const Vec3f p0 = transformPoint(toWorld, sphere.positions[t[0]]), p1 = transformPoint(toWorld, sphere.positions[t[1]]),
                            p2 = transformPoint(toWorld, sphere.positions[t[2]]);
                Vec3f expected = engine::normalizedOr(engine::cross(p1 - p0, p2 - p0), {0, 0, 1});
                if (engine::dot(expected, dir) > 0) expected = expected * -1.f;
                const render::ShadingPoint sp = rs.shade(hit, from, dir);
                EXPECT_GT(engine::dot(sp.geometricNormal, expected), 0.99999f) << k;
            }
            EXPECT_GT(hits, 100);
        }
    }
}

TEST(RenderCulling, ASmallObjectInAWideFrameLeavesMostCellsEmpty) {
    engine::Material m;
    const engine::Scene scene = sceneOf(test::icosphere(2), m);
    render::Renderer r(scene);
    render::RenderOptions o;
    o.width = 48, o.height = 32, o.samplesPerPixel = 2;
    const render::CameraView cam{{0, 2, 5.66f}, {0, 0, 0}, {0, 1, 0}, 60};  // 6 units away: 4.6 pixels in radius
    const render::RenderResult image = r.render(cam, o);
    render::RenderScene rs(scene);
    const std::vector<uint8_t> cells = rs.coveredCells(projectionOf(cam, o.width, o.height), 4);
    size_t marked = 0, covered = 0;
    for (uint8_t c : cells) marked += c;
    EXPECT_LT(marked, cells.size() / 2) << "the sphere's image is small";
    // ... and the sphere is still there (which rays may be skipped: the test above).
    for (size_t i = 0; i < size_t(o.width) * size_t(o.height); ++i) covered += image.image.rgba[4 * i + 3] > 0;
    EXPECT_GT(covered, 40u);
}
TEST(RenderBsdf, EvalIntegratesToTheAlbedoItReports) {
    // Brute-force quadrature of f·cos over the hemisphere (a 1,024² midpoint grid in cos θ and
    // φ, independent of the BSDF's sampling and of its tables' quadrature) for white metal,
    // where the Kulla-Conty lobe must return exactly what single scattering loses: with the
    // tables' rows at cell centres roughness 1 read the row of 0.98 and lost 1.7 %, and a uniform
    // grid over GGX's long tail lost 1 % at 0.3. (Roughness 0.05 is too narrow for this grid.)
    const render::EnergyTables& tables = render::EnergyTables::shared();
    for (float roughness : {0.3f, 0.6f, 1.f}) {
        render::Material m;
        m.metallic = 1, m.roughness = roughness, m.baseColor = {1, 1, 1};
        const render::MaterialTerms terms(m, tables);
        for (float c : {0.1f, 0.5f, 0.8f, 0.99f}) {
            SCOPED_TRACE(testing::Message() << "roughness " << roughness << ", cos θo " << c);
            const render::Bsdf bsdf(terms, render::Frame({0, 0, 1}), {std::sqrt(1 - c * c), 0, c}, tables);
            constexpr int n = 1024;
            double total = 0;
            for (int i = 0; i < n; ++i)
                for (int j = 0; j < n; ++j) {
                    const double mu = (i + 0.5) / n, s = std::sqrt(1 - mu * mu);
                    const engine::Vec2f cs = render::cosSin2Pi(float((j + 0.5) / n));
                    total += double(render::luminance(bsdf.eval({float(s) * cs.x, float(s) * cs.y, float(mu)})));
                }
            total *= 2 * M_PI / (double(n) * n);
            EXPECT_NEAR(total, render::luminance(bsdf.albedo()), 0.005);
            EXPECT_NEAR(total, 1.0, 0.005);
        }
    }
}

/// Texture 0 of the scene: n × n texels of uniform noise (a fixed stream), RGBA, each texel
/// `texel(v)` for its noise value v in [0, 1); nearest-filtered, so each texel is a sharp square.
void addNoiseTexture(engine::Scene& s, int n, const std::function<std::array<uint8_t, 4>(float)>& texel) {
    engine::Image img;
    img.width = img.height = n, img.channels = 4;
    engine::SampleStream noise{2026};
    for (int i = 0; i < n * n; ++i) {
        const auto c = texel(noise.next());
        img.pixels.insert(img.pixels.end(), c.begin(), c.end());
    }
    addNearestTexture(s, std::move(img));
}

struct DenoiseErrors {
    double raw = 0, denoised = 0;  // RMSE of linear radiance against the reference
    double detailKept = 0;         // correlation of the denoised image's detail with the reference's
};

/// A quad filling the frame under the studio lights, at 16 samples raw and denoised, against
/// 1,024 raw samples. Detail: each pixel minus its 5 × 5 mean, so the texture's fine structure
/// is compared, not the lighting's slow gradient.
DenoiseErrors denoiseErrors(const engine::Scene& s) {
    render::RenderOptions o;
    o.width = o.height = 48;
    o.margin = 0;
    o.samplesPerPixel = 1024;
    o.denoise = false;
    render::Renderer renderer(s);
    const render::CameraView cam = renderer.frame({0.25f, 0.2f, 1}, o);
    const render::FloatImage reference = renderer.render(cam, o).image;
    o.samplesPerPixel = 16;
    const render::FloatImage raw = renderer.render(cam, o).image;
    o.denoise = true;
    const render::FloatImage denoised = renderer.render(cam, o).image;
    const int w = o.width, h = o.height;
    auto lum = [&](const render::FloatImage& img, int x, int y) {
        const float* p = &img.rgba[4 * size_t(y * w + x)];
        return double(render::luminance({p[0], p[1], p[2]}));
    };
    auto detail = [&](const render::FloatImage& img, int x, int y) {
        double mean = 0;
        for (int dy = -2; dy <= 2; ++dy)
            for (int dx = -2; dx <= 2; ++dx) mean += lum(img, x + dx, y + dy) / 25;
        return lum(img, x, y) - mean;
    };
    DenoiseErrors e;
    std::vector<double> want, got;
    size_t n = 0;
    for (int y = 2; y < h - 2; ++y)
        for (int x = 2; x < w - 2; ++x, ++n) {
            const double r = lum(reference, x, y);
            e.raw += (lum(raw, x, y) - r) * (lum(raw, x, y) - r);
            e.denoised += (lum(denoised, x, y) - r) * (lum(denoised, x, y) - r);
            want.push_back(detail(reference, x, y)), got.push_back(detail(denoised, x, y));
        }
    e.raw = std::sqrt(e.raw / double(n)), e.denoised = std::sqrt(e.denoised / double(n));
    std::vector<float> a(want.begin(), want.end()), b(got.begin(), got.end());
    e.detailKept = test::pearson(a, b);
    return e;
}

TEST(RenderDenoiser, KeepsAFineBaseColourTextureThatTheLightDoesNotHave) {
    // A dielectric quad whose base colour is faint noise between 0.4 and 0.6 (24² texels, 2
    // pixels each: too faint for the albedo's edge stop to hold the filter back): the denoiser
    // filters the light divided by the first hit's albedo and multiplies it back, so the texture
    // comes through at its contrast instead of being averaged with its neighbours. Measured:
    // 16 spp raw 0.0335 RMSE against 1,024 spp, denoised 0.0108, detail correlation 0.970;
    // without the demodulation 0.0186 and 0.924.
    engine::Scene s = quadScene({});
    addNoiseTexture(s, 24, [](float v) {
        const uint8_t c = uint8_t(std::lround(255 * render::linearToSrgb(0.4f + 0.2f * v)));
        return std::array<uint8_t, 4>{c, c, c, 255};
    });
    s.materials[0].baseColorTexture.texture = 0;
    s.materials[0].metallicFactor = 0, s.materials[0].roughnessFactor = 0.6f;
    const DenoiseErrors e = denoiseErrors(s);
    EXPECT_LT(e.denoised, 0.45 * e.raw);
    EXPECT_GT(e.detailKept, 0.95);
}

TEST(RenderDenoiser, KeepsAFineRoughnessTextureOnMetal) {
    // A gold-coloured metal quad whose roughness is noise between 0.25 and 0.75: the key light's
    // highlight is sharper or softer texel by texel (a worn metal's scratches), detail the albedo
    // does not hold, so demodulation cannot keep it; the roughness guide stops the filter there.
    // Measured: raw 0.0431, denoised 0.0227, detail 0.962; without the surface guide the
    // denoised image was worse than the raw one (0.0531) and its detail 0.793.
    engine::Scene s = quadScene({});
    addNoiseTexture(s, 24, [](float v) { return std::array<uint8_t, 4>{255, uint8_t(std::lround(255 * (0.25f + 0.5f * v))), 255, 255}; });
    s.materials[0].metallicRoughnessTexture.texture = 0;
    s.materials[0].baseColorFactor = {1, 0.78f, 0.34f, 1};
    s.materials[0].metallicFactor = 1, s.materials[0].roughnessFactor = 1;
    const DenoiseErrors e = denoiseErrors(s);
    EXPECT_LT(e.denoised, 0.6 * e.raw);
    EXPECT_GT(e.detailKept, 0.93);
}

TEST(RenderDenoiser, TheRegressionGivesLightLinearInTheNormalBackExactly) {
    // Every pixel's normal differs from its neighbours' by up to 50° (a fin's faces, a pixel
    // apart), and its light is a + b · n: the first-order fit over the 5 × 5 window reproduces
    // it (the intercept at the centre's features), where an average of the neighbours would not.
    // With noise of σ = 0.05 added, the fit lowers the error (measured: 0.0494 to 0.0369; its
    // window is small, σ = 1 pixel: it refines the à-trous filter's output, it does not replace it).
    const int w = 24, h = 24;
    const size_t n = size_t(w) * size_t(h);
    auto light = [](Vec3f nrm) { return Vec3f{0.5f + 0.3f * nrm.x, 0.4f + 0.2f * nrm.y - 0.1f * nrm.z, 0.3f + 0.25f * nrm.z}; };
    render::GuideBuffers g;
    g.width = w, g.height = h;
    g.color.resize(n), g.albedo.assign(n, {1, 1, 1}), g.normal.resize(n), g.depth.assign(n, 2.f), g.coverage.assign(n, 1.f),
        g.variance.assign(n, 0.0025f);
    std::vector<Vec3f> want(n);
    for (size_t i = 0; i < n; ++i) {
        render::Sampler s(uint32_t(i), 0);
        const engine::Vec2f u = s.next2();
        const float phi = 2 * render::kPi * u.x, tilt = 0.87f * u.y;  // up to 50° from +Z
        g.normal[i] = {std::sin(tilt) * std::cos(phi), std::sin(tilt) * std::sin(phi), std::cos(tilt)};
        g.color[i] = want[i] = light(g.normal[i]);
    }
    render::DenoiseOptions o;
    o.iterations = 0, o.regressionRadius = 2, o.regressionLuminanceStop = 0, o.regressionRidge = 0;
    render::GuideBuffers exact = g;
    render::denoise(exact, o);
    double worst = 0;
    for (size_t i = 0; i < n; ++i) worst = std::max({worst, double(std::fabs(exact.color[i].x - want[i].x)), double(std::fabs(exact.color[i].y - want[i].y)),
                                                     double(std::fabs(exact.color[i].z - want[i].z))});
    EXPECT_LT(worst, 1e-4);
    auto rmse = [&](const render::GuideBuffers& b) {
        double sum = 0;
        for (size_t i = 0; i < n; ++i) {
            const Vec3f d = b.color[i] - want[i];
            sum += double(d.x * d.x + d.y * d.y + d.z * d.z) / 3;
        }
        return std::sqrt(sum / double(n));
    };
    render::GuideBuffers noisy = g;
    for (size_t i = 0; i < n; ++i) {
        render::Sampler s(uint32_t(i), 1);
        const engine::Vec2f a = s.next2(), b = s.next2();
        const float r = 0.05f * std::sqrt(-2 * std::log(std::max(a.x, 1e-6f)));  // Box-Muller
        noisy.color[i] += Vec3f{r * std::cos(2 * render::kPi * a.y), r * std::sin(2 * render::kPi * a.y), 0.05f * (2 * b.x - 1) * 1.732f};
    }
    const double before = rmse(noisy);
    render::denoise(noisy, o);
    EXPECT_LT(rmse(noisy), 0.85 * before) << before;
}

TEST(RenderDenoiser, EightPixelsAtATimeGiveTheScalarPathsBits) {
    // The à-trous passes and the regression with AVX2 (where the CPU has it) and without: the
    // same arithmetic in the same order, so the same bits, on a frame whose width is no multiple
    // of eight, with uncovered pixels, creases, albedo steps and an odd normal power.
    const int w = 37, h = 29;
    const size_t n = size_t(w) * size_t(h);
    render::GuideBuffers g;
    g.width = w, g.height = h;
    g.color.resize(n), g.albedo.resize(n), g.surface.resize(n), g.normal.resize(n), g.depth.resize(n), g.coverage.resize(n),
        g.variance.resize(n), g.emission.assign(n, {});
    for (size_t i = 0; i < n; ++i) {
        render::Sampler s(uint32_t(i), 7);
        const engine::Vec2f a = s.next2(), b = s.next2(), c = s.next2(), d = s.next2();
        const float phi = 2 * render::kPi * a.x, tilt = 1.2f * a.y;
        g.normal[i] = {std::sin(tilt) * std::cos(phi), std::sin(tilt) * std::sin(phi), std::cos(tilt)};
        g.albedo[i] = b.x < 0.8f ? Vec3f{0.7f, 0.6f, 0.5f} : Vec3f{0.2f, 0.3f, 0.9f};
        g.surface[i] = {b.y, 0.f, 1.f};
        g.color[i] = Vec3f{0.4f + 0.5f * c.x, 0.3f + 0.4f * c.y, 0.2f + 0.6f * d.x};
        g.depth[i] = 2 + 0.3f * d.y;
        g.coverage[i] = (i % size_t(w)) < 3 || d.x < 0.1f ? 0.f : 1.f;
        g.variance[i] = 0.001f + 0.01f * c.x;
    }
    for (float power : {4.f, 3.f}) {
        render::DenoiseOptions o;
        o.regressionRadius = 2, o.regressionNormalPower = power;
        render::GuideBuffers wide = g, scalar = g;
        render::denoise(wide, o);
        o.vectorised = false;
        render::denoise(scalar, o);
        ASSERT_EQ(std::memcmp(wide.color.data(), scalar.color.data(), n * sizeof(Vec3f)), 0) << "normal power " << power;
        EXPECT_NE(std::memcmp(wide.color.data(), g.color.data(), n * sizeof(Vec3f)), 0);
    }
}

TEST(RenderDenoiser, TheRegressionLowersTheErrorOfARidgedSphere) {
    // A sphere with 24 ridges around it (a fin every few pixels at 64²): the à-trous filter's
    // normal stop keeps the ridges' faces apart, so each pixel keeps most of its own noise; the
    // regression pools them. Luminance RMSE against 512 samples, 10 spp, no edge samples.
    // Measured: à-trous alone 0.0379, with the regression 0.0286.
    engine::Material m;
    m.baseColorFactor = {0.8f, 0.8f, 0.8f, 1}, m.metallicFactor = 0, m.roughnessFactor = 0.5f;
    const engine::TriangleMesh ridged = test::displacedSphere(5, [](Vec3f p) { return 1 + 0.04f * std::sin(24 * std::atan2(p.z, p.x)); });
    const engine::Scene s = sceneOf(ridged, m);
    render::Renderer renderer(s);
    render::RenderOptions o;
    o.width = o.height = 64;
    o.samplesPerPixel = 10, o.silhouetteSampleFactor = 1;
    const render::CameraView cam = renderer.frame({0.3f, 0.5f, 1}, o);
    render::RenderOptions ref = o;
    ref.samplesPerPixel = 512, ref.denoise = false;
    const render::FloatImage want = renderer.render(cam, ref).image;
    auto error = [&](const render::RenderOptions& opt) {
        const render::FloatImage got = renderer.render(cam, opt).image;
        double sum = 0;
        size_t count = 0;
        for (size_t i = 0; i < size_t(o.width) * size_t(o.height); ++i) {
            if (want.rgba[4 * i + 3] < 1) continue;
            const double d = render::luminance({got.rgba[4 * i], got.rgba[4 * i + 1], got.rgba[4 * i + 2]}) -
                             render::luminance({want.rgba[4 * i], want.rgba[4 * i + 1], want.rgba[4 * i + 2]});
            sum += d * d, ++count;
        }
        return std::sqrt(sum / double(count));
    };
    render::RenderOptions atrous = o;
    atrous.denoiser.regressionRadius = 0;
    o.denoiser.regressionRadius = 2;
    const double without = error(atrous), with = error(o);
    std::printf("ridged sphere, luminance RMSE: à-trous %.4f, with the regression %.4f\n", without, with);
    EXPECT_LT(with, 0.9 * without);
}

TEST(RenderDeterminism, TheEdgeSamplesAndTheRegressionGiveTheSameBytesForOneAndTwoThreads) {
    // The 10-spp setting measured in render.hpp (off by default): the edge passes and the
    // regression must not depend on the thread count either; and they must change the image.
    const engine::Scene s = determinismScene();
    render::RenderOptions o;
    o.width = o.height = 48;
    o.samplesPerPixel = 10, o.silhouetteSampleFactor = 2.4f, o.edgeNormalDeg = 45, o.denoiser.regressionRadius = 2;
    const auto two = pngFrom(s, o);
    EXPECT_EQ(pngFrom(s, o, true), two);
    render::RenderOptions plain = o;
    plain.silhouetteSampleFactor = 1, plain.denoiser.regressionRadius = 0;
    EXPECT_NE(pngFrom(s, plain), two);
}
