// Writers of the test files: the unit cube in each mesh format, zip archives and 3MF packages.
#include "format_writers.hpp"

#include <zlib.h>

#include <array>
#include <cstring>
#include <sstream>
#include <stdexcept>

namespace vantage::test {
namespace {

template <typename T>
void put(std::string& out, T v, bool bigEndian = false) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if (bigEndian)
        for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
    out.append(b, sizeof(T));
}

std::array<std::array<uint32_t, 3>, 12> cubeTriangles() {
    std::array<std::array<uint32_t, 3>, 12> t;
    CubeQuads c = unitCube();
    for (size_t q = 0; q < 6; ++q) {
        auto f = c.quads[q];
        t[2 * q] = {f[0], f[1], f[2]};
        t[2 * q + 1] = {f[0], f[2], f[3]};
    }
    return t;
}

std::string deflateRaw(const std::string& data) {
    z_stream s{};
    if (deflateInit2(&s, 9, Z_DEFLATED, -MAX_WBITS, 9, Z_DEFAULT_STRATEGY) != Z_OK) throw std::runtime_error("deflateInit2");
    std::string out(deflateBound(&s, uLong(data.size())), '\0');
    s.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
    s.avail_in = uInt(data.size());
    s.next_out = reinterpret_cast<Bytef*>(out.data());
    s.avail_out = uInt(out.size());
    if (deflate(&s, Z_FINISH) != Z_STREAM_END) throw std::runtime_error("deflate");
    out.resize(s.total_out);
    deflateEnd(&s);
    return out;
}

}  // namespace

CubeQuads unitCube() {
    CubeQuads c;
    for (uint32_t i = 0; i < 8; ++i) c.corners.push_back({float(i & 1), float((i >> 1) & 1), float((i >> 2) & 1)});
    // Corner index = x + 2y + 4z; each quad counter-clockwise seen from outside.
    c.quads = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    return c;
}

std::string asciiStlCube() {
    CubeQuads c = unitCube();
    std::ostringstream out;
    out << "solid cube\n";
    for (auto t : cubeTriangles()) {
        out << "  facet normal 0 0 0\n    outer loop\n";
        for (uint32_t i : t) out << "      vertex " << c.corners[i][0] << " " << c.corners[i][1] << " " << c.corners[i][2] << "\n";
        out << "    endloop\n  endfacet\n";
    }
    out << "endsolid cube\n";
    return out.str();
}

std::string binaryStlCube(uint16_t attribute, const std::string& header) {
    CubeQuads c = unitCube();
    std::string out = header.substr(0, 80);
    out.resize(80, '\0');
    put<uint32_t>(out, 12);
    for (auto t : cubeTriangles()) {
        for (int k = 0; k < 3; ++k) put<float>(out, 0.f);
        for (uint32_t i : t)
            for (float v : c.corners[i]) put<float>(out, v);
        put<uint16_t>(out, attribute);
    }
    return out;
}

std::string plyCube(PlyEncoding encoding, bool doublePositions) {
    CubeQuads c = unitCube();
    const char* format = encoding == PlyEncoding::Ascii ? "ascii" : encoding == PlyEncoding::BinaryLittle ? "binary_little_endian" : "binary_big_endian";
    std::ostringstream h;
    h << "ply\nformat " << format << " 1.0\ncomment written by the Vantage tests\n"
      << "element vertex 8\nproperty short quality\n";
    for (const char* axis : {"x", "y", "z"}) h << "property " << (doublePositions ? "double " : "float ") << axis << "\n";
    h << "element material 1\nproperty list uchar float values\n"
      << "element face 6\nproperty list uchar int vertex_indices\nproperty uint flags\nend_header\n";
    std::string out = h.str();
    const bool big = encoding == PlyEncoding::BinaryBig;
    if (encoding == PlyEncoding::Ascii) {
        std::ostringstream b;
        for (auto p : c.corners) b << "7 " << p[0] << " " << p[1] << " " << p[2] << "\n";
        b << "3 0.5 0.25 1\n";
        for (auto q : c.quads) b << "4 " << q[0] << " " << q[1] << " " << q[2] << " " << q[3] << " 9\n";
        return out + b.str();
    }
    for (auto p : c.corners) {
        put<int16_t>(out, 7, big);
        for (float v : p) doublePositions ? put<double>(out, v, big) : put<float>(out, v, big);
    }
    put<uint8_t>(out, 3);
    for (float v : {0.5f, 0.25f, 1.f}) put<float>(out, v, big);
    for (auto q : c.quads) {
        put<uint8_t>(out, 4);
        for (uint32_t i : q) put<int32_t>(out, int32_t(i), big);
        put<uint32_t>(out, 9, big);
    }
    return out;
}

std::string plyStripCube(PlyEncoding encoding) {
    CubeQuads c = unitCube();
    // A quad (a, b, c, d), counter-clockwise, is the strip a b d c.
    auto strip = [&](size_t q) {
        const auto& f = c.quads[q];
        return std::vector<int32_t>{int32_t(f[0]), int32_t(f[1]), int32_t(f[3]), int32_t(f[2])};
    };
    std::vector<int32_t> restarts, joined;
    for (size_t q = 0; q < 3; ++q) {
        const std::vector<int32_t> s = strip(q);
        restarts.insert(restarts.end(), s.begin(), s.end());
        restarts.push_back(-1);
    }
    for (size_t q = 3; q < 6; ++q) {
        const std::vector<int32_t> s = strip(q);
        if (!joined.empty()) joined.insert(joined.end(), {joined.back(), s.front()});  // even length: the winding holds
        joined.insert(joined.end(), s.begin(), s.end());
    }
    const char* format = encoding == PlyEncoding::Ascii ? "ascii" : encoding == PlyEncoding::BinaryLittle ? "binary_little_endian" : "binary_big_endian";
    std::ostringstream h;
    h << "ply\nformat " << format << " 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\n"
      << "element tristrips 2\nproperty list int int vertex_indices\nend_header\n";
    std::string out = h.str();
    const bool big = encoding == PlyEncoding::BinaryBig;
    if (encoding == PlyEncoding::Ascii) {
        std::ostringstream b;
        for (auto p : c.corners) b << p[0] << " " << p[1] << " " << p[2] << "\n";
        for (const auto* s : {&restarts, &joined}) {
            b << s->size();
            for (int32_t i : *s) b << " " << i;
            b << "\n";
        }
        return out + b.str();
    }
    for (auto p : c.corners)
        for (float v : p) put<float>(out, v, big);
    for (const auto* s : {&restarts, &joined}) {
        put<int32_t>(out, int32_t(s->size()), big);
        for (int32_t i : *s) put<int32_t>(out, i, big);
    }
    return out;
}

std::string offCube() {
    CubeQuads c = unitCube();
    std::ostringstream out;
    out << "OFF\n# a unit cube\n8 6 12  # vertices faces edges\n";
    for (auto p : c.corners) out << p[0] << " " << p[1] << " " << p[2] << "\n";
    out << "\n# faces\n";
    for (auto q : c.quads) out << "4 " << q[0] << " " << q[1] << " " << q[2] << " " << q[3] << "\n";
    return out.str();
}

std::string writeZip(const std::vector<ZipFile>& files) {
    std::string out, central;
    for (const auto& f : files) {
        const std::string body = f.deflate ? deflateRaw(f.data) : f.data;
        const uint32_t crc = uint32_t(crc32(0, reinterpret_cast<const Bytef*>(f.data.data()), uInt(f.data.size())));
        const uint32_t size = f.declaredSize >= 0 ? uint32_t(f.declaredSize) : uint32_t(f.data.size());
        const uint32_t offset = uint32_t(out.size());
        const uint16_t method = f.deflate ? 8 : 0;
        put<uint32_t>(out, 0x04034b50);
        put<uint16_t>(out, 20), put<uint16_t>(out, 0), put<uint16_t>(out, method), put<uint32_t>(out, 0);
        put<uint32_t>(out, crc), put<uint32_t>(out, uint32_t(body.size())), put<uint32_t>(out, size);
        put<uint16_t>(out, uint16_t(f.name.size())), put<uint16_t>(out, 0);
        out += f.name + body;
        put<uint32_t>(central, 0x02014b50);
        put<uint16_t>(central, 20), put<uint16_t>(central, 20), put<uint16_t>(central, 0), put<uint16_t>(central, method);
        put<uint32_t>(central, 0), put<uint32_t>(central, crc), put<uint32_t>(central, uint32_t(body.size()));
        put<uint32_t>(central, size), put<uint16_t>(central, uint16_t(f.name.size()));
        put<uint16_t>(central, 0), put<uint16_t>(central, 0), put<uint16_t>(central, 0), put<uint16_t>(central, 0);
        put<uint32_t>(central, 0), put<uint32_t>(central, offset);
        central += f.name;
    }
    const uint32_t centralOffset = uint32_t(out.size());
    out += central;
    put<uint32_t>(out, 0x06054b50);
    put<uint16_t>(out, 0), put<uint16_t>(out, 0), put<uint16_t>(out, uint16_t(files.size())), put<uint16_t>(out, uint16_t(files.size()));
    put<uint32_t>(out, uint32_t(central.size())), put<uint32_t>(out, centralOffset), put<uint16_t>(out, 0);
    return out;
}

std::vector<ZipFile> threeMfPackage(const std::string& modelXml, const std::string& modelPath) {
    return {
        {"[Content_Types].xml",
         "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<Types xmlns=\"http://schemas.openxmlformats.org/package/2006/content-types\">"
         "<Default Extension=\"rels\" ContentType=\"application/vnd.openxmlformats-package.relationships+xml\"/>"
         "<Default Extension=\"model\" ContentType=\"application/vnd.ms-package.3dmanufacturing-3dmodel+xml\"/></Types>"},
        {"_rels/.rels",
         "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<Relationships xmlns=\"http://schemas.openxmlformats.org/package/2006/relationships\">"
         "<Relationship Target=\"/3D/3dmodel.model\" Id=\"rel0\" Type=\"http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel\"/>"
         "</Relationships>"},
        {modelPath, modelXml},
    };
}

std::string threeMfCubeModel(bool colors) {
    CubeQuads c = unitCube();
    std::ostringstream m;
    m << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<model unit=\"millimeter\" xml:lang=\"en-US\" "
         "xmlns=\"http://schemas.microsoft.com/3dmanufacturing/core/2015/02\" "
         "xmlns:m=\"http://schemas.microsoft.com/3dmanufacturing/material/2015/02\">\n<resources>\n";
    if (colors)
        m << "<basematerials id=\"4\"><base name=\"blue\" displaycolor=\"#0000FF\"/></basematerials>\n"
             "<m:colorgroup id=\"3\"><m:color color=\"#FF0000\"/><m:color color=\"#00FF00\"/></m:colorgroup>\n";
    m << "<object id=\"1\" type=\"model\"" << (colors ? " pid=\"4\" pindex=\"0\"" : "") << "><mesh><vertices>\n";
    for (auto p : c.corners) m << "<vertex x=\"" << p[0] << "\" y=\"" << p[1] << "\" z=\"" << p[2] << "\"/>\n";
    m << "</vertices><triangles>\n";
    size_t t = 0;
    for (auto tri : cubeTriangles()) {
        m << "<triangle v1=\"" << tri[0] << "\" v2=\"" << tri[1] << "\" v3=\"" << tri[2] << "\"";
        if (colors && t < 2) m << " pid=\"3\" p1=\"" << t << "\"";  // the first two red, then green
        m << "/>\n";
        ++t;
    }
    m << "</triangles></mesh></object>\n"
         "<object id=\"2\" type=\"model\"><components><component objectid=\"1\" transform=\"1 0 0 0 1 0 0 0 1 2 0 0\"/>"
         "</components></object>\n</resources>\n<build><item objectid=\"1\"/>"
         "<item objectid=\"2\" transform=\"1 0 0 0 1 0 0 0 1 0 0 3\"/></build>\n</model>\n";
    return m.str();
}

}  // namespace vantage::test
