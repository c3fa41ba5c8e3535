// KHR_draco_mesh_compression and EXT_meshopt_compression: files compressed in the test with the
// libraries' own encoders load to the geometry that went in.
#include "gltf_builder.hpp"

#include "vantage/engine/core/error.hpp"
#include "vantage/engine/load/load.hpp"
#include "vantage/engine/mesh/prepare.hpp"

#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/triangle_soup_mesh_builder.h>
#include <dlfcn.h>
#include <gtest/gtest.h>
#include <meshoptimizer.h>

using namespace vantage::engine;
using vantage::test::GltfBuilder;

namespace {

const std::vector<float> kCube = {-.5f, -.5f, -.5f, .5f, -.5f, -.5f, .5f, .5f, -.5f, -.5f, .5f, -.5f,
                                  -.5f, -.5f, .5f,  .5f, -.5f, .5f,  .5f, .5f, .5f,  -.5f, .5f, .5f};
const std::vector<uint32_t> kCubeTriangles = {0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4,
                                              2, 3, 7, 2, 7, 6, 1, 2, 6, 1, 6, 5, 0, 4, 7, 0, 7, 3};

double area(const Surface& s) {
    double a = 0;
    for (const auto& t : s.mesh.triangles)
        a += 0.5 * length(cross(s.mesh.positions[t[1]] - s.mesh.positions[t[0]], s.mesh.positions[t[2]] - s.mesh.positions[t[0]]));
    return a;
}

Scene load(const std::vector<uint8_t>& bytes, const char* name) {
    MemoryFileSet files;
    files.add(name, bytes);
    return loadScene(files, name);
}

/// The cube with both of its views meshopt-compressed into buffer 0 and a data-less fallback.
GltfBuilder meshoptCube() {
    GltfBuilder b;
    std::vector<uint8_t> vtx(meshopt_encodeVertexBufferBound(8, 12));
    vtx.resize(meshopt_encodeVertexBuffer(vtx.data(), vtx.size(), kCube.data(), 8, 12));
    std::vector<uint16_t> idx16(kCubeTriangles.begin(), kCubeTriangles.end());
    std::vector<uint8_t> ib(meshopt_encodeIndexBufferBound(36, 8));
    ib.resize(meshopt_encodeIndexBuffer(ib.data(), ib.size(), kCubeTriangles.data(), 36));
    b.addView(vtx.data(), vtx.size());
    size_t vOffset = 0, iOffset = (vtx.size() + 3) & ~size_t(3);
    b.addView(ib.data(), ib.size());
    b.bufferViews = {
        "{\"buffer\":1,\"byteLength\":96,\"byteStride\":12,\"extensions\":{\"EXT_meshopt_compression\":{\"buffer\":0,"
        "\"byteOffset\":" + std::to_string(vOffset) + ",\"byteLength\":" + std::to_string(vtx.size()) +
            ",\"byteStride\":12,\"count\":8,\"mode\":\"ATTRIBUTES\"}}}",
        "{\"buffer\":1,\"byteOffset\":96,\"byteLength\":72,\"extensions\":{\"EXT_meshopt_compression\":{\"buffer\":0,"
        "\"byteOffset\":" + std::to_string(iOffset) + ",\"byteLength\":" + std::to_string(ib.size()) +
            ",\"byteStride\":2,\"count\":36,\"mode\":\"TRIANGLES\"}}}"};
    b.extraBuffers = {"{\"byteLength\":168,\"extensions\":{\"EXT_meshopt_compression\":{\"fallback\":true}}}"};
    b.addAccessor(0, 5126, 8, "VEC3");
    b.addAccessor(1, 5123, 36, "SCALAR");
    b.addMesh("{\"attributes\":{\"POSITION\":0},\"indices\":1}");
    b.addNode("{\"mesh\":0}");
    b.extensionsRequired = "[\"EXT_meshopt_compression\"]";
    return b;
}

std::vector<uint8_t> dracoCube(int quantizationBits, size_t& points) {
    draco::TriangleSoupMeshBuilder mb;
    mb.Start(12);
    int pos = mb.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
    for (int f = 0; f < 12; ++f)
        mb.SetAttributeValuesForFace(pos, draco::FaceIndex(f), &kCube[3 * kCubeTriangles[3 * f]],
                                     &kCube[3 * kCubeTriangles[3 * f + 1]], &kCube[3 * kCubeTriangles[3 * f + 2]]);
    auto mesh = mb.Finalize();
    draco::Encoder enc;
    enc.SetAttributeQuantization(draco::GeometryAttribute::POSITION, quantizationBits);
    draco::EncoderBuffer out;
    EXPECT_TRUE(enc.EncodeMeshToBuffer(*mesh, &out).ok());
    std::vector<uint8_t> bytes(out.data(), out.data() + out.size());
    // The glTF writer declares the decoded point count in the accessor.
    draco::DecoderBuffer in;
    in.Init(out.data(), out.size());
    draco::Decoder dec;
    points = dec.DecodeMeshFromBuffer(&in).value()->num_points();
    return bytes;
}

GltfBuilder dracoModel(const std::vector<uint8_t>& compressed, size_t declaredPoints) {
    GltfBuilder b;
    b.addView(compressed.data(), compressed.size());
    b.accessors.push_back("{\"componentType\":5126,\"count\":" + std::to_string(declaredPoints) + ",\"type\":\"VEC3\"}");
    b.accessors.push_back("{\"componentType\":5125,\"count\":36,\"type\":\"SCALAR\"}");
    b.addMesh("{\"attributes\":{\"POSITION\":0},\"indices\":1,\"extensions\":{\"KHR_draco_mesh_compression\":{"
              "\"bufferView\":0,\"attributes\":{\"POSITION\":0}}}}");
    b.addNode("{\"mesh\":0}");
    b.extensionsRequired = "[\"KHR_draco_mesh_compression\"]";
    return b;
}

}  // namespace

TEST(Meshopt, CompressedViewsDecodeToTheOriginalCube) {
    GltfBuilder b = meshoptCube();
    for (const auto& [bytes, name] : {std::pair{b.glb(), "c.glb"}, std::pair{b.gltf(), "c.gltf"}}) {
        SCOPED_TRACE(name);
        Scene s = load(bytes, name);
        ASSERT_EQ(s.storedTriangleCount(), 12u);
        const auto& prim = s.meshes[0].primitives[0];
        for (size_t v = 0; v < 8; ++v) EXPECT_EQ(prim.positions[v], (Vec3f{kCube[3 * v], kCube[3 * v + 1], kCube[3 * v + 2]}));
        EXPECT_NEAR(area(prepare(s)), 6.0, 1e-5);
    }
}

TEST(Meshopt, CorruptStreamIsInvalidInput) {
    GltfBuilder b = meshoptCube();
    for (size_t i = 1; i < 40 && i < b.bin.size(); ++i) b.bin[i] ^= 0x5A;
    EXPECT_THROW(load(b.glb(), "x.glb"), Error);
}

TEST(Draco, CompressedCubeDecodesWithinQuantisation) {
    size_t points = 0;
    auto compressed = dracoCube(16, points);
    Scene s = load(dracoModel(compressed, points).glb(), "d.glb");
    ASSERT_EQ(s.storedTriangleCount(), 12u);
    Surface surf = prepare(s);
    EXPECT_NEAR(area(surf), 6.0, 1e-3);
    EXPECT_NEAR(surf.bounds.min.x, -0.5f, 1e-4);
    EXPECT_NEAR(surf.bounds.max.y, 0.5f, 1e-4);
    EXPECT_EQ(surf.components.count, 1u);
}

TEST(Draco, DeclaredCountMismatchAndCorruptDataAreRefused) {
    size_t points = 0;
    auto compressed = dracoCube(14, points);
    EXPECT_THROW(load(dracoModel(compressed, points + 5).glb(), "d.glb"), Error);
    auto broken = compressed;
    for (size_t i = 8; i < broken.size(); ++i) broken[i] = uint8_t(broken[i] * 31 + 7);
    EXPECT_THROW(load(dracoModel(broken, points).glb(), "d.glb"), Error);
    broken.resize(10);
    EXPECT_THROW(load(dracoModel(broken, points).glb(), "d.glb"), Error);
}

TEST(LinkOrder, TinygltfResolvesIntoLibtinygltfNotDracosCopy) {
    // libdraco.so exports its own older tinygltf; the engine must bind to the real one
    // (DEPENDENCIES.md, trap 3).
    void* sym = dlsym(RTLD_DEFAULT,
                      "_ZN8tinygltf8TinyGLTF20LoadBinaryFromMemoryEPNS_5ModelEPNSt7__cxx1112basic_stringIcSt11char_"
                      "traitsIcESaIcEEES9_PKhjRKS8_j");
    ASSERT_NE(sym, nullptr);
    Dl_info info{};
    ASSERT_NE(dladdr(sym, &info), 0);
    EXPECT_NE(std::string(info.dli_fname).find("libtinygltf"), std::string::npos) << info.dli_fname;
}
