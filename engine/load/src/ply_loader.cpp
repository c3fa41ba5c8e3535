// PLY into a Scene: ASCII, binary little and big endian. Our own reader, because Debian 12
// packages no PLY reading library for C++ (VTK and PCL read it inside far larger stacks).
//
// The header is parsed into plain structs first; then every element is read in order, the
// `vertex`, `face` and `tristrips` elements into a PolygonSoup, any other element (and any other
// property) skipped by its size. Triangle strips are what older scanners wrote (the Stanford and
// Cyberware scans, igea): one list per strip, -1 restarting it, the winding alternating along
// it. Each element's count is checked against the bytes that remain before anything is
// allocated for it: a binary row takes at least its fixed-size bytes, an ASCII row at least two
// bytes per value. An ASCII row ends with its line: values beyond the header's
// properties are skipped with a warning (some writers emit them).
#include "polygon_soup.hpp"
#include "text_scan.hpp"

#include "vantage/engine/core/error.hpp"
#include "vantage/engine/load/load.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>

namespace vantage::engine {
namespace {

enum class PlyType { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

std::optional<PlyType> plyType(std::string_view name) {
    static constexpr std::pair<std::string_view, PlyType> kTypes[] = {
        {"char", PlyType::Int8},     {"int8", PlyType::Int8},       {"uchar", PlyType::UInt8},
        {"uint8", PlyType::UInt8},   {"short", PlyType::Int16},     {"int16", PlyType::Int16},
        {"ushort", PlyType::UInt16}, {"uint16", PlyType::UInt16},   {"int", PlyType::Int32},
        {"int32", PlyType::Int32},   {"uint", PlyType::UInt32},     {"uint32", PlyType::UInt32},
        {"float", PlyType::Float32}, {"float32", PlyType::Float32}, {"double", PlyType::Float64},
        {"float64", PlyType::Float64}};
    for (auto [n, t] : kTypes)
        if (n == name) return t;
    return std::nullopt;
}

size_t typeSize(PlyType t) {
    switch (t) {
        case PlyType::Int8: case PlyType::UInt8: return 1;
        case PlyType::Int16: case PlyType::UInt16: return 2;
        case PlyType::Int32: case PlyType::UInt32: case PlyType::Float32: return 4;
        case PlyType::Float64: return 8;
    }
    return 1;
}

bool isFloatType(PlyType t) { return t == PlyType::Float32 || t == PlyType::Float64; }

struct PlyProperty {
    std::string name;
    PlyType type = PlyType::Float32;  // of the value, or of a list's entries
    bool list = false;
    PlyType countType = PlyType::UInt8;
};

struct PlyElement {
    std::string name;
    uint64_t count = 0;
    std::vector<PlyProperty> properties;
};

enum class PlyEncoding { Ascii, BinaryLittle, BinaryBig };

struct PlyHeader {
    PlyEncoding encoding = PlyEncoding::Ascii;
    std::vector<PlyElement> elements;
    size_t bodyOffset = 0;
};

[[noreturn]] void fail(const std::string& why) { throw Error(ErrorCode::InvalidInput, "PLY: " + why); }

std::vector<std::string_view> words(std::string_view line) {
    std::vector<std::string_view> out;
    size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
        size_t start = i;
        while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
        if (i > start) out.push_back(line.substr(start, i - start));
    }
    return out;
}

PlyHeader parseHeader(std::span<const uint8_t> bytes) {
    std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    PlyHeader h;
    size_t pos = 0, lineNo = 0;
    bool sawFormat = false;
    for (;;) {
        size_t nl = text.find('\n', pos);
        if (nl == std::string_view::npos) fail("the header has no 'end_header' line");
        std::string_view line = text.substr(pos, nl - pos);
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        pos = nl + 1;
        ++lineNo;
        auto w = words(line);
        const std::string where = "header line " + std::to_string(lineNo) + ": ";
        if (lineNo == 1) {
            if (w.size() != 1 || w[0] != "ply") fail("the file does not start with 'ply'");
            continue;
        }
        if (w.empty() || w[0] == "comment" || w[0] == "obj_info") continue;
        if (w[0] == "end_header") break;
        if (w[0] == "format") {
            if (w.size() < 2) fail(where + "'format' without an encoding");
            if (w[1] == "ascii") h.encoding = PlyEncoding::Ascii;
            else if (w[1] == "binary_little_endian") h.encoding = PlyEncoding::BinaryLittle;
            else if (w[1] == "binary_big_endian") h.encoding = PlyEncoding::BinaryBig;
            else fail(where + "unknown format '" + std::string(w[1].substr(0, 40)) + "'");
            sawFormat = true;
        } else if (w[0] == "element") {
            int64_t count;
            if (w.size() != 3 || !parseInteger(w[2], count) || count < 0)
                fail(where + "expected 'element NAME COUNT'");
            h.elements.push_back({std::string(w[1]), uint64_t(count), {}});
        } else if (w[0] == "property") {
            if (h.elements.empty()) fail(where + "a property before any element");
            PlyProperty p;
            if (w.size() == 5 && w[1] == "list") {
                auto ct = plyType(w[2]), vt = plyType(w[3]);
                if (!ct || !vt || isFloatType(*ct)) fail(where + "bad list types '" + std::string(w[2]) + " " + std::string(w[3]) + "'");
                p = {std::string(w[4]), *vt, true, *ct};
            } else if (w.size() == 3) {
                auto t = plyType(w[1]);
                if (!t) fail(where + "unknown property type '" + std::string(w[1].substr(0, 40)) + "'");
                p = {std::string(w[2]), *t, false, PlyType::UInt8};
            } else {
                fail(where + "expected 'property TYPE NAME' or 'property list COUNT_TYPE TYPE NAME'");
            }
            h.elements.back().properties.push_back(std::move(p));
        } else {
            fail(where + "unknown keyword '" + std::string(w[0].substr(0, 40)) + "'");
        }
    }
    if (!sawFormat) fail("the header has no 'format' line");
    h.bodyOffset = pos;
    return h;
}

/// The values of a PLY body, one at a time, in either encoding.
class PlySource {
  public:
    virtual ~PlySource() = default;
    virtual double scalar(PlyType) = 0;
    virtual size_t remaining() const = 0;
    /// The fewest bytes a row of `e` can take in this encoding.
    virtual uint64_t minRowBytes(const PlyElement& e) const = 0;
    /// The fewest bytes `n` values of type `t` can take.
    virtual uint64_t minBytes(PlyType t, uint64_t n) const = 0;
    /// After a row: ASCII rows end with their line (values beyond the header's are counted and skipped).
    virtual void endRow() {}
    size_t rowsWithExtraValues = 0;
};

class BinarySource : public PlySource {
  public:
    BinarySource(std::span<const uint8_t> bytes, size_t offset, bool bigEndian) : in_(bytes, offset, bigEndian) {}
    double scalar(PlyType t) override {
        if (!in_.has(typeSize(t))) fail("the file ends inside the data (truncated)");
        switch (t) {
            case PlyType::Int8: return in_.read<int8_t>();
            case PlyType::UInt8: return in_.read<uint8_t>();
            case PlyType::Int16: return in_.read<int16_t>();
            case PlyType::UInt16: return in_.read<uint16_t>();
            case PlyType::Int32: return in_.read<int32_t>();
            case PlyType::UInt32: return in_.read<uint32_t>();
            case PlyType::Float32: return in_.read<float>();
            case PlyType::Float64: return in_.read<double>();
        }
        return 0;
    }
    size_t remaining() const override { return in_.remaining(); }
    uint64_t minRowBytes(const PlyElement& e) const override {
        uint64_t n = 0;
        for (const auto& p : e.properties) n += typeSize(p.list ? p.countType : p.type);
        return n;
    }
    uint64_t minBytes(PlyType t, uint64_t n) const override { return n * typeSize(t); }

  private:
    ByteReader in_;
};

class AsciiSource : public PlySource {
  public:
    AsciiSource(std::span<const uint8_t> bytes, size_t offset) : in_(bytes.subspan(offset)) {}
    double scalar(PlyType) override {
        std::string_view t = in_.next();
        if (t.empty()) fail("the file ends inside the data (truncated)");
        double d;
        if (!parseNumber(t, d)) fail("'" + std::string(t.substr(0, 40)) + "' is not a number");
        return d;
    }
    size_t remaining() const override { return in_.remaining(); }
    uint64_t minRowBytes(const PlyElement& e) const override { return 2 * e.properties.size(); }
    uint64_t minBytes(PlyType, uint64_t n) const override { return n > 0 ? 2 * n - 1 : 0; }
    void endRow() override {
        if (!in_.restOfLine().empty()) ++rowsWithExtraValues;
    }

  private:
    TextCursor in_;
};

struct VertexLayout {
    std::array<int, 3> position{-1, -1, -1}, normal{-1, -1, -1};
    std::array<int, 4> color{-1, -1, -1, -1};
    bool colorIsFloat = false;
};

VertexLayout vertexLayout(const PlyElement& e) {
    VertexLayout l;
    auto find = [&](std::initializer_list<std::string_view> names) {
        for (size_t i = 0; i < e.properties.size(); ++i)
            for (auto n : names)
                if (!e.properties[i].list && e.properties[i].name == n) return int(i);
        return -1;
    };
    l.position = {find({"x"}), find({"y"}), find({"z"})};
    l.normal = {find({"nx"}), find({"ny"}), find({"nz"})};
    l.color = {find({"red", "diffuse_red", "r"}), find({"green", "diffuse_green", "g"}),
               find({"blue", "diffuse_blue", "b"}), find({"alpha", "diffuse_alpha", "a"})};
    if (l.color[0] >= 0) l.colorIsFloat = isFloatType(e.properties[size_t(l.color[0])].type);
    return l;
}

/// sRGB-encoded colour values to linear: 8-bit ones through a table (a pow per value costs as
/// much as the rest of a coloured vertex's reading).
class ColorDecoder {
  public:
    ColorDecoder() {
        for (int i = 0; i < 256; ++i) linear_[size_t(i)] = srgb8ToLinear(float(i) / 255.f);
    }
    Vec4f operator()(const std::vector<double>& row, const VertexLayout& l) const {
        auto channel = [&](int i) {
            double v = row[size_t(i)];
            if (!l.colorIsFloat && v >= 0 && v <= 255 && v == double(int(v))) return linear_[size_t(v)];
            return srgb8ToLinear(l.colorIsFloat ? float(v) : float(v / 255.0));
        };
        float alpha = 1.f;
        if (l.color[3] >= 0) {
            double a = row[size_t(l.color[3])];
            alpha = float(l.colorIsFloat ? a : a / 255.0);
            alpha = std::isfinite(alpha) ? std::fmin(std::fmax(alpha, 0.f), 1.f) : 1.f;
        }
        return {channel(l.color[0]), channel(l.color[1]), channel(l.color[2]), alpha};
    }

  private:
    std::array<float, 256> linear_;
};

class PlyReader {
  public:
    PlyReader(const PlyHeader& header, PlySource& in, const LoadLimits& limits)
        : header_(header), in_(in), limits_(limits) {}

    PolygonSoup read() {
        bool sawVertex = false, sawStrips = false;
        for (const auto& e : header_.elements) {
            checkCount(e);
            if (e.name == "vertex" && !sawVertex) {
                sawVertex = true;
                readVertices(e);
            } else if (e.name == "face" && soup_.faceEnd.empty()) {
                readFaces(e);
            } else if (e.name == "tristrips" && !sawStrips) {
                sawStrips = true;
                readStrips(e);
            } else {
                skip(e);
            }
        }
        if (!sawVertex) warnings.push_back("PLY: no 'vertex' element");
        if (in_.rowsWithExtraValues > 0)
            warnings.push_back("PLY: " + std::to_string(in_.rowsWithExtraValues) +
                               " rows hold more values than the header declares; the extra values were ignored");
        return std::move(soup_);
    }

  private:
    void checkCount(const PlyElement& e) {
        if (e.count == 0 || e.properties.empty()) return;
        uint64_t row = in_.minRowBytes(e);
        if (row > 0 && e.count > (in_.remaining() + 1) / row)
            fail("element '" + e.name + "' declares " + std::to_string(e.count) + " rows, more than the " +
                 std::to_string(in_.remaining()) + " bytes left can hold");
    }

    /// A list's length, checked: the entries must fit in the bytes that remain.
    size_t listLength(const PlyProperty& p, const std::string& element, size_t row) {
        double n = in_.scalar(p.countType);
        auto where = [&] { return element + " " + std::to_string(row) + ", list '" + p.name + "': "; };
        if (!(n >= 0) || n != std::floor(n)) fail(where() + "length " + std::to_string(n) + " is not a count");
        if (n > double(in_.remaining()) || in_.minBytes(p.type, uint64_t(n)) > in_.remaining()) {
            char count[32];  // %.0f: a length beyond 2^64 has no integer type to convert to
            std::snprintf(count, sizeof count, "%.0f", n);
            fail(where() + count + " entries run past the end of the file");
        }
        return size_t(n);
    }

    void readVertices(const PlyElement& e) {
        VertexLayout l = vertexLayout(e);
        for (int i : l.position)
            if (i < 0) fail("the vertex element has no x, y and z");
        if (e.count > limits_.maxVertices)
            throw Error(ErrorCode::TooLarge, "PLY: " + std::to_string(e.count) + " vertices exceed the limit of " +
                                                 std::to_string(limits_.maxVertices));
        const bool hasNormals = l.normal[0] >= 0 && l.normal[1] >= 0 && l.normal[2] >= 0;
        const bool hasColors = l.color[0] >= 0 && l.color[1] >= 0 && l.color[2] >= 0;
        soup_.positions.resize(e.count);
        if (hasNormals) soup_.normals.resize(e.count);
        if (hasColors) soup_.colors.resize(e.count);
        std::vector<double> row(e.properties.size());
        for (size_t v = 0; v < e.count; ++v) {
            readRow(e, row, v);
            in_.endRow();
            auto at = [&](int i) { return float(row[size_t(i)]); };
            soup_.positions[v] = {at(l.position[0]), at(l.position[1]), at(l.position[2])};
            if (hasNormals) soup_.normals[v] = {at(l.normal[0]), at(l.normal[1]), at(l.normal[2])};
            if (hasColors) {
                soup_.colors[v] = decodeColor_(row, l);
            }
        }
    }

    /// Scalars of one row into `row` (lists skipped); the vertex element has no lists we use.
    void readRow(const PlyElement& e, std::vector<double>& row, size_t index) {
        for (size_t i = 0; i < e.properties.size(); ++i) {
            const PlyProperty& p = e.properties[i];
            if (p.list) {
                size_t n = listLength(p, e.name, index);
                for (size_t k = 0; k < n; ++k) in_.scalar(p.type);
            } else {
                row[i] = in_.scalar(p.type);
            }
        }
    }

    /// The element's vertex_indices (or vertex_index) list; -1 when it has none, after skipping
    /// the element with a warning that its `what` are ignored.
    int indexListOrSkip(const PlyElement& e, const char* what) {
        int indices = -1;
        for (size_t i = 0; i < e.properties.size(); ++i)
            if (e.properties[i].list && (e.properties[i].name == "vertex_indices" || e.properties[i].name == "vertex_index"))
                indices = int(i);
        if (indices < 0) {
            skip(e);
            warnings.push_back("PLY: the " + e.name + " element has no vertex_indices list; " + what + " ignored");
        }
        return indices;
    }

    /// A vertex index as read (a double), checked: a whole number in [0, 2^32 - 1).
    uint32_t vertexIndex(double index, const std::string& where) {
        if (!(index >= 0) || index >= 4294967295.0 || index != std::floor(index))
            fail(where + ": vertex index " + std::to_string(index) + " is not valid");
        return uint32_t(index);
    }

    void readFaces(const PlyElement& e) {
        const int indices = indexListOrSkip(e, "faces");
        if (indices < 0) return;
        if (e.count > limits_.maxTriangles)
            throw Error(ErrorCode::TooLarge, "PLY: " + std::to_string(e.count) + " faces exceed the limit of " +
                                                 std::to_string(limits_.maxTriangles));
        VertexLayout l = vertexLayout(e);
        const bool faceColors = l.color[0] >= 0 && l.color[1] >= 0 && l.color[2] >= 0;
        soup_.faceEnd.reserve(e.count);
        if (faceColors) soup_.faceColors.reserve(e.count);
        std::vector<double> row(e.properties.size());
        const size_t cornerBudget = 3 * limits_.maxTriangles;
        for (size_t f = 0; f < e.count; ++f) {
            for (size_t i = 0; i < e.properties.size(); ++i) {
                const PlyProperty& p = e.properties[i];
                if (!p.list) {
                    row[i] = in_.scalar(p.type);
                    continue;
                }
                size_t n = listLength(p, e.name, f);
                if (int(i) != indices) {
                    for (size_t k = 0; k < n; ++k) in_.scalar(p.type);
                    continue;
                }
                if (soup_.corners.size() + n > cornerBudget)
                    throw Error(ErrorCode::TooLarge, "PLY: more face corners than the triangle limit allows");
                for (size_t k = 0; k < n; ++k) soup_.corners.push_back(vertexIndex(in_.scalar(p.type), "face " + std::to_string(f)));
            }
            in_.endRow();
            soup_.faceEnd.push_back(uint32_t(soup_.corners.size()));
            if (faceColors)
                soup_.faceColors.push_back(decodeColor_(row, l));
        }
    }

    /// Each strip's triangles as faces: the k-th triangle of a run is (s[k], s[k+1], s[k+2]),
    /// its first two corners swapped when k is odd, so every triangle keeps the strip's winding.
    /// -1 ends a run; triangles with a repeated corner (the strip's joins) are dropped.
    void readStrips(const PlyElement& e) {
        const int indices = indexListOrSkip(e, "strips");
        if (indices < 0) return;
        const size_t cornerBudget = 3 * limits_.maxTriangles;
        if (!soup_.faceColors.empty()) {  // strips carry no colours, and faces and colours must pair up
            soup_.faceColors.clear();
            warnings.push_back("PLY: the face colours were dropped: the tristrips element has none");
        }
        for (size_t r = 0; r < e.count; ++r) {
            for (size_t i = 0; i < e.properties.size(); ++i) {
                const PlyProperty& p = e.properties[i];
                const size_t n = p.list ? listLength(p, e.name, r) : 1;
                if (int(i) != indices) {
                    for (size_t k = 0; k < n; ++k) in_.scalar(p.type);
                    continue;
                }
                uint32_t window[2] = {0, 0};
                size_t run = 0;  // corners since the last restart
                for (size_t k = 0; k < n; ++k) {
                    const double value = in_.scalar(p.type);
                    if (value == -1) {
                        run = 0;
                        continue;
                    }
                    const uint32_t v = vertexIndex(value, "strip " + std::to_string(r));
                    if (run >= 2 && window[0] != window[1] && window[1] != v && window[0] != v) {
                        if (soup_.corners.size() + 3 > cornerBudget)
                            throw Error(ErrorCode::TooLarge, "PLY: more strip triangles than the triangle limit allows");
                        const bool odd = (run - 2) % 2 == 1;
                        soup_.corners.insert(soup_.corners.end(), {odd ? window[1] : window[0], odd ? window[0] : window[1], v});
                        soup_.faceEnd.push_back(uint32_t(soup_.corners.size()));
                    }
                    window[0] = window[1], window[1] = v, ++run;
                }
            }
            in_.endRow();
        }
    }

    void skip(const PlyElement& e) {
        if (e.properties.empty()) return;
        for (size_t r = 0; r < e.count; ++r) {
            for (const auto& p : e.properties) {
                size_t n = p.list ? listLength(p, e.name, r) : 1;
                for (size_t k = 0; k < n; ++k) in_.scalar(p.type);
            }
            in_.endRow();
        }
    }

  public:
    std::vector<std::string> warnings;

  private:
    const PlyHeader& header_;
    PlySource& in_;
    const LoadLimits& limits_;
    PolygonSoup soup_;
    ColorDecoder decodeColor_;
};

}  // namespace

Scene loadPly(std::span<const uint8_t> bytes, const LoadLimits& limits) {
    if (bytes.size() > limits.maxUploadBytes)
        throw Error(ErrorCode::TooLarge, "model of " + std::to_string(bytes.size()) + " bytes exceeds the limit");
    PlyHeader header = parseHeader(bytes);
    std::unique_ptr<PlySource> source;
    if (header.encoding == PlyEncoding::Ascii) source = std::make_unique<AsciiSource>(bytes, header.bodyOffset);
    else source = std::make_unique<BinarySource>(bytes, header.bodyOffset, header.encoding == PlyEncoding::BinaryBig);
    PlyReader reader(header, *source, limits);
    PolygonSoup soup = reader.read();
    Scene scene = sceneFromSoup(std::move(soup), ModelFormat::Ply, "PLY", limits);
    scene.warnings.insert(scene.warnings.begin(), reader.warnings.begin(), reader.warnings.end());
    return scene;
}

}  // namespace vantage::engine
