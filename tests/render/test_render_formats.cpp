// Colours of the mesh formats reach the renderer: a cube whose STL facets are red (VisCAM
// colour bits), whose PLY vertices are red, whose 3MF base material is blue, renders so.
#include "format_writers.hpp"

#include "vantage/engine/load/load.hpp"
#include "vantage/render/render.hpp"

#include <gtest/gtest.h>

using namespace vantage;

namespace {

/// Mean of each channel over the pixels the model covers, lit by a uniform white sky.
engine::Vec3f coveredMean(const std::string& name, const std::string& bytes) {
    engine::MemoryFileSet files;
    files.add(name, bytes);
    engine::Scene scene = engine::loadScene(files, name);
    render::RenderOptions o;
    o.width = o.height = 32;
    o.samplesPerPixel = 8;
    o.lighting = render::Lighting::Uniform;
    o.uniformRadiance = {1, 1, 1};
    render::Renderer r(scene);
    render::RenderResult result = r.render(r.frame({0.3f, 0.4f, 1}, o), o);
    double sum[3] = {0, 0, 0};
    size_t n = 0;
    for (size_t i = 0; i < size_t(o.width) * size_t(o.height); ++i) {
        if (result.image.rgba[4 * i + 3] < 1) continue;
        for (int c = 0; c < 3; ++c) sum[c] += result.image.rgba[4 * i + size_t(c)];
        ++n;
    }
    EXPECT_GT(n, 100u);
    return {float(sum[0] / double(n)), float(sum[1] / double(n)), float(sum[2] / double(n))};
}

}  // namespace

TEST(RenderFormats, ARedStlFacetRendersRed) {
    engine::Vec3f c = coveredMean("m.stl", test::binaryStlCube(0x8000 | (31 << 10)));
    EXPECT_GT(c.x, 0.5f);
    EXPECT_LT(c.y, 0.25f * c.x);
    EXPECT_LT(c.z, 0.25f * c.x);
    // The same cube without colour bits is grey: its channels agree.
    engine::Vec3f g = coveredMean("m.stl", test::binaryStlCube(0));
    EXPECT_NEAR(g.x, g.y, 0.02f);
    EXPECT_NEAR(g.y, g.z, 0.02f);
}

TEST(RenderFormats, PlyVertexColoursAndThreeMfMaterialsRender) {
    std::string ply = test::plyCube(test::PlyEncoding::Ascii);
    // Colour every vertex red: add the properties and the values.
    ply.replace(ply.find("element material"), 0, "property uchar red\nproperty uchar green\nproperty uchar blue\n");
    for (size_t at = ply.find("end_header\n") + 11, line = 0; line < 8; ++line) {
        at = ply.find('\n', at);
        ply.insert(at, " 255 0 0");
        at += 9;
    }
    engine::Vec3f c = coveredMean("m.ply", ply);
    EXPECT_GT(c.x, 0.5f);
    EXPECT_LT(c.y, 0.25f * c.x);
    // The 3MF cube's base material is blue (two triangles of its colour group red and green).
    engine::Vec3f b = coveredMean("m.3mf", test::writeZip(test::threeMfPackage(test::threeMfCubeModel(true))));
    EXPECT_GT(b.z, b.x);
    EXPECT_GT(b.z, b.y);
}
