// STL, PLY, OFF and 3MF over real HTTP on 127.0.0.1: raw bodies of every content type (the
// content deciding over the declared type), multipart parts found by content, and the hostile
// inputs' statuses.
#include "config.hpp"
#include "http_service.hpp"

#include "format_writers.hpp"

#include <gtest/gtest.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include <cstring>
#include <thread>

using namespace vantage;
using nlohmann::json;

namespace {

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

class FormatServer {
  public:
    explicit FormatServer(server::Config c = smallConfig()) : service_(c) {
        port_ = service_.bind();
        thread_ = std::thread([this] { service_.run(); });
        httplib::Client probe("127.0.0.1", port_);
        for (int i = 0; i < 100 && !probe.Get("/healthz"); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ~FormatServer() {
        service_.shutdown();
        thread_.join();
    }
    httplib::Client client() const {
        httplib::Client c("127.0.0.1", port_);
        c.set_read_timeout(120);
        return c;
    }

  private:
    server::HttpService service_;
    int port_ = 0;
    std::thread thread_;
};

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

}  // namespace

TEST(HttpFormats, EveryFormatArrivesRawByItsContent) {
    FormatServer s;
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
    FormatServer s(config);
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
                                         "property float z\nend_header\n0 0 0\n1 1 1\n", "application/octet-stream"),
                422, "unprocessable", "no triangles");
    expectError(c.Post("/v1/thumbnails", offCube().substr(0, 60), "application/octet-stream"), 400, "invalid_input", "OFF");
}
