// STL, PLY, OFF and 3MF: the same cube in every format and encoding gives the same welded mesh;
// colours arrive; detection by content; hostile inputs are clear errors.
#include "format_writers.hpp"

#include "vantage/engine/core/error.hpp"
#include "vantage/engine/load/load.hpp"
#include "vantage/engine/mesh/prepare.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

using namespace vantage::engine;
using namespace vantage::test;

namespace {

Scene loadNamed(const std::string& name, const std::string& bytes, const LoadLimits& limits = {}) {
    MemoryFileSet files;
    files.add(name, bytes);
    return loadScene(files, name, limits);
}

ErrorCode errorOf(const std::string& name, const std::string& bytes, std::string* message = nullptr,
                  const LoadLimits& limits = {}) {
    try {
        Scene s = loadNamed(name, bytes, limits);
        prepare(s);
    } catch (const Error& e) {
        if (message) *message = e.what();
        return e.code();
    }
    ADD_FAILURE() << name << " loaded without an error";
    return ErrorCode::Internal;
}

void expectUnitCube(const Scene& s, ModelFormat format) {
    EXPECT_EQ(s.format, format);
    Surface surf = prepare(s);
    EXPECT_EQ(surf.mesh.positions.size(), 8u);
    EXPECT_EQ(surf.mesh.triangles.size(), 12u);
    EXPECT_EQ(surf.components.count, 1u);
    EXPECT_EQ(surf.bounds.min, (Vec3f{0, 0, 0}));
    EXPECT_EQ(surf.bounds.max, (Vec3f{1, 1, 1}));
    // Outward winding: the signed volume of a closed outward surface is positive (1 for the cube).
    double volume = 0;
    for (auto t : surf.mesh.triangles) {
        Vec3f a = surf.mesh.positions[t[0]], b = surf.mesh.positions[t[1]], c = surf.mesh.positions[t[2]];
        volume += dot(a, cross(b, c)) / 6.0;
    }
    EXPECT_NEAR(volume, 1.0, 1e-6);
}

std::string withFloat(std::string bytes, size_t offset, float v) {
    std::memcpy(bytes.data() + offset, &v, 4);
    return bytes;
}

}  // namespace

TEST(Formats, TheCubeIsTheSameWeldedMeshInEveryFormat) {
    expectUnitCube(loadNamed("a.stl", asciiStlCube()), ModelFormat::Stl);
    expectUnitCube(loadNamed("b.stl", binaryStlCube()), ModelFormat::Stl);
    expectUnitCube(loadNamed("c.ply", plyCube(PlyEncoding::Ascii)), ModelFormat::Ply);
    expectUnitCube(loadNamed("d.ply", plyCube(PlyEncoding::BinaryLittle)), ModelFormat::Ply);
    expectUnitCube(loadNamed("e.ply", plyCube(PlyEncoding::BinaryBig)), ModelFormat::Ply);
    expectUnitCube(loadNamed("f.ply", plyCube(PlyEncoding::BinaryBig, true)), ModelFormat::Ply);
    expectUnitCube(loadNamed("g.off", offCube()), ModelFormat::Off);
    // Triangle strips: restarts, joins by repeated corners, the winding alternating along each.
    expectUnitCube(loadNamed("h.ply", plyStripCube(PlyEncoding::Ascii)), ModelFormat::Ply);
    expectUnitCube(loadNamed("i.ply", plyStripCube(PlyEncoding::BinaryLittle)), ModelFormat::Ply);
    expectUnitCube(loadNamed("j.ply", plyStripCube(PlyEncoding::BinaryBig)), ModelFormat::Ply);
}

TEST(Formats, PlyAndOffKeepTheirSharedVerticesAndQuads) {
    for (const std::string& bytes : {plyCube(PlyEncoding::Ascii), plyCube(PlyEncoding::BinaryLittle), offCube()}) {
        Scene s = loadNamed("m", bytes);
        ASSERT_EQ(s.meshes.size(), 1u);
        EXPECT_EQ(s.storedVertexCount(), 8u);
        EXPECT_EQ(s.storedTriangleCount(), 12u);  // six quads through the triangulation
        EXPECT_TRUE(s.warnings.empty()) << s.warnings.front();
    }
}

TEST(Formats, DetectionIsByContentBeforeTheName) {
    auto detect = [](const std::string& name, const std::string& bytes) {
        return detectFormat(name, std::span(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()));
    };
    EXPECT_EQ(detect("x.obj", plyCube(PlyEncoding::BinaryLittle)), ModelFormat::Ply);
    EXPECT_EQ(detect("model", offCube()), ModelFormat::Off);
    EXPECT_EQ(detect("model.bin", binaryStlCube(0, "solid but binary")), ModelFormat::Stl);
    EXPECT_EQ(detect("model", writeZip(threeMfPackage(threeMfCubeModel()))), ModelFormat::ThreeMf);
    EXPECT_EQ(detect("model.txt", asciiStlCube()), ModelFormat::Stl);  // "solid", after the name says nothing
    EXPECT_EQ(detect("MODEL.STL", "garbage"), ModelFormat::Stl);        // by name, any case
    EXPECT_EQ(detect("m.3MF", "PK"), ModelFormat::ThreeMf);
    EXPECT_EQ(detect("m.off", "# comment\n  COFF 3 1 0\n"), ModelFormat::Off);
    EXPECT_EQ(detect("m", "OFF8 6 12\n"), ModelFormat::Off);
    EXPECT_EQ(detect("m", "garbage"), std::nullopt);
}

TEST(Formats, BinaryStlStartingWithSolidIsReadAsBinaryWithAWarning) {
    Scene s = loadNamed("m.stl", binaryStlCube(0, "solid cube exported as binary"));
    expectUnitCube(s, ModelFormat::Stl);
    ASSERT_FALSE(s.warnings.empty());
    EXPECT_NE(s.warnings[0].find("'solid'"), std::string::npos);
}

TEST(Formats, StlFacetColoursInBothConventions) {
    // VisCAM / SolidView: bit 15 = has colour, red in bits 10-14.
    Scene vis = loadNamed("m.stl", binaryStlCube(0x8000 | (31 << 10)));
    const Primitive& p = vis.meshes[0].primitives[0];
    ASSERT_EQ(p.colors.size(), p.positions.size());
    EXPECT_FLOAT_EQ(p.colors[0].x, 1.f);
    EXPECT_FLOAT_EQ(p.colors[0].y, 0.f);
    EXPECT_FLOAT_EQ(p.colors[0].z, 0.f);
    EXPECT_FLOAT_EQ(vis.materials[0].baseColorFactor.x, 1.f);  // white: the colours carry it
    // Materialise Magics: "COLOR=" + RGBA in the header; bit 15 clear = the facet's own colour,
    // red in bits 0-4; bit 15 set = the part's colour.
    std::string header = "COLOR=";
    header += std::string("\x00\xff\x00\xff", 4);
    Scene own = loadNamed("m.stl", binaryStlCube(31, header));
    EXPECT_FLOAT_EQ(own.meshes[0].primitives[0].colors[5].x, 1.f);
    EXPECT_FLOAT_EQ(own.meshes[0].primitives[0].colors[5].y, 0.f);
    Scene part = loadNamed("m.stl", binaryStlCube(0x8000, header));
    EXPECT_FLOAT_EQ(part.meshes[0].primitives[0].colors[5].x, 0.f);
    EXPECT_FLOAT_EQ(part.meshes[0].primitives[0].colors[5].y, 1.f);
    // No colour bit and no COLOR=: no colours at all.
    EXPECT_TRUE(loadNamed("m.stl", binaryStlCube(0)).meshes[0].primitives[0].colors.empty());
}

TEST(Formats, PlyColoursAndNormalsArrive) {
    std::string ply =
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
        "property float nx\nproperty float ny\nproperty float nz\nproperty uchar red\nproperty uchar green\n"
        "property uchar blue\nproperty uchar alpha\nelement face 1\nproperty list uchar uint vertex_index\nend_header\n"
        "0 0 0 0 0 2 255 0 0 255\n1 0 0 0 0 2 255 0 0 128\n0 1 0 0 0 2 0 0 255 255\n3 0 1 2\n";
    Scene s = loadNamed("m.ply", ply);
    const Primitive& p = s.meshes[0].primitives[0];
    ASSERT_EQ(p.colors.size(), 3u);
    EXPECT_FLOAT_EQ(p.colors[0].x, 1.f);
    EXPECT_NEAR(p.colors[1].w, 128 / 255.f, 1e-6);
    EXPECT_FLOAT_EQ(p.colors[2].z, 1.f);
    ASSERT_EQ(p.normals.size(), 3u);
    EXPECT_FLOAT_EQ(p.normals[0].z, 1.f);  // normalised
}

TEST(Formats, OffFaceColoursAndGluedCountsAndNgons) {
    // A pentagon (3 triangles) with a 0-255 face colour, the counts glued to the keyword.
    Scene s = loadNamed("m.off", "OFF5 1 0\n0 0 0\n2 0 0\n2 1 0\n1 2 0\n0 1 0\n5 0 1 2 3 4 255 0 0\n");
    ASSERT_EQ(s.storedTriangleCount(), 3u);
    const Primitive& p = s.meshes[0].primitives[0];
    ASSERT_EQ(p.colors.size(), p.positions.size());
    EXPECT_FLOAT_EQ(p.colors[0].x, 1.f);
    EXPECT_FLOAT_EQ(p.colors[0].y, 0.f);
    // COFF: per-vertex colours in 0-1.
    Scene c = loadNamed("m.off", "COFF\n3 1 0\n0 0 0 0 1 0 1\n1 0 0 0 1 0 1\n0 1 0 0 1 0 1\n3 0 1 2\n");
    EXPECT_FLOAT_EQ(c.meshes[0].primitives[0].colors[1].y, 1.f);
}

TEST(Formats, UnusedVerticesAreDroppedWithAWarningAndFacelessFilesArePointClouds) {
    Scene s = loadNamed("m.off", "OFF\n4 1 0\n0 0 0\n1 0 0\n0 1 0\n5 5 5\n3 0 1 2\n");
    EXPECT_EQ(s.storedVertexCount(), 3u);
    ASSERT_EQ(s.warnings.size(), 1u);
    EXPECT_NE(s.warnings[0].find("1 vertices that no face uses"), std::string::npos);
    Scene points = loadNamed("m.ply", "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                                      "property float z\nend_header\n0 0 0\n1 1 1\n");
    EXPECT_EQ(points.storedTriangleCount(), 0u);
    EXPECT_EQ(points.worldPointCount(), 2u);
    EXPECT_TRUE(points.warnings.empty());
    EXPECT_TRUE(prepare(points).isPointCloud());
    std::string message;
    EXPECT_EQ(errorOf("m.ply", "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                               "property float z\nend_header\n1 1 1\n1 1 1\n", &message),
              ErrorCode::Unprocessable);
    EXPECT_NE(message.find("same place"), std::string::npos) << message;
}

TEST(Formats, ThreeMfBuildItemsComponentsAndTransforms) {
    Scene s = loadNamed("m.3mf", writeZip(threeMfPackage(threeMfCubeModel())));
    EXPECT_EQ(s.format, ModelFormat::ThreeMf);
    ASSERT_EQ(s.meshes.size(), 1u);  // the cube once, placed twice
    EXPECT_EQ(s.storedVertexCount(), 8u);
    EXPECT_EQ(s.instances.size(), 2u);
    EXPECT_EQ(s.worldTriangleCount(), 24u);
    Surface surf = prepare(s);
    EXPECT_EQ(surf.mesh.positions.size(), 16u);
    EXPECT_EQ(surf.components.count, 2u);
    // Item 1 at the origin; item 2 = the component's +2 x, then the item's +3 z.
    EXPECT_EQ(surf.bounds.min, (Vec3f{0, 0, 0}));
    EXPECT_EQ(surf.bounds.max, (Vec3f{3, 1, 4}));
}

TEST(Formats, ThreeMfBaseMaterialsAndColourGroupsBecomeColours) {
    Scene s = loadNamed("m.3mf", writeZip(threeMfPackage(threeMfCubeModel(true))));
    const Primitive& p = s.meshes[0].primitives[0];
    ASSERT_EQ(p.colors.size(), 36u);  // colours differ per triangle: vertices of their own
    EXPECT_FLOAT_EQ(p.colors[0].x, 1.f);   // triangle 0: colour group, red
    EXPECT_FLOAT_EQ(p.colors[3].y, 1.f);   // triangle 1: green
    EXPECT_FLOAT_EQ(p.colors[6].z, 1.f);   // the rest: the object's base material, blue
    EXPECT_FLOAT_EQ(p.colors[6].x, 0.f);
}

TEST(Formats, HostileStlIsAClearError) {
    std::string message;
    // 2^31 triangles claimed in a file of one: refused from the size, nothing allocated.
    std::string claim = binaryStlCube();
    uint32_t n = 1u << 31;
    std::memcpy(claim.data() + 80, &n, 4);
    EXPECT_EQ(errorOf("m.stl", claim, &message), ErrorCode::InvalidInput);
    EXPECT_NE(message.find("2147483648 triangles"), std::string::npos) << message;
    // NaN and Inf coordinates.
    EXPECT_EQ(errorOf("m.stl", withFloat(binaryStlCube(), 84 + 12, NAN), &message), ErrorCode::InvalidInput);
    EXPECT_NE(message.find("not finite"), std::string::npos);
    EXPECT_EQ(errorOf("m.stl", withFloat(binaryStlCube(), 84 + 50 * 3 + 20, INFINITY)), ErrorCode::InvalidInput);
    std::string ascii = asciiStlCube();
    ascii.replace(ascii.find("vertex 0 0 0"), 12, "vertex nan 0 0");
    EXPECT_EQ(errorOf("m.stl", ascii, &message), ErrorCode::InvalidInput);
    EXPECT_EQ(errorOf("m.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
                               "vertex 1 1 0\nendloop\nendfacet\nendsolid x\n", &message),
              ErrorCode::InvalidInput);
    EXPECT_NE(message.find("more than 3 vertices"), std::string::npos) << message;
    EXPECT_EQ(errorOf("m.stl", ""), ErrorCode::InvalidInput);
}

TEST(Formats, HostilePlyIsAClearError) {
    std::string message;
    // Header counts far beyond the bytes: refused before anything is allocated.
    std::string huge = "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\n"
                       "property float y\nproperty float z\nend_header\n" + std::string(64, '\0');
    EXPECT_EQ(errorOf("m.ply", huge, &message), ErrorCode::InvalidInput);
    EXPECT_NE(message.find("more than the 64 bytes left"), std::string::npos) << message;
    std::string asciiHuge = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                            "element face 99999999\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    EXPECT_EQ(errorOf("m.ply", asciiHuge), ErrorCode::InvalidInput);
    // List counts of 255 on every face, with the entries missing: truncated, not a 255-entry read past the end.
    std::string lists = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                        "property float z\nelement face 1000\nproperty list uchar int vertex_indices\nend_header\n";
    lists += std::string(36, '\0');
    for (int f = 0; f < 1000; ++f) lists += char(255);
    EXPECT_EQ(errorOf("m.ply", lists, &message), ErrorCode::InvalidInput);
    EXPECT_NE(message.find("run past the end"), std::string::npos) << message;
    // 255-corner faces whose indices are all present but out of range.
    std::string bad = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                      "property float z\nelement face 4\nproperty list uchar uchar vertex_indices\nend_header\n";
    bad += std::string(36, '\0');
    for (int f = 0; f < 4; ++f) bad += char(255) + std::string(255, char(200));
    EXPECT_EQ(errorOf("m.ply", bad, &message), ErrorCode::InvalidInput);
    EXPECT_NE(message.find("names vertex 200 of 3"), std::string::npos) << message;
    // NaN / Inf coordinates, a missing end_header, a bad format, no x/y/z.
    std::string nan = plyCube(PlyEncoding::Ascii);
    nan.replace(nan.find("7 0 0 0"), 7, "7 inf 0 0");
    EXPECT_EQ(errorOf("m.ply", nan, &message), ErrorCode::InvalidInput);
    EXPECT_NE(message.find("not finite"), std::string::npos) << message;
    EXPECT_EQ(errorOf("m.ply", "ply\nformat ascii 1.0\nelement vertex 1\n"), ErrorCode::InvalidInput);
    EXPECT_EQ(errorOf("m.ply", "ply\nformat utf9 1.0\nend_header\n"), ErrorCode::InvalidInput);
    EXPECT_EQ(errorOf("m.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float q\nend_header\n1\n"), ErrorCode::InvalidInput);
    // Strips: an index below -1, one past the vertices, and a strip longer than the bytes left.
    const std::string strips = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                               "element tristrips 1\nproperty list int int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n";
    EXPECT_EQ(errorOf("m.ply", strips + "4 0 1 2 -2\n", &message), ErrorCode::InvalidInput);
    EXPECT_NE(message.find("strip 0: vertex index -2"), std::string::npos) << message;
    EXPECT_EQ(errorOf("m.ply", strips + "4 0 1 2 3\n", &message), ErrorCode::InvalidInput);
    EXPECT_NE(message.find("names vertex 3 of 3"), std::string::npos) << message;
    EXPECT_EQ(errorOf("m.ply", strips + "2000000000 0 1 2\n", &message), ErrorCode::InvalidInput);
    EXPECT_NE(message.find("run past the end"), std::string::npos) << message;
    // An ASCII list length beyond 2^64 (found by fuzz_ply: its message converted it to an integer).
    const std::string floatCount = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                                   "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n1e24 0 1 2\n";
    EXPECT_EQ(errorOf("m.ply", floatCount, &message), ErrorCode::InvalidInput);
    EXPECT_NE(message.find("999999999999999983222784 entries run past the end"), std::string::npos) << message;
}

TEST(Formats, HostileOffIsAClearError) {
    std::string message;
    EXPECT_EQ(errorOf("m.off", "OFF\n2000000000 1 0\n0 0 0\n", &message), ErrorCode::InvalidInput);
    EXPECT_NE(message.find("need more bytes"), std::string::npos) << message;
    EXPECT_EQ(errorOf("m.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", &message), ErrorCode::InvalidInput);
    EXPECT_NE(message.find("vertex index 7 of 3"), std::string::npos) << message;
    EXPECT_EQ(errorOf("m.off", "OFF\n3 1 0\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n"), ErrorCode::InvalidInput);
    EXPECT_EQ(errorOf("m.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n255 0 1 2\n"), ErrorCode::InvalidInput);
    EXPECT_EQ(errorOf("m.off", "4OFF\n1 0 0\n0 0 0 0\n"), ErrorCode::Unsupported);
    EXPECT_EQ(errorOf("m.off", "OFF\n1e32 1 0\n0 0 0\n", &message), ErrorCode::InvalidInput);  // found by scripts/fuzz off
    EXPECT_NE(message.find("vertex count"), std::string::npos) << message;
    EXPECT_EQ(errorOf("m.off", "OFF BINARY\n"), ErrorCode::Unsupported);
}

TEST(Formats, HostileThreeMfIsAClearError) {
    std::string message;
    LoadLimits limits;
    limits.maxInflatedBytes = 2 << 20;
    // A zip bomb: an entry of 8 KB that inflates to 8 MB, past the 2 MB limit.
    auto bomb = threeMfPackage(threeMfCubeModel());
    bomb.push_back({"Metadata/padding.xml", std::string(8 << 20, ' ')});
    EXPECT_EQ(errorOf("m.3mf", writeZip(bomb), &message, limits), ErrorCode::TooLarge);
    EXPECT_NE(message.find("max_inflated_bytes"), std::string::npos) << message;
    // The same entry declaring 1 KB: caught while inflating, at the first bytes past it.
    bomb.back().declaredSize = 1024;
    EXPECT_EQ(errorOf("m.3mf", writeZip(bomb), &message, limits), ErrorCode::InvalidInput);
    EXPECT_NE(message.find("past its declared size"), std::string::npos) << message;
    // The relationships name a model part the package does not hold: lib3mf's words.
    EXPECT_EQ(errorOf("m.3mf", writeZip(threeMfPackage(threeMfCubeModel(), "3D/other.model")), &message), ErrorCode::InvalidInput);
    EXPECT_NE(message.find("lib3mf"), std::string::npos) << message;
    // A vertex index out of range, NaN coordinates: lib3mf refuses them, or this loader does.
    std::string model = threeMfCubeModel();
    model.replace(model.find("v3=\"2\""), 6, "v3=\"99\"");
    EXPECT_EQ(errorOf("m.3mf", writeZip(threeMfPackage(model))), ErrorCode::InvalidInput);
    std::string nan = threeMfCubeModel();
    nan.replace(nan.find("x=\"1\""), 5, "x=\"nan\"");
    EXPECT_EQ(errorOf("m.3mf", writeZip(threeMfPackage(nan))), ErrorCode::InvalidInput);
    // Components doubling at each of 40 levels: 2^40 placements, refused as soon as the walk passes the limit.
    std::string dag = threeMfCubeModel();
    std::string objects;
    for (int level = 0; level < 40; ++level)
        objects += "<object id=\"" + std::to_string(10 + level) + "\" type=\"model\"><components><component objectid=\"" +
                   std::to_string(level == 0 ? 1 : 9 + level) + "\"/><component objectid=\"" + std::to_string(level == 0 ? 1 : 9 + level) +
                   "\" transform=\"1 0 0 0 1 0 0 0 1 1 0 0\"/></components></object>\n";
    dag.replace(dag.find("</resources>"), 0, objects);
    dag.replace(dag.find("<item objectid=\"1\"/>"), 0, "<item objectid=\"49\"/>");
    EXPECT_EQ(errorOf("m.3mf", writeZip(threeMfPackage(dag)), &message), ErrorCode::TooLarge);
    EXPECT_NE(message.find("placed objects"), std::string::npos) << message;  // before lib3mf, which would walk all 2^40
    // The same, disguised from a scan that ignores quotes and comments (lib3mf's XML parser takes
    // '<', '>' and "/>" inside quoted values): an object that looks self-closing, an id inside
    // another attribute's value, tags inside a comment and a CDATA section. Still counted.
    for (const std::string& disguise : {std::string(" name=\"a/>\""), std::string(" name=' id=\"7\"'"),
                                       std::string(" name=\"&lt;x>\"")}) {
        std::string hidden = dag;
        for (size_t at = hidden.find("\" type=\"model\"><components>"); at != std::string::npos;
             at = hidden.find("\" type=\"model\"><components>", at + 1 + disguise.size()))
            hidden.insert(at + 1, disguise);
        hidden.replace(hidden.find("</resources>"), 0, "<!-- <object id=\"99\"/> > --><![CDATA[ <item objectid=\"1\"/> ]]>");
        SCOPED_TRACE(disguise);
        EXPECT_EQ(errorOf("m.3mf", writeZip(threeMfPackage(hidden)), &message), ErrorCode::TooLarge) << message;
    }
    // A cycle of components.
    std::string cycle = threeMfCubeModel();
    cycle.replace(cycle.find("</resources>"), 0,
                  "<object id=\"7\" type=\"model\"><components><component objectid=\"8\"/></components></object>"
                  "<object id=\"8\" type=\"model\"><components><component objectid=\"7\"/></components></object>");
    cycle.replace(cycle.find("<item objectid=\"1\"/>"), 0, "<item objectid=\"7\"/>");
    EXPECT_EQ(errorOf("m.3mf", writeZip(threeMfPackage(cycle)), &message), ErrorCode::InvalidInput);
    EXPECT_NE(message.find("cycle"), std::string::npos) << message;
    // Beam lattice only: unsupported, saying so.
    std::string beams =
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<model unit=\"millimeter\" xmlns=\"http://schemas.microsoft.com/3dmanufacturing/core/2015/02\" "
        "xmlns:b=\"http://schemas.microsoft.com/3dmanufacturing/beamlattice/2017/02\" requiredextensions=\"b\"><resources><object id=\"1\" type=\"model\"><mesh>"
        "<vertices><vertex x=\"0\" y=\"0\" z=\"0\"/><vertex x=\"1\" y=\"0\" z=\"0\"/></vertices><triangles/>"
        "<b:beamlattice radius=\"0.1\" minlength=\"0.0001\"><b:beams><b:beam v1=\"0\" v2=\"1\"/></b:beams></b:beamlattice>"
        "</mesh></object></resources><build><item objectid=\"1\"/></build></model>";
    EXPECT_EQ(errorOf("m.3mf", writeZip(threeMfPackage(beams)), &message), ErrorCode::Unsupported);
    EXPECT_NE(message.find("beam lattices"), std::string::npos) << message;
}

TEST(Formats, EveryTruncationOfEveryFormatIsAnErrorOrAScene) {
    const std::pair<const char*, std::string> files[] = {
        {"m.stl", asciiStlCube()},
        {"m.stl", binaryStlCube()},
        {"m.ply", plyCube(PlyEncoding::Ascii)},
        {"m.ply", plyCube(PlyEncoding::BinaryLittle)},
        {"m.ply", plyCube(PlyEncoding::BinaryBig)},
        {"m.off", offCube()},
        {"m.3mf", writeZip(threeMfPackage(threeMfCubeModel()))},
    };
    for (const auto& [name, bytes] : files) {
        SCOPED_TRACE(name);
        size_t errors = 0;
        for (size_t len = 0; len < bytes.size(); ++len) {
            try {
                Scene s = loadNamed(name, bytes.substr(0, len));
                prepare(s);
            } catch (const Error& e) {
                ASSERT_NE(e.code(), ErrorCode::Internal) << len << ": " << e.what();
                ++errors;
            }
        }
        EXPECT_GT(errors, bytes.size() / 2);
    }
}

TEST(Formats, LoadingIsDeterministic) {
    for (const auto& [name, bytes] : {std::pair<std::string, std::string>{"m.ply", plyCube(PlyEncoding::BinaryBig)},
                                      {"m.3mf", writeZip(threeMfPackage(threeMfCubeModel(true)))}}) {
        Scene a = loadNamed(name, bytes), b = loadNamed(name, bytes);
        ASSERT_EQ(a.meshes.size(), b.meshes.size());
        for (size_t m = 0; m < a.meshes.size(); ++m)
            for (size_t p = 0; p < a.meshes[m].primitives.size(); ++p) {
                const auto &pa = a.meshes[m].primitives[p], &pb = b.meshes[m].primitives[p];
                ASSERT_EQ(pa.positions.size(), pb.positions.size());
                EXPECT_EQ(0, std::memcmp(pa.positions.data(), pb.positions.data(), pa.positions.size() * sizeof(Vec3f)));
                EXPECT_EQ(pa.triangles, pb.triangles);
            }
    }
}
