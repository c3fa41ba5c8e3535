// OBJ (+MTL) loading: known answers on files written in the test, and hostile inputs.
#include "gltf_builder.hpp"

#include "vantage/engine/core/error.hpp"
#include "vantage/engine/load/load.hpp"
#include "vantage/engine/mesh/prepare.hpp"

#include <gtest/gtest.h>

using namespace vantage::engine;

namespace {

Scene loadObjText(const std::string& obj, MemoryFileSet files = {}) {
    files.add("m.obj", obj);
    return loadScene(files, "m.obj");
}

double surfaceArea(const Surface& s) {
    double a = 0;
    for (const auto& t : s.mesh.triangles)
        a += 0.5 * length(cross(s.mesh.positions[t[1]] - s.mesh.positions[t[0]], s.mesh.positions[t[2]] - s.mesh.positions[t[0]]));
    return a;
}

}  // namespace

TEST(ObjLoader, QuadsAndNegativeIndices) {
    Scene s = loadObjText("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf -4 -3 -2 -1\n");
    EXPECT_EQ(s.storedTriangleCount(), 2u);
    EXPECT_NEAR(surfaceArea(prepare(s)), 1.0, 1e-6);
}

TEST(ObjLoader, ConcavePolygonIsTriangulatedInsideItsOutline) {
    // An L-shaped hexagon of area 3, and the same in a tilted plane: a fan would cover area
    // outside the outline (and overlap), ear clipping covers exactly the L.
    Scene s = loadObjText("v 0 0 0\nv 2 0 0\nv 2 1 0\nv 1 1 0\nv 1 2 0\nv 0 2 0\nf 4 5 6 1 2 3\n");
    EXPECT_EQ(s.storedTriangleCount(), 4u);
    EXPECT_NEAR(surfaceArea(prepare(s)), 3.0, 1e-5);
    Scene tilted = loadObjText("v 0 0 0\nv 2 0 0\nv 2 1 1\nv 1 1 1\nv 1 2 2\nv 0 2 2\nf 4 5 6 1 2 3\n");
    EXPECT_NEAR(surfaceArea(prepare(tilted)), 3.0 * std::sqrt(2.0), 1e-4);
}

TEST(ObjLoader, GroupsTexcoordsNormalsAndMaterials) {
    MemoryFileSet files;
    files.add("m.mtl",
              "newmtl red\nKd 1 0 0\nNs 100\nd 0.5\nmap_Kd tex\\red.png\n"
              "newmtl metal\nKd 0.5 0.5 0.5\nPr 0.25\nPm 1\nKe 2 0 0\nnorm missing_normal.png\n");
    files.add("tex/red.png", vantage::test::tinyPng());
    Scene s = loadObjText(
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\n"
        "g a\nusemtl red\nf 1/1/1 2/2/1 3/3/1\ng b\nusemtl metal\nf 1//1 3//1 4//1\n",
        files);
    ASSERT_EQ(s.materials.size(), 2u);
    EXPECT_EQ(s.primitiveCount(), 2u);
    const Material& red = s.materials[0];
    EXPECT_FLOAT_EQ(red.baseColorFactor.x, 1.f);
    EXPECT_FLOAT_EQ(red.baseColorFactor.w, 0.5f);
    EXPECT_EQ(red.alphaMode, AlphaMode::Blend);
    EXPECT_FLOAT_EQ(red.metallicFactor, 0.f);
    EXPECT_NEAR(red.roughnessFactor, std::pow(2.0 / 102.0, 0.25), 1e-5);
    ASSERT_TRUE(red.baseColorTexture.present());  // found through the backslash path
    EXPECT_EQ(s.images[size_t(s.textures[size_t(red.baseColorTexture.texture)].image)].width, 2);
    const Material& metal = s.materials[1];
    EXPECT_FLOAT_EQ(metal.roughnessFactor, 0.25f);
    EXPECT_FLOAT_EQ(metal.metallicFactor, 1.f);
    EXPECT_FLOAT_EQ(metal.emissiveStrength, 2.f);
    EXPECT_FALSE(metal.normalTexture.present());  // not supplied: a warning
    bool warned = false;
    for (const auto& w : s.warnings) warned |= w.find("missing_normal.png") != std::string::npos;
    EXPECT_TRUE(warned);
    const auto& prim = s.meshes[0].primitives[0];
    ASSERT_EQ(prim.texcoords0.size(), prim.positions.size());
    EXPECT_FLOAT_EQ(prim.texcoords0[2].y, 0.f);  // v flipped to glTF's top-left origin
    ASSERT_EQ(prim.normals.size(), prim.positions.size());
}

TEST(ObjLoader, MissingMtlIsAWarningAndADefaultMaterial) {
    Scene s = loadObjText("mtllib nothere.mtl\nusemtl x\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    EXPECT_EQ(s.storedTriangleCount(), 1u);
    ASSERT_EQ(s.materials.size(), 1u);
    EXPECT_EQ(s.materials[0].name, "default");
    EXPECT_FALSE(s.warnings.empty());
}

TEST(ObjLoader, MtlOutsideTheUploadIsNotRead) {
    MemoryFileSet files;
    files.add("secret.mtl", "newmtl x\nKd 1 0 0\n");
    files.add("d/m.obj", "mtllib ../secret.mtl\nusemtl x\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    Scene s = loadScene(files, "d/m.obj");
    EXPECT_EQ(s.materials[0].name, "default");
}

TEST(ObjHostile, FaceIndexOutOfRange) {
    for (std::string f : {"f 1 2 9\n", "f 1 2 -9\n", "f 1/5 2/1 3/1\n", "f 1//4 2//1 3//1\n"}) {
        try {
            loadObjText("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n" + f);
            ADD_FAILURE() << "no error for " << f;
        } catch (const Error& e) {
            EXPECT_EQ(e.code(), ErrorCode::InvalidInput) << e.what();
            EXPECT_NE(std::string(e.what()).find("out of range"), std::string::npos) << e.what();
        }
    }
}

TEST(ObjHostile, GarbageIsNotACrash) {
    for (std::string text : std::vector<std::string>{"", "f\n", "v nan nan nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "v 1e999 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
                             std::string("v 0 0 0\0\xff\xfe f 1 1 1\n", 20), "f 2147483647 -2147483647 0\n"}) {
        try {
            Scene s = loadObjText(text);
            (void)s;
        } catch (const Error&) {
        }
    }
}

TEST(ObjLoader, IndicesPast32BitsAreErrorsNamingTheLine) {
    const std::string v = "v 0 0 0\nv 1 0 0\nv 1 1 0\n";
    for (const char* face : {"f 1 2 9223372036854775808\n", "f 1 2 2147483648\n", "f 1/1 2/2 -99999999999/3\n", "f 1 2 3x\n"}) {
        try {
            loadObjText(v + face);
            ADD_FAILURE() << face << " was accepted";
        } catch (const Error& e) {
            EXPECT_EQ(e.code(), ErrorCode::InvalidInput) << face;
            EXPECT_NE(std::string(e.what()).find("line 4"), std::string::npos) << e.what();
        }
    }
    // The largest 32-bit index is read (and then out of range, as any other); other keywords
    // that start with f pass.
    EXPECT_THROW(loadObjText(v + "f 1 2 2147483647\n"), Error);
    EXPECT_EQ(loadObjText(v + "f 1 2 3\nfoo 1\n").worldTriangleCount(), 1u);
    EXPECT_EQ(loadObjText(v + "f 1 2 0003\n").worldTriangleCount(), 1u);
}
