// STL, PLY, OFF and 3MF over real HTTP on 127.0.0.1: raw bodies of every content type (the
// content deciding over the declared type), multipart parts found by content, point clouds, and
// the hostile inputs' statuses.
#include "config.hpp"
#include "http_service.hpp"
#include "test_server.hpp"

#include "format_writers.hpp"

#include <gtest/gtest.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstring>
#include <thread>

using namespace vantage;
using nlohmann::json;

namespace {

using vantage::test::TestServer;

server::Config smallConfig() {
    server::Config c;
    c.host = "127.0.0.1";
    c.port = 0;
    c.roiMaxVertices = 600;
    c.defaultSize = 32;
    c.defaultViews = 1;
    c.defaultSamplesPerPixel = 2;
    c.logLevel = "warn";
    c.shutdownGraceSeconds = 2;
    c.warmUp = false;
    return c;
}

/// The model's format in a 200 result, or the status and body when it is not one.
std::string formatOf(const httplib::Result& r) {
    if (!r) return "no response";
    if (r->status != 200) return std::to_string(r->status) + " " + r->body.substr(0, 200);
    return json::parse(r->body)["model"]["format"].get<std::string>();
}

void expectError(const httplib::Result& r, int status, const std::string& code, const std::string& mentions) {
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, status) << r->body;
    json e = json::parse(r->body)["error"];
    EXPECT_EQ(e["code"], code) << r->body;
    EXPECT_NE(e["message"].get<std::string>().find(mentions), std::string::npos) << r->body;
}

/// A faceless PLY: points on a unit sphere (rings of latitude), red, with an optional NaN.
std::string plySpherePoints(int rings, bool withNan = false) {
    std::vector<std::string> rows;
    for (int i = 1; i < rings; ++i) {
        const double theta = 3.14159265358979 * i / rings;
        const int around = std::max(3, int(2 * rings * std::sin(theta)));
        for (int j = 0; j < around; ++j) {
            const double phi = 2 * 3.14159265358979 * j / around;
            char line[96];
            std::snprintf(line, sizeof line, "%.5f %.5f %.5f 200 30 20", std::sin(theta) * std::cos(phi), std::cos(theta),
                          std::sin(theta) * std::sin(phi));
            rows.push_back(line);
        }
    }
    if (withNan) rows.push_back("nan 0 0 0 0 0");
    std::string s = "ply\nformat ascii 1.0\nelement vertex " + std::to_string(rows.size()) +
                    "\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\n"
                    "property uchar blue\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n";
    for (const auto& r : rows) s += r + "\n";
    return s;
}

bool mentions(const json& warnings, const std::string& what) {
    for (const auto& w : warnings)
        if (w.get<std::string>().find(what) != std::string::npos) return true;
    return false;
}

}  // namespace

TEST(HttpFormats, APointCloudPlyIsThumbnailedWithAWarning) {
    TestServer s(smallConfig());
    auto c = s.client();
    auto r = c.Post("/v1/thumbnails?views=2&size=24", plySpherePoints(24), "application/octet-stream");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200) << r->body.substr(0, 300);
    json j = json::parse(r->body);
    EXPECT_EQ(j["model"]["format"], "ply");
    EXPECT_EQ(j["model"]["triangles"], 0);
    EXPECT_GT(j["model"]["vertices"].get<int>(), 500);
    ASSERT_EQ(j["views"].size(), 2u);
    for (const auto& v : j["views"]) {
        EXPECT_EQ(v["image"]["width"], 24);
        EXPECT_GT(v["image"]["data_base64"].get<std::string>().size(), 100u);
    }
    EXPECT_NEAR(j["views"][0]["elevation_deg"].get<double>(), 25, 0.01);
    ASSERT_TRUE(j["warnings"].is_array());
    EXPECT_TRUE(mentions(j["warnings"], "point cloud")) << j["warnings"].dump();
    // A heat map asked for: the images without one, and a warning that says why.
    r = c.Post("/v1/thumbnails?views=1&size=24&heatmap=true", plySpherePoints(24), "application/octet-stream");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200) << r->body.substr(0, 300);
    j = json::parse(r->body);
    EXPECT_FALSE(j.contains("heatmap"));
    EXPECT_TRUE(mentions(j["warnings"], "heatmap")) << j["warnings"].dump();
    // A mesh without anything to repair: an empty list.
    r = c.Post("/v1/thumbnails", test::plyCube(test::PlyEncoding::Ascii), "application/octet-stream");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200);
    EXPECT_EQ(json::parse(r->body)["warnings"], json::array());
    // Vertices no face uses: dropped, and the result says so.
    r = c.Post("/v1/thumbnails", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 5 5 5\nf 1 2 3\n", "model/obj");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200);
    EXPECT_TRUE(mentions(json::parse(r->body)["warnings"], "1 vertices that no face uses")) << r->body.substr(0, 300);
    // Bad point clouds: a NaN is invalid; all at one place (or one point) has nothing to frame.
    expectError(c.Post("/v1/thumbnails", plySpherePoints(8, true), "application/octet-stream"), 400, "invalid_input", "not finite");
    expectError(c.Post("/v1/thumbnails", "v 1 2 3\nv 1 2 3\n", "model/obj"), 422, "unprocessable", "same place");
}

TEST(HttpFormats, EveryFormatArrivesRawByItsContent) {
    TestServer s(smallConfig());
    auto c = s.client();
    using namespace vantage::test;
    EXPECT_EQ(formatOf(c.Post("/v1/thumbnails", binaryStlCube(), "application/octet-stream")), "stl");
    EXPECT_EQ(formatOf(c.Post("/v1/thumbnails", asciiStlCube(), "model/stl")), "stl");
    EXPECT_EQ(formatOf(c.Post("/v1/thumbnails", asciiStlCube(), "application/octet-stream")), "stl");
    EXPECT_EQ(formatOf(c.Post("/v1/thumbnails", binaryStlCube(), "model/obj")), "stl");  // the content wins
    EXPECT_EQ(formatOf(c.Post("/v1/thumbnails", plyCube(PlyEncoding::BinaryBig), "application/octet-stream")), "ply");
    EXPECT_EQ(formatOf(c.Post("/v1/thumbnails", plyCube(PlyEncoding::Ascii), "text/plain")), "ply");
    EXPECT_EQ(formatOf(c.Post("/v1/thumbnails", offCube(), "application/octet-stream")), "off");
    EXPECT_EQ(formatOf(c.Post("/v1/thumbnails", writeZip(threeMfPackage(threeMfCubeModel(true))), "model/3mf")), "3mf");
    EXPECT_EQ(formatOf(c.Post("/v1/thumbnails", writeZip(threeMfPackage(threeMfCubeModel())), "application/octet-stream")), "3mf");
    // Multipart: the entry by extension, or by content when the name says nothing.
    EXPECT_EQ(formatOf(c.Post("/v1/thumbnails", httplib::MultipartFormDataItems{{"scan", plyCube(PlyEncoding::BinaryLittle), "scan", "application/octet-stream"}})), "ply");
    EXPECT_EQ(formatOf(c.Post("/v1/thumbnails", httplib::MultipartFormDataItems{{"m", offCube(), "cube.OFF", ""}})), "off");
}

TEST(HttpFormats, HostileFilesGetTheirStatus) {
    server::Config config = smallConfig();
    config.maxInflatedBytes = 1 << 20;
    TestServer s(config);
    auto c = s.client();
    using namespace vantage::test;
    std::string claim = binaryStlCube();
    uint32_t n = 1u << 31;
    std::memcpy(claim.data() + 80, &n, 4);
    expectError(c.Post("/v1/thumbnails", claim, "model/stl"), 400, "invalid_input", "2147483648 triangles");
    auto bomb = threeMfPackage(threeMfCubeModel());
    bomb.push_back({"Metadata/padding.xml", std::string(4 << 20, ' ')});
    expectError(c.Post("/v1/thumbnails", writeZip(bomb), "model/3mf"), 413, "too_large", "max_inflated_bytes");
    expectError(c.Post("/v1/thumbnails", "\x01\x02 no format at all", "application/octet-stream"), 415, "unsupported", "content");
    expectError(c.Post("/v1/thumbnails", "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                                         "property float z\nend_header\n1 1 1\n1 1 1\n", "application/octet-stream"),
                422, "unprocessable", "same place");
    expectError(c.Post("/v1/thumbnails", offCube().substr(0, 60), "application/octet-stream"), 400, "invalid_input", "OFF");
}
