// OFF (Geomview's Object File Format) into a Scene: OFF, COFF, NOFF, CNOFF, STOFF and their
// combinations; '#' comments anywhere; n-gons; per-vertex colours (COFF) and per-face colours.
// Written here: a few dozen lines, and Debian 12 has no C++ OFF reader outside CGAL and VTK.
//
// The file is read line by line: a vertex line is x y z [nx ny nz] [r g b [a]] [s t], a face
// line is n i1 … in [r g b [a]] (colour values over 1 are read as 0-255). The counts line is
// checked against the bytes that remain before anything is allocated. 4OFF, nOFF and binary
// OFF are refused as unsupported.
#include "polygon_soup.hpp"
#include "text_scan.hpp"

#include "vantage/engine/core/error.hpp"
#include "vantage/engine/load/load.hpp"

#include <cmath>
#include <vector>

namespace vantage::engine {
namespace {

[[noreturn]] void fail(size_t line, const std::string& why) {
    throw Error(ErrorCode::InvalidInput, "OFF, line " + std::to_string(line) + ": " + why);
}

/// Lines with their comments removed; blank ones skipped.
class OffLines {
  public:
    explicit OffLines(std::span<const uint8_t> bytes) : in_(bytes) {}
    /// The next non-blank line split into words; empty at the end of the file.
    const std::vector<std::string_view>& next() {
        words_.clear();
        while (words_.empty() && in_.remaining() > 0) {
            std::string_view line = in_.restOfLine();
            ++line_;
            line = line.substr(0, line.find('#'));
            size_t i = 0;
            while (i < line.size()) {
                while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
                size_t start = i;
                while (i < line.size() && !std::isspace(static_cast<unsigned char>(line[i]))) ++i;
                if (i > start) words_.push_back(line.substr(start, i - start));
            }
        }
        return words_;
    }
    size_t line() const { return line_; }
    size_t remaining() const { return in_.remaining(); }

  private:
    TextCursor in_;
    std::vector<std::string_view> words_;
    size_t line_ = 0;
};

struct OffKeyword {
    bool colors = false, normals = false, texcoords = false;
};

double number(std::string_view t, size_t line, const char* what) {
    double d;
    if (!parseNumber(t, d)) fail(line, std::string("expected ") + what + ", found '" + std::string(t.substr(0, 40)) + "'");
    return d;
}

uint64_t count(std::string_view t, size_t line, const char* what) {
    int64_t n;
    if (!parseInteger(t, n) || n < 0) fail(line, std::string("expected ") + what + ", found '" + std::string(t.substr(0, 40)) + "'");
    return uint64_t(n);
}

/// Colour values from `first` on: 3 or 4 of them, 0-1 floats or 0-255 integers. nullopt when absent.
std::optional<Vec4f> colorAt(const std::vector<std::string_view>& w, size_t first, size_t line) {
    if (w.size() < first + 3) return std::nullopt;
    double c[4] = {0, 0, 0, 1};
    const size_t n = std::min<size_t>(4, w.size() - first);
    bool bytes = false;
    for (size_t k = 0; k < n; ++k) {
        c[k] = number(w[first + k], line, "a colour value");
        bytes |= c[k] > 1;
    }
    const double scale = bytes ? 1 / 255.0 : 1;
    return Vec4f{srgb8ToLinear(float(c[0] * scale)), srgb8ToLinear(float(c[1] * scale)), srgb8ToLinear(float(c[2] * scale)),
                 std::isfinite(c[3]) ? std::fmin(std::fmax(float(c[3] * (n == 4 ? scale : 1)), 0.f), 1.f) : 1.f};
}

}  // namespace

Scene loadOff(std::span<const uint8_t> bytes, const LoadLimits& limits) {
    if (bytes.size() > limits.maxUploadBytes)
        throw Error(ErrorCode::TooLarge, "model of " + std::to_string(bytes.size()) + " bytes exceeds the limit");
    OffLines lines(bytes);
    std::vector<std::string_view> w = lines.next();
    if (w.empty()) fail(lines.line(), "the file is empty");
    // The keyword, [ST][C][N]OFF; some writers glue the vertex count to it ("OFF8 6 12").
    std::string_view key = w[0];
    size_t at = key.find("OFF");
    if (at == std::string_view::npos) fail(lines.line(), "the file does not start with OFF");
    OffKeyword kw;
    for (std::string_view prefix = key.substr(0, at); char c : prefix) {
        if (c == 'C') kw.colors = true;
        else if (c == 'N') kw.normals = true;
        else if (c == 'S' || c == 'T') kw.texcoords = true;
        else if (c == '4' || c == 'n')
            throw Error(ErrorCode::Unsupported, "OFF: '" + std::string(key) + "' (4-D or n-D vertices) is not supported");
        else fail(lines.line(), "unknown keyword '" + std::string(key.substr(0, 40)) + "'");
    }
    std::vector<std::string_view> counts(w.begin() + 1, w.end());
    if (key.size() > at + 3) counts.insert(counts.begin(), key.substr(at + 3));
    if (!counts.empty() && counts[0] == "BINARY") throw Error(ErrorCode::Unsupported, "OFF: binary OFF is not supported");
    if (counts.empty()) counts = lines.next();
    if (counts.size() < 2) fail(lines.line(), "expected the counts line 'vertices faces [edges]'");
    const uint64_t nV = count(counts[0], lines.line(), "a vertex count"), nF = count(counts[1], lines.line(), "a face count");
    // A vertex line takes at least 6 bytes ("0 0 0\n"), a face line at least 8 ("3 0 1 2\n").
    if (nV > lines.remaining() / 6 || nF > lines.remaining() / 8 || nV * 6 + nF * 8 > lines.remaining() + 1)
        fail(lines.line(), "the counts (" + std::to_string(nV) + " vertices, " + std::to_string(nF) +
                               " faces) need more bytes than the " + std::to_string(lines.remaining()) + " left");
    if (nV > limits.maxVertices)
        throw Error(ErrorCode::TooLarge, "OFF: " + std::to_string(nV) + " vertices exceed the limit of " + std::to_string(limits.maxVertices));
    if (nF > limits.maxTriangles)
        throw Error(ErrorCode::TooLarge, "OFF: " + std::to_string(nF) + " faces exceed the limit of " + std::to_string(limits.maxTriangles));

    PolygonSoup soup;
    soup.positions.resize(nV);
    if (kw.normals) soup.normals.resize(nV);
    if (kw.colors) soup.colors.resize(nV);
    for (size_t v = 0; v < nV; ++v) {
        const auto& vw = lines.next();
        const size_t line = lines.line();
        const size_t needed = 3 + (kw.normals ? 3 : 0);
        if (vw.size() < needed) fail(line, vw.empty() ? "the file ends inside the vertices (truncated)" : "a vertex needs " + std::to_string(needed) + " values");
        soup.positions[v] = {float(number(vw[0], line, "x")), float(number(vw[1], line, "y")), float(number(vw[2], line, "z"))};
        if (kw.normals) soup.normals[v] = {float(number(vw[3], line, "nx")), float(number(vw[4], line, "ny")), float(number(vw[5], line, "nz"))};
        if (kw.colors) {
            auto c = colorAt(vw, needed, line);
            if (!c) fail(line, "a COFF vertex needs a colour (r g b [a])");
            soup.colors[v] = *c;
        }
    }
    soup.faceEnd.reserve(nF);
    bool faceColors = false;
    std::vector<Vec4f> colors;
    const size_t cornerBudget = 3 * limits.maxTriangles;
    for (size_t f = 0; f < nF; ++f) {
        const auto& fw = lines.next();
        const size_t line = lines.line();
        if (fw.empty()) fail(line, "the file ends inside the faces (truncated)");
        const uint64_t n = count(fw[0], line, "a face's corner count");
        if (fw.size() < n + 1) fail(line, "a face of " + std::to_string(n) + " corners lists " + std::to_string(fw.size() - 1));
        if (soup.corners.size() + n > cornerBudget) throw Error(ErrorCode::TooLarge, "OFF: more face corners than the triangle limit allows");
        for (size_t k = 0; k < n; ++k) {
            uint64_t index = count(fw[1 + k], line, "a vertex index");
            if (index >= nV) fail(line, "vertex index " + std::to_string(index) + " of " + std::to_string(nV));
            soup.corners.push_back(uint32_t(index));
        }
        soup.faceEnd.push_back(uint32_t(soup.corners.size()));
        auto c = colorAt(fw, size_t(n) + 1, line);
        faceColors |= c.has_value();
        colors.push_back(c.value_or(Vec4f{srgb8ToLinear(0.8f), srgb8ToLinear(0.8f), srgb8ToLinear(0.8f), 1}));
    }
    if (faceColors) soup.faceColors = std::move(colors);
    Scene scene = sceneFromSoup(std::move(soup), ModelFormat::Off, "OFF", limits);
    if (!lines.next().empty()) scene.warnings.insert(scene.warnings.begin(), "OFF: text after the last face ignored");
    return scene;
}

}  // namespace vantage::engine
