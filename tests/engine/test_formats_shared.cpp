// Every STL, PLY, OFF and 3MF file of ../shared/models/MANIFEST-formats.md: valid files give the
// counts the manifest declares (or the difference is listed below with its reason), "must fail"
// files give a clear error or a warning, none crashes. Skips with a message when ../shared is absent.
#include "vantage/engine/core/error.hpp"
#include "vantage/engine/load/load.hpp"
#include "vantage/engine/mesh/prepare.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>

using namespace vantage::engine;
namespace fs = std::filesystem;

namespace {

fs::path modelsDir() {
    if (const char* env = std::getenv("VANTAGE_SHARED_MODELS")) return env;
    return fs::path(VANTAGE_SOURCE_DIR) / ".." / "shared" / "models";
}

struct FormatRow {
    std::string path, format;
    std::optional<size_t> vertices, faces;
    bool mustFail = false;
};

std::optional<size_t> count(const std::string& cell) {
    if (cell.empty() || !std::isdigit(static_cast<unsigned char>(cell[0]))) return std::nullopt;
    for (char c : cell)
        if (!std::isdigit(static_cast<unsigned char>(c))) return std::nullopt;  // "OFF8": not a count
    return std::stoul(cell);
}

std::vector<FormatRow> readFormatsManifest(const fs::path& file) {
    std::vector<FormatRow> rows;
    std::ifstream in(file);
    std::regex row(R"(^\| `([^`]+)` \| ([^|]*) \| (\d+) \| ([^|]*) \| ([^|]*) \| ([^|]*)\|\s*$)");
    for (std::string line; std::getline(in, line);) {
        std::smatch m;
        if (!std::regex_match(line, m, row)) continue;
        auto trim = [](std::string s) {
            while (!s.empty() && s.back() == ' ') s.pop_back();
            return s;
        };
        rows.push_back({m[1], trim(m[2]), count(trim(m[4])), count(trim(m[5])), trim(m[6]).find("must fail") != std::string::npos});
    }
    return rows;
}

Scene loadFile(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    MemoryFileSet files;
    files.add(p.filename().string(), std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), {}));
    return loadScene(files, p.filename().string());
}

/// Vertices the loader dropped, from its warnings ("N vertices that no face uses"); a point
/// cloud keeps every vertex as a point.
size_t droppedVertices(const Scene& s) {
    std::regex unused(R"((\d+) vertices that no face uses)");
    size_t n = 0;
    for (const auto& w : s.warnings) {
        std::smatch m;
        if (std::regex_search(w, m, unused)) n += std::stoul(m[1]);
    }
    return n;
}

// Where the stored counts differ from the manifest's, and why: {vertices, triangles}, -1 = as declared.
struct Expected {
    long vertices = -1, triangles = -1;
    const char* why;
};
const std::string kVerify = "3mf-samples/validation_tests/_archive/3mf-Verify/";
const std::map<std::string, Expected> kDifferences = {
    // n-gons: the manifest counts faces, the scene holds their triangles.
    {"trimesh-models/cube_blender_uv.ply", {-1, 12, "6 quads"}},
    {"trimesh-models/plane.ply", {-1, 2, "one quad"}},
    {"trimesh-models/multi.ply", {-1, 2, "one quad"}},
    // Colours that differ at a shared vertex: each face gets vertices of its own.
    {"trimesh-models/comments.off", {24, 12, "6 quads of 6 face colours"}},
    {"trimesh-models/whitespace.off", {24, 12, "6 quads of 6 face colours"}},
    {"trimesh-models/counterX.3MF", {24240, -1, "per-triangle colours on some objects"}},
    {"3mf-samples/examples/material/multiprop-opaque.3mf", {36, -1, "per-triangle colours"}},
    {"3mf-samples/examples/material/rhombicuboctahedron_color.3mf", {3 * 44, -1, "per-triangle colours"}},
    {"3mf-samples/examples/material/sphere_logo.3mf", {9096, -1, "per-triangle colours"}},
    {kVerify + "MUSTPASS/MUSTPASS_Chapter3.4.2_MetaData_Resources_Build.3mf", {36, -1, "per-triangle colours"}},
    {kVerify + "MUSTPASS/MUSTPASS_Chapter5.1a_MaterialResources_CompositeAndMultiProperties.3mf", {36, -1, "per-triangle colours"}},
    {kVerify + "MUSTPASS/MUSTPASS_Chapter5.1b_MaterialResources_MultiObjects_CompositeAndMultiProperties.3mf", {72, -1, "per-triangle colours"}},
    {kVerify + "MUSTPASS/MUSTPASS_Chapter5.1c_MaterialResources_sRGB_RGB_Colors.3mf", {36, -1, "per-triangle colours"}},
    // What the build does not show.
    {kVerify + "MUSTPASS/MUSTPASS_Chapter3.4.3a_MustNotOutputNonReferencedObjects.3mf", {36, 12, "the build places one of the two objects, whose triangle colours differ"}},
    {kVerify + "MUSTPASS/MUSTPASS_Chapter4.1_ExplicitSupport.3mf", {204, 404, "objects of type support are not shown"}},
    {"3mf-samples/examples/beam_lattice/spinal_implant.3mf", {2818, -1, "the lattice object's 7272 beam vertices are not shown"}},
    {"3mf-samples/examples/slices/box_sliced.3mf", {8, -1, "the manifest's V counts the slices' vertices too"}},
    {"3mf-samples/examples/slices/cube_gears_sliced.3mf", {136, -1, "the slices' vertices"}},
    {"3mf-samples/examples/slices/sphere_sliced.3mf", {8, -1, "the slices' vertices"}},
    {"3mf-samples/examples/slices/torus_sliced.3mf", {8, -1, "the slices' vertices"}},
};

// Valid files refused, with the reason; each must be refused with exactly this code.
const std::map<std::string, std::pair<ErrorCode, const char*>> kRefusedValid = {
    {"3mf-samples/examples/beam_lattice/variable_voronoi.3mf",
     {ErrorCode::Unsupported, "its build places only the beam lattice (the 12 triangles are of an unplaced object)"}},
    {"3mf-samples/examples/beam_lattice/pyramid.3mf", {ErrorCode::Unsupported, "a beam lattice only"}},
    {"3mf-samples/examples/material/multiprop-metallic.3mf",
     {ErrorCode::InvalidInput, "lib3mf 1.8.1 does not know the 2019 materials namespace it uses ('Could not get XML Namespace')"}},
    {"3mf-samples/examples/material/multiprop-translucent.3mf", {ErrorCode::InvalidInput, "the same namespace"}},
    {"npm-stl-models/misc/multiWordName.bin.stl",
     {ErrorCode::Unprocessable, "mangled by a text conversion (UTF-8 replacement bytes inside its floats): every triangle collapses"}},
};

// "Must fail" files this loader reads without complaint, and why that is right for a thumbnail.
const std::map<std::string, const char*> kAcceptedMustFail = {
    {"npm-stl-models/broken/missingFace.ascii.stl", "well-formed STL of an open surface (a tetrahedron missing a face)"},
    {"npm-stl-models/broken/singleFace.ascii.stl", "well-formed STL of one triangle, as polytopes/triangle.ascii.stl"},
};

class FormatsSharedModels : public ::testing::Test {
  protected:
    void SetUp() override {
        if (!fs::exists(modelsDir() / "MANIFEST-formats.md"))
            GTEST_SKIP() << "../shared/models/MANIFEST-formats.md is absent (" << modelsDir() << "); format-suite tests skipped";
    }
};

}  // namespace

TEST_F(FormatsSharedModels, EveryFileLoadsAsDeclaredOrFailsClearly) {
    auto rows = readFormatsManifest(modelsDir() / "MANIFEST-formats.md");
    ASSERT_GE(rows.size(), 150u);
    size_t loaded = 0, failed = 0, warned = 0;
    for (const auto& row : rows) {
        SCOPED_TRACE(row.path);
        Scene s;
        std::optional<Error> error;
        try {
            s = loadFile(modelsDir() / row.path);
            if (s.storedTriangleCount() > 0 || s.worldPointCount() > 1) prepare(s);
        } catch (const Error& e) {
            error = e;
        }
        if (error) {
            EXPECT_NE(error->code(), ErrorCode::Internal) << error->what();
            EXPECT_GT(std::string(error->what()).size(), 10u);
        }
        if (std::getenv("VANTAGE_FORMATS_VERBOSE"))
            std::printf("%s: %s\n", row.path.c_str(), error ? error->what() : s.warnings.empty() ? "ok" : s.warnings[0].c_str());
        if (row.mustFail) {
            if (error) ++failed;
            else if (!s.warnings.empty()) ++warned;
            else EXPECT_TRUE(kAcceptedMustFail.count(row.path)) << "a must-fail file loaded without a warning";
            continue;
        }
        auto refused = kRefusedValid.find(row.path);
        if (refused != kRefusedValid.end()) {
            EXPECT_TRUE(error && error->code() == refused->second.first) << refused->second.second;
            continue;
        }
        if (error) {
            ADD_FAILURE() << "a valid file was refused: " << error->what();
            continue;
        }
        ++loaded;
        // The slices samples carry a slice stack beside a stand-in mesh: the user is told.
        if (row.path.find("/slices/") != std::string::npos)
            EXPECT_TRUE(std::any_of(s.warnings.begin(), s.warnings.end(),
                                    [](const std::string& w) { return w.find("slice stacks") != std::string::npos; }));
        auto known = kDifferences.find(row.path);
        Expected expected{row.vertices ? long(*row.vertices) : -1, row.faces ? long(*row.faces) : -1, "as declared"};
        if (known != kDifferences.end()) {
            if (known->second.vertices >= 0) expected.vertices = known->second.vertices;
            if (known->second.triangles >= 0) expected.triangles = known->second.triangles;
            expected.why = known->second.why;
        }
        if (expected.triangles >= 0) EXPECT_EQ(long(s.storedTriangleCount()), expected.triangles) << expected.why;
        if (expected.vertices >= 0) EXPECT_EQ(long(s.storedVertexCount() + droppedVertices(s)), expected.vertices) << expected.why;
    }
    std::printf("formats suite: %zu valid loaded, %zu must-fail refused, %zu must-fail loaded with warnings\n", loaded,
                failed, warned);
}
