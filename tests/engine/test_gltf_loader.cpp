// glTF / GLB loading: known answers on files built in code, and hostile inputs.
#include "gltf_builder.hpp"

#include "vantage/engine/core/error.hpp"
#include "vantage/engine/load/load.hpp"
#include "vantage/engine/mesh/prepare.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

using namespace vantage::engine;
using vantage::test::GltfBuilder;

namespace {

Scene loadBytes(const std::vector<uint8_t>& bytes, const char* name, MemoryFileSet files = {},
                const LoadLimits& limits = {}) {
    files.add(name, bytes);
    return loadScene(files, name, limits);
}

/// Runs `f`, expecting an Error with `code` whose message contains `needle`.
template <class F>
void expectError(F&& f, ErrorCode code, const std::string& needle) {
    try {
        f();
        ADD_FAILURE() << "no error; expected " << errorCodeName(code) << " containing '" << needle << "'";
    } catch (const Error& e) {
        EXPECT_EQ(e.code(), code) << e.what();
        EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
}

GltfBuilder quadModel() {
    GltfBuilder b;
    int mesh = b.addMesh(vantage::test::quadPrimitive(b));
    b.addNode("{\"mesh\":" + std::to_string(mesh) + "}");
    return b;
}

}  // namespace

TEST(GltfLoader, QuadLoadsFromGltfAndGlbAlike) {
    GltfBuilder b = quadModel();
    Scene a = loadBytes(b.gltf(), "q.gltf");
    Scene g = loadBytes(b.glb(), "q.glb");
    for (const Scene* s : {&a, &g}) {
        ASSERT_EQ(s->meshes.size(), 1u);
        EXPECT_EQ(s->storedTriangleCount(), 2u);
        EXPECT_EQ(s->instances.size(), 1u);
        ASSERT_EQ(s->materials.size(), 1u);  // the default material
        EXPECT_EQ(s->meshes[0].primitives[0].positions[2], (Vec3f{1, 1, 0}));
    }
    EXPECT_EQ(a.format, ModelFormat::Gltf);
    EXPECT_EQ(g.format, ModelFormat::Glb);
}

TEST(GltfLoader, StripsAndFansGiveNMinusTwoTriangles) {
    for (int mode : {5, 6}) {
        GltfBuilder b;
        int pos = b.addFloats({0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0, 0, 2, 0, 1, 2, 0}, "VEC3");
        b.addMesh("{\"attributes\":{\"POSITION\":" + std::to_string(pos) + "},\"mode\":" + std::to_string(mode) + "}");
        b.addNode("{\"mesh\":0}");
        Scene s = loadBytes(b.gltf(), "s.gltf");
        EXPECT_EQ(s.storedTriangleCount(), 4u) << "mode " << mode;
        if (mode == 5) {
            // Strip winding alternates so that every triangle faces +Z like the first.
            Surface surf = prepare(s);
            for (const auto& n : surf.normals) EXPECT_GT(n.z, 0.99f);
        }
    }
}

TEST(GltfLoader, PointsAndLinesAreSkippedWithAWarning) {
    GltfBuilder b;
    int pos = b.addFloats({0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3");
    b.addMesh("{\"attributes\":{\"POSITION\":" + std::to_string(pos) + "},\"mode\":0},{\"attributes\":{\"POSITION\":" +
              std::to_string(pos) + "},\"mode\":1},{\"attributes\":{\"POSITION\":" + std::to_string(pos) + "}}");
    b.addNode("{\"mesh\":0}");
    Scene s = loadBytes(b.gltf(), "p.gltf");
    EXPECT_EQ(s.primitiveCount(), 1u);
    EXPECT_EQ(s.storedTriangleCount(), 1u);
    EXPECT_EQ(s.warnings.size(), 2u);
}

TEST(GltfLoader, NodeTransformsComposeAndNegativeScaleFlipsWinding) {
    GltfBuilder b;
    int mesh = b.addMesh(vantage::test::quadPrimitive(b));
    int child = b.addNode("{\"mesh\":" + std::to_string(mesh) + ",\"translation\":[0,0,5]}", false);
    b.addNode("{\"children\":[" + std::to_string(child) + "],\"scale\":[-2,1,1]}");
    Scene s = loadBytes(b.gltf(), "t.gltf");
    ASSERT_EQ(s.instances.size(), 1u);
    EXPECT_TRUE(s.instances[0].flipsWinding);
    Vec3f p = transformPoint(s.instances[0].transform, {1, 1, 0});
    EXPECT_EQ(p, (Vec3f{-2, 1, 5}));
    // After the flip the quad still faces +Z (its front), as the original did.
    Surface surf = prepare(s);
    for (const auto& n : surf.normals) EXPECT_GT(n.z, 0.99f);
}

TEST(GltfLoader, MatrixNodesAndSharedMeshesKeepInstancing) {
    GltfBuilder b;
    int mesh = b.addMesh(vantage::test::quadPrimitive(b));
    b.addNode("{\"mesh\":0,\"matrix\":[1,0,0,0, 0,1,0,0, 0,0,1,0, 3,0,0,1]}");
    b.addNode("{\"mesh\":0}");
    Scene s = loadBytes(b.gltf(), "m.gltf");
    EXPECT_EQ(s.meshes.size(), 1u);
    EXPECT_EQ(s.instances.size(), 2u);
    EXPECT_EQ(s.worldTriangleCount(), 4u);
    EXPECT_EQ(transformPoint(s.instances[0].transform, {0, 0, 0}), (Vec3f{3, 0, 0}));
    Surface surf = prepare(s);
    EXPECT_EQ(surf.components.count, 2u);
    (void)mesh;
}

TEST(GltfLoader, SparseAccessorAndNormalizedAttributes) {
    GltfBuilder b;
    std::vector<float> base = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
    int baseView = b.addView(base.data(), base.size() * 4);
    std::vector<uint8_t> sparseIdx = {2, 0, 0, 0};
    std::vector<float> sparseVal = {5, 5, 5};
    int iv = b.addView(sparseIdx.data(), 4);
    int vv = b.addView(sparseVal.data(), 12);
    b.accessors.push_back("{\"bufferView\":" + std::to_string(baseView) +
                          ",\"componentType\":5126,\"count\":4,\"type\":\"VEC3\",\"sparse\":{\"count\":1,\"indices\":{"
                          "\"bufferView\":" + std::to_string(iv) + ",\"componentType\":5121},\"values\":{\"bufferView\":" +
                          std::to_string(vv) + "}}}");
    int pos = int(b.accessors.size() - 1);
    std::vector<uint8_t> uv = {0, 0, 255, 0, 255, 255, 0, 255};
    int uvView = b.addView(uv.data(), uv.size());
    int tex = b.addAccessor(uvView, 5121, 4, "VEC2", true);
    int idx = b.addIndices16({0, 1, 2, 0, 2, 3});
    b.addMesh("{\"attributes\":{\"POSITION\":" + std::to_string(pos) + ",\"TEXCOORD_0\":" + std::to_string(tex) +
              "},\"indices\":" + std::to_string(idx) + "}");
    b.addNode("{\"mesh\":0}");
    Scene s = loadBytes(b.glb(), "sp.glb");
    const auto& prim = s.meshes[0].primitives[0];
    EXPECT_EQ(prim.positions[2], (Vec3f{5, 5, 5}));
    EXPECT_EQ(prim.positions[1], (Vec3f{1, 0, 0}));
    ASSERT_EQ(prim.texcoords0.size(), 4u);
    EXPECT_FLOAT_EQ(prim.texcoords0[2].x, 1.f);
    EXPECT_FLOAT_EQ(prim.texcoords0[3].y, 1.f);
}

TEST(GltfLoader, GpuInstancingExpandsOneMeshManyTimes) {
    GltfBuilder b;
    int mesh = b.addMesh(vantage::test::quadPrimitive(b));
    int t = b.addFloats({0, 0, 0, 10, 0, 0, 20, 0, 0}, "VEC3");
    b.addNode("{\"mesh\":" + std::to_string(mesh) + ",\"extensions\":{\"EXT_mesh_gpu_instancing\":{\"attributes\":{"
              "\"TRANSLATION\":" + std::to_string(t) + "}}}}");
    b.extensionsRequired = "[\"EXT_mesh_gpu_instancing\"]";
    Scene s = loadBytes(b.gltf(), "i.gltf");
    EXPECT_EQ(s.meshes.size(), 1u);
    EXPECT_EQ(s.instances.size(), 3u);
    EXPECT_EQ(transformPoint(s.instances[2].transform, {0, 0, 0}), (Vec3f{20, 0, 0}));
}

TEST(GltfLoader, MaterialsTexturesAndTextureTransform) {
    GltfBuilder b;
    int mesh = b.addMesh(vantage::test::quadPrimitive(b, ",\"material\":0"));
    b.addNode("{\"mesh\":" + std::to_string(mesh) + "}");
    b.images.push_back("{\"uri\":\"data:image/png;base64," + vantage::test::base64(vantage::test::tinyPng()) + "\"}");
    b.samplers.push_back("{\"wrapS\":33071,\"magFilter\":9728,\"minFilter\":9729}");
    b.textures.push_back("{\"source\":0,\"sampler\":0}");
    b.materials.push_back(
        "{\"pbrMetallicRoughness\":{\"baseColorFactor\":[0.5,0.25,1,1],\"metallicFactor\":0.2,\"roughnessFactor\":0.7,"
        "\"baseColorTexture\":{\"index\":0,\"extensions\":{\"KHR_texture_transform\":{\"offset\":[0.5,0],\"scale\":[2,2],"
        "\"rotation\":1.5}}}},\"emissiveFactor\":[1,0,0],\"extensions\":{\"KHR_materials_emissive_strength\":{"
        "\"emissiveStrength\":4}},\"alphaMode\":\"MASK\",\"alphaCutoff\":0.3,\"doubleSided\":true}");
    Scene s = loadBytes(b.gltf(), "mat.gltf");
    ASSERT_EQ(s.images.size(), 1u);
    EXPECT_EQ(s.images[0].width, 2);
    EXPECT_EQ(s.images[0].channels, 4);
    EXPECT_EQ(s.images[0].pixels[0], 255);  // red first pixel
    EXPECT_EQ(s.images[0].pixels[1], 0);
    ASSERT_EQ(s.textures.size(), 1u);
    EXPECT_EQ(s.textures[0].sampler.wrapS, Wrap::ClampToEdge);
    EXPECT_EQ(s.textures[0].sampler.magFilter, Filter::Nearest);
    EXPECT_FALSE(s.textures[0].sampler.mipmaps);
    const Material& m = s.materials[0];
    EXPECT_FLOAT_EQ(m.baseColorFactor.y, 0.25f);
    EXPECT_FLOAT_EQ(m.metallicFactor, 0.2f);
    EXPECT_FLOAT_EQ(m.roughnessFactor, 0.7f);
    EXPECT_EQ(m.baseColorTexture.texture, 0);
    EXPECT_FLOAT_EQ(m.baseColorTexture.transform.offset.x, 0.5f);
    EXPECT_FLOAT_EQ(m.baseColorTexture.transform.scale.y, 2.f);
    EXPECT_FLOAT_EQ(m.baseColorTexture.transform.rotation, 1.5f);
    EXPECT_FLOAT_EQ(m.emissiveStrength, 4.f);
    EXPECT_EQ(m.alphaMode, AlphaMode::Mask);
    EXPECT_FLOAT_EQ(m.alphaCutoff, 0.3f);
    EXPECT_TRUE(m.doubleSided);
}

TEST(GltfLoader, ExternalFilesComeOnlyFromTheFileSet) {
    GltfBuilder b = quadModel();
    b.bufferUri = "data/quad%20buffer.bin";
    MemoryFileSet files;
    files.add("models/data/quad buffer.bin", b.bin);
    files.add("models/q.gltf", b.gltf());
    Scene s = loadScene(files, "models/q.gltf");
    EXPECT_EQ(s.storedTriangleCount(), 2u);
}

// ---------------------------------------------------------------------------------------------
// Hostile inputs: each is a typed error with a message, never a read outside the upload.

TEST(GltfHostile, ReferencesOutsideTheUploadAreRefusedByName) {
    for (std::string uri : {"../secret.bin", "sub/../../secret.bin", "/etc/passwd", "file:///etc/passwd",
                            "http://example.com/a.bin", "C:\\Windows\\a.bin", "..\\secret.bin", "missing.bin"}) {
        GltfBuilder b = quadModel();
        b.bufferUri = uri;
        MemoryFileSet files;
        files.add("secret.bin", b.bin);  // present in the set, but outside the model's folder
        files.add("dir/q.gltf", b.gltf());
        expectError([&] { loadScene(files, "dir/q.gltf"); }, ErrorCode::InvalidInput, uri);
    }
}

TEST(GltfHostile, ImageReferencesOutsideTheUploadAreRefused) {
    GltfBuilder b = quadModel();
    b.images.push_back("{\"uri\":\"../../etc/secret.png\"}");
    expectError([&] { loadBytes(b.gltf(), "i.gltf"); }, ErrorCode::InvalidInput, "../../etc/secret.png");
}

TEST(GltfHostile, AccessorBeyondItsBufferView) {
    GltfBuilder b = quadModel();
    b.accessors[0] = "{\"bufferView\":0,\"componentType\":5126,\"count\":5,\"type\":\"VEC3\"}";
    expectError([&] { loadBytes(b.glb(), "a.glb"); }, ErrorCode::InvalidInput, "exceed their buffer view");
    b.accessors[0] = "{\"bufferView\":0,\"componentType\":5126,\"count\":4,\"type\":\"VEC3\",\"byteOffset\":4}";
    expectError([&] { loadBytes(b.glb(), "a.glb"); }, ErrorCode::InvalidInput, "exceed their buffer view");
}

TEST(GltfHostile, BufferViewBeyondItsBuffer) {
    GltfBuilder b = quadModel();
    b.bufferViews[0] = "{\"buffer\":0,\"byteOffset\":16,\"byteLength\":1000}";
    expectError([&] { loadBytes(b.glb(), "v.glb"); }, ErrorCode::InvalidInput, "exceeds buffer 0");
    b.bufferViews[0] = "{\"buffer\":3,\"byteOffset\":0,\"byteLength\":48}";
    expectError([&] { loadBytes(b.glb(), "v.glb"); }, ErrorCode::InvalidInput, "buffer 3");
}

TEST(GltfHostile, ImageBufferViewBeyondItsBuffer) {
    GltfBuilder b = quadModel();
    b.bufferViews.push_back("{\"buffer\":0,\"byteOffset\":40,\"byteLength\":100000}");
    b.images.push_back("{\"bufferView\":2,\"mimeType\":\"image/png\"}");
    expectError([&] { loadBytes(b.glb(), "iv.glb"); }, ErrorCode::InvalidInput, "exceeds its buffer");
}

TEST(GltfHostile, IndexOutOfRange) {
    GltfBuilder b;
    int pos = b.addFloats({0, 0, 0, 1, 0, 0, 1, 1, 0}, "VEC3");
    int idx = b.addIndices16({0, 1, 7});
    b.addMesh("{\"attributes\":{\"POSITION\":" + std::to_string(pos) + "},\"indices\":" + std::to_string(idx) + "}");
    b.addNode("{\"mesh\":0}");
    expectError([&] { loadBytes(b.glb(), "x.glb"); }, ErrorCode::InvalidInput, "index 7 is out of range");
}

TEST(GltfHostile, CountsThatWouldOverflow) {
    GltfBuilder b = quadModel();
    b.accessors[0] = "{\"bufferView\":0,\"componentType\":5126,\"count\":4611686018427387904,\"type\":\"VEC3\"}";
    try {
        loadBytes(b.glb(), "o.glb");
        ADD_FAILURE() << "no error";
    } catch (const Error& e) {
        EXPECT_TRUE(e.code() == ErrorCode::TooLarge || e.code() == ErrorCode::InvalidInput) << e.what();
    }
    b.accessors[0] = "{\"bufferView\":0,\"componentType\":5126,\"count\":4,\"type\":\"VEC3\"}";
    b.bufferViews[0] = "{\"buffer\":0,\"byteOffset\":18446744073709551600,\"byteLength\":48}";
    EXPECT_THROW(loadBytes(b.glb(), "o.glb"), Error);
}

TEST(GltfHostile, LimitsAreCheckedBeforeAllocating) {
    GltfBuilder b = quadModel();
    LoadLimits limits;
    limits.maxVertices = 3;
    expectError([&] { loadBytes(b.glb(), "l.glb", {}, limits); }, ErrorCode::TooLarge, "limit");
    limits = {};
    limits.maxTriangles = 1;
    expectError([&] { loadBytes(b.glb(), "l.glb", {}, limits); }, ErrorCode::TooLarge, "limit");
    limits = {};
    limits.maxUploadBytes = 10;
    expectError([&] { loadBytes(b.glb(), "l.glb", {}, limits); }, ErrorCode::TooLarge, "bytes");
}

TEST(GltfHostile, TruncatedGlb) {
    auto glb = quadModel().glb();
    for (size_t n : {size_t(0), size_t(3), size_t(11), size_t(12), size_t(19), glb.size() / 2, glb.size() - 1}) {
        std::vector<uint8_t> cut(glb.begin(), glb.begin() + std::ptrdiff_t(n));
        if (n < 4) cut.insert(cut.begin(), {'g', 'l', 'T', 'F'}), cut.resize(n < 4 ? 4 : n);
        EXPECT_THROW(loadBytes(cut, "t.glb"), Error) << n;
    }
}

TEST(GltfHostile, GlbChunkLengthsThatLie) {
    auto glb = quadModel().glb();
    auto lie = [&](size_t at, uint32_t value) {
        auto copy = glb;
        std::memcpy(copy.data() + at, &value, 4);
        return copy;
    };
    expectError([&] { loadBytes(lie(8, 0xFFFFFFF0u), "c.glb"); }, ErrorCode::InvalidInput, "exceeds the file size");
    expectError([&] { loadBytes(lie(12, 0xFFFFFFF0u), "c.glb"); }, ErrorCode::InvalidInput, "JSON chunk length");
    uint32_t jsonLen;
    std::memcpy(&jsonLen, glb.data() + 12, 4);
    expectError([&] { loadBytes(lie(20 + jsonLen, 0x7FFFFFF0u), "c.glb"); }, ErrorCode::InvalidInput, "BIN chunk length");
    expectError([&] { loadBytes(lie(4, 1), "c.glb"); }, ErrorCode::Unsupported, "version");
}

TEST(GltfHostile, InvalidJson) {
    for (std::string text : {"{", "{\"asset\":", "[1,2,3]", "{\"asset\":{\"version\":\"2.0\"},\"meshes\":[{]}", "\x01\x02{"}) {
        std::vector<uint8_t> bytes(text.begin(), text.end());
        EXPECT_THROW(loadBytes(bytes, "j.gltf"), Error) << text;
    }
}

TEST(GltfHostile, NodeCycles) {
    GltfBuilder b = quadModel();
    b.nodes = {"{\"mesh\":0,\"children\":[1]}", "{\"children\":[0]}"};
    b.scenes = "[{\"nodes\":[0]}]";
    expectError([&] { loadBytes(b.gltf(), "c.gltf"); }, ErrorCode::InvalidInput, "cycle");
    b.nodes = {"{\"mesh\":0,\"children\":[0]}"};
    expectError([&] { loadBytes(b.gltf(), "c.gltf"); }, ErrorCode::InvalidInput, "cycle");
    b.nodes = {"{\"children\":[2]}", "{\"children\":[2]}", "{\"mesh\":0}"};
    b.scenes = "[{\"nodes\":[0,1]}]";
    expectError([&] { loadBytes(b.gltf(), "c.gltf"); }, ErrorCode::InvalidInput, "more than one parent");
}

TEST(GltfHostile, DeepHierarchyIsBounded) {
    GltfBuilder b = quadModel();
    b.nodes.clear();
    for (int i = 0; i < 300; ++i) b.nodes.push_back("{\"children\":[" + std::to_string(i + 1) + "]}");
    b.nodes.push_back("{\"mesh\":0}");
    b.scenes = "[{\"nodes\":[0]}]";
    expectError([&] { loadBytes(b.gltf(), "d.gltf"); }, ErrorCode::TooLarge, "deeper");
}

TEST(GltfHostile, HugeImageHeaderIsRefusedBeforeDecoding) {
    GltfBuilder b = quadModel();
    b.images.push_back("{\"uri\":\"data:image/png;base64," + vantage::test::base64(vantage::test::pngHeader(30000, 30000)) +
                       "\"}");
    b.textures.push_back("{\"source\":0}");
    expectError([&] { loadBytes(b.gltf(), "h.gltf"); }, ErrorCode::TooLarge, "30000 x 30000");
}

TEST(GltfHostile, UnsupportedRequiredExtensionIsNamed) {
    GltfBuilder b = quadModel();
    b.extensionsRequired = "[\"KHR_materials_volume_of_doom\"]";
    expectError([&] { loadBytes(b.gltf(), "e.gltf"); }, ErrorCode::Unsupported, "KHR_materials_volume_of_doom");
}

TEST(GltfHostile, BrokenTextureIsAWarningNotAFailure) {
    GltfBuilder b = quadModel();
    b.images.push_back("{\"uri\":\"data:image/png;base64,iVBORw0KGgoAAAA=\"}");
    b.textures.push_back("{\"source\":0}");
    Scene s = loadBytes(b.gltf(), "w.gltf");
    EXPECT_EQ(s.textures[0].image, -1);
    EXPECT_FALSE(s.warnings.empty());
}

TEST(GltfHostile, DeepJsonNestingIsRefusedNotAStackOverflow) {
    auto nested = [](size_t depth) {
        std::string j = "{\"asset\":{\"version\":\"2.0\"},\"extras\":" + std::string(depth, '[') + std::string(depth, ']') + "}";
        return std::vector<uint8_t>(j.begin(), j.end());
    };
    expectError([&] { loadBytes(nested(300000), "n.gltf"); }, ErrorCode::InvalidInput, "nested deeper");
    Scene s = loadBytes(nested(100), "n.gltf");  // legitimate depth still loads
    EXPECT_EQ(s.storedTriangleCount(), 0u);
}
