// Files of the mesh formats written in code, for known-answer and hostile-input tests: a unit
// cube (8 vertices, 6 quads) in STL, PLY and OFF, and small zip archives for 3MF.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace vantage::test {

/// The unit cube [0,1]³: 8 corners, 6 outward-facing quads (counter-clockwise seen from outside).
struct CubeQuads {
    std::vector<std::array<float, 3>> corners;
    std::vector<std::array<uint32_t, 4>> quads;
};
CubeQuads unitCube();

/// ASCII STL of the cube (12 facets), `solids` copies of "solid … endsolid" each holding all facets.
std::string asciiStlCube();

/// Binary STL of the cube; `attribute` is every facet's attribute word, `header` the first 80 bytes.
std::string binaryStlCube(uint16_t attribute = 0, const std::string& header = "binary cube");

enum class PlyEncoding { Ascii, BinaryLittle, BinaryBig };
/// PLY of the cube: vertex x y z (float, or double), an extra unknown property, quads as
/// `vertex_indices` lists (uchar counts, int indices), an unknown element between them.
std::string plyCube(PlyEncoding, bool doublePositions = false);

/// PLY of the cube as triangle strips (a `tristrips` element, as the Stanford scans have): two
/// strips, the first ending in -1 restarts, the second joining its quads by repeated corners.
std::string plyStripCube(PlyEncoding);

/// OFF of the cube with comments and quads.
std::string offCube();

/// One zip entry: stored when `deflate` is false. `declaredSize` overrides the uncompressed size
/// the headers state (to write archives that lie).
struct ZipFile {
    std::string name, data;
    bool deflate = true;
    int64_t declaredSize = -1;
};
std::string writeZip(const std::vector<ZipFile>&);

/// The parts of a minimal 3MF package around a model part's XML.
std::vector<ZipFile> threeMfPackage(const std::string& modelXml, const std::string& modelPath = "3D/3dmodel.model");

/// The 3MF model XML of the cube as one mesh object (id 1), placed by two build items through a
/// components object (id 2) with a translation of +2 in x; `colors` adds a colour group.
std::string threeMfCubeModel(bool colors = false);

}  // namespace vantage::test
