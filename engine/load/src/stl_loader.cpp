// STL into a Scene, ASCII and binary. Written here: Debian 12 packages no STL reader for C++
// apart from inside larger libraries (assimp, VTK) the project does not otherwise need.
//
// Binary or ASCII is decided by content: a file whose size is exactly 84 + 50 × (its header's
// triangle count) is binary even when it starts with "solid" (many exporters write that);
// otherwise a file starting with "solid" is ASCII. The triangle count is checked against the
// file size before anything is allocated. Facet normals are not used (the renderer and
// prepare work from the vertices); ones that disagree with the vertex order are counted in a
// warning.
//
// Facet colours (binary only), the two 15-bit conventions of the attribute word:
//   VisCAM / SolidView: bit 15 set = the facet has a colour; blue bits 0-4, green 5-9, red 10-14.
//   Materialise Magics: the header holds "COLOR=" and four bytes R, G, B, A, the colour of the
//   whole part; bit 15 clear = the facet has its own colour, red bits 0-4, green 5-9, blue
//   10-14; bit 15 set = the part's colour.
#include "polygon_soup.hpp"
#include "text_scan.hpp"

#include "vantage/engine/core/error.hpp"
#include "vantage/engine/load/load.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace vantage::engine {
namespace {

constexpr size_t kBinaryHeader = 84, kBinaryFacet = 50;

bool startsWithSolid(std::span<const uint8_t> bytes) {
    size_t i = 0;
    while (i < bytes.size() && std::isspace(bytes[i])) ++i;
    if (bytes.size() - i < 5 || std::memcmp(bytes.data() + i, "solid", 5) != 0) return false;
    return bytes.size() - i == 5 || std::isspace(bytes[i + 5]);
}

uint32_t binaryCount(std::span<const uint8_t> bytes) {
    uint32_t n;
    std::memcpy(&n, bytes.data() + 80, 4);
    if constexpr (std::endian::native == std::endian::big) n = __builtin_bswap32(n);
    return n;
}

bool sizeMatchesBinary(std::span<const uint8_t> bytes) {
    return bytes.size() >= kBinaryHeader && bytes.size() == kBinaryHeader + kBinaryFacet * uint64_t(binaryCount(bytes));
}

/// Counts facets whose stated normal is not finite, zero, or points against the vertex winding.
class NormalCheck {
  public:
    void check(Vec3f stated, Vec3f a, Vec3f b, Vec3f c) {
        Vec3f geometric = cross(b - a, c - a);
        if (!isFinite(stated) || (length(geometric) > 0 && dot(stated, geometric) <= 0)) ++disagreeing_;
    }
    void warn(const char* what, std::vector<std::string>& warnings) const {
        if (disagreeing_ > 0)
            warnings.push_back(std::string(what) + ": " + std::to_string(disagreeing_) +
                               " facet normals are missing, not finite or disagree with the vertex order; "
                               "ignored (normals come from the vertices)");
    }

  private:
    size_t disagreeing_ = 0;
};

void addFacet(Primitive& prim, const Vec3f v[3], size_t facet, const char* what) {
    for (int k = 0; k < 3; ++k)
        if (!isFinite(v[k]))
            throw Error(ErrorCode::InvalidInput, std::string(what) + ": facet " + std::to_string(facet) + " has a coordinate that is not finite");
    uint32_t base = uint32_t(prim.positions.size());
    prim.positions.insert(prim.positions.end(), v, v + 3);
    prim.triangles.push_back({base, base + 1, base + 2});
}

/// Magics' "COLOR=" in the header: the part's colour, or nullopt.
std::optional<Vec4f> magicsPartColor(std::span<const uint8_t> header) {
    static constexpr char key[] = "COLOR=";
    auto it = std::search(header.begin(), header.begin() + 80, key, key + 6);
    if (it == header.begin() + 80 || (header.begin() + 80) - it < 10) return std::nullopt;
    const uint8_t* rgba = &*it + 6;
    return Vec4f{srgb8ToLinear(rgba[0] / 255.f), srgb8ToLinear(rgba[1] / 255.f), srgb8ToLinear(rgba[2] / 255.f),
                 rgba[3] / 255.f};
}

Vec4f color15(unsigned low, unsigned mid, unsigned high) {
    return {srgb8ToLinear(low / 31.f), srgb8ToLinear(mid / 31.f), srgb8ToLinear(high / 31.f), 1};
}

/// Per-facet colours from the attribute words; empty when the file carries none.
std::vector<Vec4f> facetColors(std::span<const uint8_t> bytes, uint32_t n) {
    auto attribute = [&](size_t f) {
        const uint8_t* a = bytes.data() + kBinaryHeader + f * kBinaryFacet + 48;
        return unsigned(a[0]) | unsigned(a[1]) << 8;
    };
    std::vector<Vec4f> colors;
    if (auto part = magicsPartColor(bytes)) {
        colors.resize(n);
        for (size_t f = 0; f < n; ++f) {
            unsigned w = attribute(f);
            colors[f] = (w & 0x8000) ? *part : color15(w & 31, (w >> 5) & 31, (w >> 10) & 31);
        }
        return colors;
    }
    bool any = false;
    for (size_t f = 0; f < n && !any; ++f) any = attribute(f) & 0x8000;
    if (!any) return colors;
    const Vec4f plain{srgb8ToLinear(0.8f), srgb8ToLinear(0.8f), srgb8ToLinear(0.8f), 1};
    colors.resize(n);
    for (size_t f = 0; f < n; ++f) {
        unsigned w = attribute(f);
        Vec4f c = color15((w >> 10) & 31, (w >> 5) & 31, w & 31);  // stored blue-first
        colors[f] = (w & 0x8000) ? c : plain;
    }
    return colors;
}

void loadBinary(std::span<const uint8_t> bytes, Scene& scene, SceneCounter& counter) {
    const uint32_t n = binaryCount(bytes);
    const uint64_t needed = kBinaryHeader + kBinaryFacet * uint64_t(n);
    if (needed > bytes.size())
        throw Error(ErrorCode::InvalidInput, "binary STL: the header claims " + std::to_string(n) + " triangles (" +
                                                 std::to_string(needed) + " bytes) but the file has " +
                                                 std::to_string(bytes.size()) + " bytes");
    if (needed < bytes.size())
        scene.warnings.push_back("binary STL: " + std::to_string(bytes.size() - needed) +
                                 " bytes after the last triangle ignored");
    if (bytes.size() >= 5 && std::memcmp(bytes.data(), "solid", 5) == 0)
        scene.warnings.push_back("binary STL: the header starts with 'solid' like an ASCII file; read as binary by its size");
    counter.addVertices(3 * size_t(n), "STL");
    counter.addStoredTriangles(n, "STL");
    counter.addWorldTriangles(n, "STL");
    Primitive& prim = scene.meshes[0].primitives[0];
    prim.positions.reserve(3 * size_t(n));
    prim.triangles.reserve(n);
    ByteReader in(bytes, kBinaryHeader, false);
    NormalCheck normals;
    for (size_t f = 0; f < n; ++f) {
        float x[12];
        for (float& c : x) c = in.read<float>();
        in.skip(2);
        Vec3f v[3] = {{x[3], x[4], x[5]}, {x[6], x[7], x[8]}, {x[9], x[10], x[11]}};
        addFacet(prim, v, f, "binary STL");
        normals.check({x[0], x[1], x[2]}, v[0], v[1], v[2]);
    }
    normals.warn("binary STL", scene.warnings);
    std::vector<Vec4f> colors = facetColors(bytes, n);
    if (!colors.empty()) {
        prim.colors.resize(prim.positions.size());
        for (size_t f = 0; f < n; ++f) std::fill_n(prim.colors.begin() + 3 * f, 3, colors[f]);
    }
}

class AsciiStlReader {
  public:
    AsciiStlReader(std::span<const uint8_t> bytes, Scene& scene, SceneCounter& counter)
        : in_(bytes), scene_(scene), counter_(counter), limitBytes_(bytes.size()) {}

    void read() {
        Primitive& prim = scene_.meshes[0].primitives[0];
        size_t solids = 0;
        while (!in_.atEnd()) {
            std::string_view word = in_.next();
            if (word != "solid") fail("expected 'solid', found '" + std::string(word.substr(0, 40)) + "'");
            std::string name(in_.restOfLine());
            ++solids;
            if (!readSolid(prim, name)) break;
        }
        if (solids == 0) fail("no 'solid'");
        normals_.warn("ASCII STL", scene_.warnings);
        counter_.addVertices(prim.positions.size(), "STL");
        counter_.addStoredTriangles(prim.triangles.size(), "STL");
        counter_.addWorldTriangles(prim.triangles.size(), "STL");
    }

  private:
    [[noreturn]] void fail(const std::string& why) {
        throw Error(ErrorCode::InvalidInput, "ASCII STL, line " + std::to_string(in_.line()) + ": " + why);
    }

    void expect(std::string_view word) {
        std::string_view got = in_.next();
        if (got.empty()) fail("the file ends inside a facet (expected '" + std::string(word) + "')");
        if (got != word) fail("expected '" + std::string(word) + "', found '" + std::string(got.substr(0, 40)) + "'");
    }

    float number(const char* what) {
        std::string_view t = in_.next();
        double d;
        if (t.empty()) fail(std::string("the file ends inside a facet (expected ") + what + ")");
        if (!parseNumber(t, d)) fail(std::string("expected ") + what + ", found '" + std::string(t.substr(0, 40)) + "'");
        return float(d);
    }

    /// Reads facets up to "endsolid"; false when the file ended first (a warning, the facets kept).
    bool readSolid(Primitive& prim, const std::string& name) {
        for (;;) {
            std::string_view word = in_.next();
            if (word.empty()) {
                scene_.warnings.push_back("ASCII STL: solid '" + name + "' has no 'endsolid'; the facets read are kept");
                return false;
            }
            if (word == "endsolid") {
                std::string end(in_.restOfLine());
                if (!end.empty() && end != name)
                    scene_.warnings.push_back("ASCII STL: 'endsolid " + end + "' closes 'solid " + name + "'");
                return true;
            }
            if (word != "facet") fail("expected 'facet' or 'endsolid', found '" + std::string(word.substr(0, 40)) + "'");
            readFacet(prim);
        }
    }

    void readFacet(Primitive& prim) {
        // The triangle count cannot pass the bytes: every facet takes well over 50 of them.
        if (prim.triangles.size() * 50 > limitBytes_) fail("more facets than the file can hold");
        Vec3f stated{NAN, NAN, NAN};
        std::string_view word = in_.next();
        if (word == "normal") {
            stated.x = number("a normal's x");
            stated.y = number("a normal's y");
            stated.z = number("a normal's z");
            expect("outer");
        } else if (word != "outer") {
            fail("expected 'normal' after 'facet', found '" + std::string(word.substr(0, 40)) + "'");
        }
        expect("loop");
        Vec3f v[3];
        for (int k = 0; k < 3; ++k) {
            std::string_view w = in_.next();
            if (w == "endloop") fail("a facet with " + std::to_string(k) + " vertices (3 needed)");
            if (w != "vertex") fail("expected 'vertex', found '" + std::string(w.substr(0, 40)) + "'");
            v[k] = {number("a vertex's x"), number("a vertex's y"), number("a vertex's z")};
        }
        std::string_view w = in_.next();
        if (w == "vertex") fail("a facet with more than 3 vertices (STL facets are triangles)");
        if (w != "endloop") fail("expected 'endloop', found '" + std::string(w.substr(0, 40)) + "'");
        expect("endfacet");
        addFacet(prim, v, prim.triangles.size(), "ASCII STL");
        normals_.check(stated, v[0], v[1], v[2]);
    }

    TextCursor in_;
    Scene& scene_;
    SceneCounter& counter_;
    size_t limitBytes_;
    NormalCheck normals_;
};

}  // namespace

Scene loadStl(std::span<const uint8_t> bytes, const LoadLimits& limits) {
    if (bytes.size() > limits.maxUploadBytes)
        throw Error(ErrorCode::TooLarge, "model of " + std::to_string(bytes.size()) + " bytes exceeds the limit");
    if (bytes.empty()) throw Error(ErrorCode::InvalidInput, "STL: the file is empty");
    Scene scene;
    scene.format = ModelFormat::Stl;
    scene.meshes.emplace_back();
    scene.meshes[0].primitives.emplace_back();
    SceneCounter counter(limits);
    if (sizeMatchesBinary(bytes) || !startsWithSolid(bytes)) {
        if (bytes.size() < kBinaryHeader)
            throw Error(ErrorCode::InvalidInput, "STL: " + std::to_string(bytes.size()) +
                                                     " bytes are neither ASCII ('solid …') nor binary (84 bytes at least)");
        loadBinary(bytes, scene, counter);
    } else {
        AsciiStlReader(bytes, scene, counter).read();
    }
    Primitive& prim = scene.meshes[0].primitives[0];
    prim.material = 0;
    scene.materials.push_back(plainMaterial(!prim.colors.empty()));
    scene.instances.push_back({0, Mat4f::identity(), false});
    if (prim.triangles.empty()) {
        scene.warnings.push_back("STL: no facets");
        scene.meshes[0].primitives.clear();
    }
    return scene;
}

}  // namespace vantage::engine
