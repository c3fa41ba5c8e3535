// The HTTP service over real HTTP on 127.0.0.1 (a free port per server): every shared sample
// raw and multipart, every error path of DESIGN.md, the queue under many clients, cancellation,
// the time limit, the cache and the metrics.
#include "config.hpp"
#include "http_service.hpp"
#include "test_server.hpp"
#include "pipeline.hpp"

#include "vantage/engine/core/error.hpp"
#include "vantage/engine/load/file_set.hpp"
#include "vantage/engine/load/load.hpp"
#include "vantage/engine/mesh/prepare.hpp"

#include "vantage/engine/image/image_codec.hpp"

#include <gtest/gtest.h>
#include <httplib.h>
#include <nlohmann/json.hpp>
#include <openssl/evp.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <regex>
#include <thread>

using namespace vantage;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using vantage::test::TestServer;

fs::path sharedModels() {
    if (const char* env = std::getenv("VANTAGE_SHARED_MODELS")) return env;
    return fs::path(VANTAGE_SOURCE_DIR) / ".." / "shared" / "models";
}

std::string readFile(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
}

/// Small, fast defaults so that the suite runs every model in seconds.
server::Config testConfig() {
    server::Config c;
    c.host = "127.0.0.1";
    c.port = 0;
    c.roiMaxVertices = 600;
    c.defaultSize = 64;
    c.defaultViews = 2;
    c.defaultSamplesPerPixel = 2;
    c.logLevel = "warn";
    c.shutdownGraceSeconds = 2;
    return c;
}

std::vector<uint8_t> fromBase64(const std::string& s) {
    std::vector<uint8_t> out(s.size() / 4 * 3 + 3);
    int n = EVP_DecodeBlock(out.data(), reinterpret_cast<const unsigned char*>(s.data()), int(s.size()));
    if (n < 0) return {};
    size_t pad = s.size() >= 2 ? size_t(s[s.size() - 1] == '=') + size_t(s[s.size() - 2] == '=') : 0;
    out.resize(size_t(n) - pad);
    return out;
}

/// Checks a 200 result: views with decodable images of the asked size and type.
void expectImages(const httplib::Result& r, int size, const std::string& mime, const std::string& ext) {
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200) << r->body.substr(0, 300);
    json j = json::parse(r->body);
    ASSERT_GE(j["views"].size(), 1u);
    for (const auto& v : j["views"]) {
        EXPECT_EQ(v["image"]["mime"], mime);
        auto bytes = fromBase64(v["image"]["data_base64"]);
        std::string problem;
        auto h = engine::readImageHeader(bytes, problem);
        ASSERT_TRUE(h) << problem;
        EXPECT_EQ(engine::imageFileExtension(h->format), ext);
        EXPECT_EQ(h->width, size);
        EXPECT_EQ(h->height, size);
    }
    EXPECT_TRUE(j["timings_ms"].contains("total"));
    EXPECT_EQ(j["model"]["sha256"].get<std::string>().size(), 64u);
}

json errorOf(const httplib::Result& r) { return json::parse(r->body)["error"]; }

httplib::MultipartFormDataItems folderParts(const fs::path& dir) {
    httplib::MultipartFormDataItems items;
    for (const auto& e : fs::directory_iterator(dir)) {
        if (!e.is_regular_file() || e.file_size() > (16u << 20)) continue;
        const std::string ext = e.path().extension().string();
        if (ext == ".md" || ext == ".txt" || ext == ".html") continue;
        items.push_back({e.path().filename().string(), readFile(e.path()), e.path().filename().string(), "application/octet-stream"});
    }
    return items;
}

}  // namespace

TEST(Http, EverySharedSampleRawAndMultipartGivesImagesOfTheAskedSize) {
    if (!fs::exists(sharedModels())) GTEST_SKIP() << "../shared/models is absent: shared samples skipped";
    TestServer s(testConfig());
    auto c = s.client();
    std::vector<fs::path> models;
    for (const auto& e : fs::recursive_directory_iterator(sharedModels()))
        if (e.is_regular_file() && (e.path().extension() == ".glb" || e.path().extension() == ".gltf" || e.path().extension() == ".obj"))
            models.push_back(e.path());
    std::sort(models.begin(), models.end());
    ASSERT_GT(models.size(), 10u);
    for (const auto& m : models) {
        SCOPED_TRACE(m.string());
        const std::string ext = m.extension().string();
        if (ext == ".glb" || ext == ".obj") {
            auto r = c.Post("/v1/thumbnails?size=48", readFile(m), ext == ".glb" ? "model/gltf-binary" : "model/obj");
            if (ext == ".glb") expectImages(r, 48, "image/png", ".png");
            else if (r && r->status == 200) expectImages(r, 48, "image/png", ".png");
            else ADD_FAILURE() << (r ? r->body : "no response");  // an OBJ alone (its MTL missing) still renders
        }
        if (ext == ".gltf" || ext == ".obj") {
            auto r = c.Post("/v1/thumbnails?size=40", folderParts(m.parent_path()));
            // A folder with several models (Box/glTF has one; misc-obj has two) is refused clearly.
            size_t modelsInFolder = 0;
            for (const auto& e : fs::directory_iterator(m.parent_path()))
                modelsInFolder += e.path().extension() == ".gltf" || e.path().extension() == ".glb" || e.path().extension() == ".obj";
            if (modelsInFolder > 1) {
                ASSERT_TRUE(r);
                EXPECT_EQ(r->status, 400);
                continue;
            }
            expectImages(r, 40, "image/png", ".png");
        }
    }
}

TEST(Http, FormatsAndSizesAreAsAsked) {
    const fs::path duck = sharedModels() / "gltf-sample-assets/Duck/glTF-Binary/Duck.glb";
    if (!fs::exists(duck)) GTEST_SKIP() << "../shared/models is absent";
    TestServer s(testConfig());
    auto c = s.client();
    const std::string body = readFile(duck);
    expectImages(c.Post("/v1/thumbnails?format=jpeg&size=56&views=1", body, "model/gltf-binary"), 56, "image/jpeg", ".jpg");
    expectImages(c.Post("/v1/thumbnails?format=webp&size=32&views=1&background=ffffff", body, "model/gltf-binary"), 32, "image/webp", ".webp");
    auto r = c.Post("/v1/thumbnails?width=64&height=32&views=1&heatmap=true", body, "model/gltf-binary");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200);
    json j = json::parse(r->body);
    EXPECT_EQ(j["views"][0]["image"]["width"], 64);
    EXPECT_EQ(j["views"][0]["image"]["height"], 32);
    EXPECT_TRUE(j.contains("heatmap"));
}

TEST(Http, EveryErrorPathHasItsStatusAndJson) {
    server::Config config = testConfig();
    config.maxUploadBytes = 1 << 20;
    TestServer s(config);
    auto c = s.client();
    const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    auto expect = [](const httplib::Result& r, int status, const std::string& code, const std::string& mentions = "") {
        ASSERT_TRUE(r);
        EXPECT_EQ(r->status, status) << r->body;
        ASSERT_EQ(r->get_header_value("Content-Type"), "application/json");
        json e = errorOf(r);
        EXPECT_EQ(e["code"], code) << r->body;
        EXPECT_FALSE(e["message"].get<std::string>().empty());
        if (!mentions.empty()) {
            EXPECT_NE(e["message"].get<std::string>().find(mentions), std::string::npos) << r->body;
        }
    };
    expect(c.Post("/v1/thumbnails?size=abc", tri, "model/obj"), 400, "bad_option", "size");
    expect(c.Post("/v1/thumbnails?colour=red", tri, "model/obj"), 400, "bad_option", "colour");
    expect(c.Post("/v1/thumbnails?format=gif", tri, "model/obj"), 400, "bad_option", "format");
    expect(c.Post("/v1/thumbnails", tri, "image/png"), 415, "unsupported");
    expect(c.Post("/v1/thumbnails", std::string(2 << 20, 'x'), "model/obj"), 413, "too_large");
    expect(c.Post("/v1/thumbnails", "v 0 0 0\nv 0 0 0\n", "model/obj"), 422, "unprocessable", "same place");
    expect(c.Post("/v1/thumbnails", "glTF\x02\0\0\0garbage", "model/gltf-binary"), 400, "invalid_input");
    // A multipart glTF whose buffer was not uploaded, and one that reaches outside the upload.
    const std::string gltf = R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":36,"uri":"data.bin"}]})";
    expect(c.Post("/v1/thumbnails", httplib::MultipartFormDataItems{{"model", gltf, "model.gltf", "model/gltf+json"}}), 400,
           "invalid_input", "data.bin");
    const std::string escape = R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":36,"uri":"../secret.bin"}]})";
    expect(c.Post("/v1/thumbnails", httplib::MultipartFormDataItems{{"model", escape, "model.gltf", "model/gltf+json"}}), 400,
           "invalid_input", "../secret.bin");
    expect(c.Post("/v1/thumbnails", httplib::MultipartFormDataItems{{"m", tri, "../up.obj", "model/obj"}}), 400, "invalid_input");
    expect(c.Get("/v1/jobs/0123456789abcdef"), 404, "not_found");
    expect(c.Delete("/v1/jobs/0123456789abcdef"), 404, "not_found");
    expect(c.Get("/v2/nothing"), 404, "not_found");
}

TEST(Http, AnOversizedUploadIsRefusedBeforeItsBodyArrives) {
    server::Config config = testConfig();
    config.maxUploadBytes = 1 << 20;
    TestServer s(config);
    // Announce 10 GB, send a few bytes, and expect the answer without sending the rest.
    int fd = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(uint16_t(s.port()));
    inet_pton(AF_INET, "127.0.0.1", &addr.sin_addr);
    ASSERT_EQ(connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
    const std::string head = "POST /v1/thumbnails HTTP/1.1\r\nHost: x\r\nContent-Type: model/gltf-binary\r\nContent-Length: 10000000000\r\n\r\nglTF";
    ASSERT_EQ(send(fd, head.data(), head.size(), 0), ssize_t(head.size()));
    timeval tv{5, 0};
    setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    std::string response;  // until the error body has arrived, the server closes, or 5 s pass
    char buf[4096];
    for (ssize_t n; response.find("}}") == std::string::npos && (n = recv(fd, buf, sizeof buf, 0)) > 0;) response.append(buf, size_t(n));
    close(fd);
    ASSERT_FALSE(response.empty());
    EXPECT_NE(response.find(" 413 "), std::string::npos) << response;
    EXPECT_NE(response.find("too_large"), std::string::npos) << response;
}

TEST(Http, ApiKeysGuardV1RoutesButNotHealth) {
    server::Config config = testConfig();
    config.apiKeys = {"secret-one", "secret-two"};
    TestServer s(config);
    auto c = s.client();
    auto r = c.Get("/v1/jobs/abc");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 401);
    EXPECT_EQ(errorOf(r)["code"], "unauthorized");
    r = c.Get("/v1/jobs/abc", {{"Authorization", "Bearer wrong"}});
    EXPECT_EQ(r->status, 401);
    r = c.Get("/v1/jobs/abc", {{"Authorization", "Bearer secret-two"}});
    EXPECT_EQ(r->status, 404);  // past the key, the job is unknown
    EXPECT_EQ(c.Get("/healthz")->status, 200);
    EXPECT_EQ(c.Get("/metrics")->status, 200);
}

TEST(Http, ThePageIsServedWithItsPolicyAndWithoutAKey) {
    server::Config config = testConfig();
    config.apiKeys = {"secret-one"};
    TestServer s(config);
    auto c = s.client();
    const std::string csp = "default-src 'self'; img-src 'self' data: blob:; object-src 'none'; frame-ancestors 'none'";
    const std::pair<const char*, const char*> resources[] = {
        {"/", "text/html"}, {"/ui.css", "text/css"}, {"/ui.js", "text/javascript"}, {"/icon.svg", "image/svg+xml"}};
    for (const auto& [path, type] : resources) {
        SCOPED_TRACE(path);
        auto r = c.Get(path);  // no Authorization header, though the API needs one
        ASSERT_TRUE(r);
        EXPECT_EQ(r->status, 200);
        EXPECT_EQ(r->get_header_value("Content-Type").rfind(type, 0), 0u) << r->get_header_value("Content-Type");
        EXPECT_EQ(r->get_header_value("Content-Security-Policy"), csp);
        EXPECT_EQ(r->get_header_value("X-Content-Type-Options"), "nosniff");
        EXPECT_FALSE(r->body.empty());
    }
    auto page = c.Get("/");
    // No inline script or style: the policy would refuse them.
    EXPECT_NE(page->body.find("<script src=\"/ui.js\""), std::string::npos);
    EXPECT_EQ(page->body.find("<script>"), std::string::npos);
    EXPECT_EQ(page->body.find("<style"), std::string::npos);
    EXPECT_EQ(page->body.find(" style="), std::string::npos);
    EXPECT_FALSE(std::regex_search(page->body, std::regex(R"(\son[a-z]+\s*=)", std::regex::icase)));  // no onclick= and the like
    auto head = c.Head("/");
    ASSERT_TRUE(head);
    EXPECT_EQ(head->status, 200);
    EXPECT_TRUE(head->body.empty());
    auto post = c.Post("/", "x", "text/plain");
    ASSERT_TRUE(post);
    EXPECT_EQ(post->status, 405);
    EXPECT_EQ(post->get_header_value("Allow"), "GET, HEAD");
    EXPECT_EQ(c.Get("/ui.jsx")->status, 404);
    EXPECT_EQ(c.Get("/uixjs")->status, 404);  // the dot is matched as a dot
    EXPECT_EQ(c.Get("/v1/jobs/0")->status, 401);  // what the page asks to learn that it needs a key
    EXPECT_EQ(c.Get("/v1/jobs/0", {{"Authorization", "Bearer secret-one"}})->status, 404);
}

TEST(Http, ServerUiFalseLeavesNoPage) {
    server::Config config = testConfig();
    config.ui = false;
    TestServer s(config);
    auto c = s.client();
    for (const char* path : {"/", "/ui.css", "/ui.js", "/icon.svg"}) {
        auto r = c.Get(path);
        ASSERT_TRUE(r);
        EXPECT_EQ(r->status, 404) << path;
        EXPECT_EQ(errorOf(r)["code"], "not_found");
        EXPECT_TRUE(r->get_header_value("Content-Security-Policy").empty());
    }
    EXPECT_EQ(c.Post("/", "x", "text/plain")->status, 404);  // no route, so no 405 either
    EXPECT_EQ(c.Get("/openapi.json")->status, 200);
    EXPECT_EQ(server::loadConfig({"--server.ui", "false"}).ui, false);
    EXPECT_EQ(server::Config{}.ui, true);
}

TEST(Http, ManyClientsFillTheQueueAndEveryOneIsAnswered) {
    server::Config config = testConfig();
    config.maxQueued = 2;
    config.workers = 1;
    TestServer s(config);
    const std::string ico = [] {  // a sphere-ish OBJ, cheap but not instant
        std::string o;
        const int n = 24;
        for (int i = 0; i <= n; ++i)
            for (int j = 0; j < n; ++j) {
                float th = 3.14159f * float(i) / n, ph = 6.28318f * float(j) / n;
                o += "v " + std::to_string(std::sin(th) * std::cos(ph)) + " " + std::to_string(std::cos(th)) + " " +
                     std::to_string(std::sin(th) * std::sin(ph)) + "\n";
            }
        for (int i = 0; i < n; ++i)
            for (int j = 0; j < n; ++j) {
                int a = i * n + j + 1, b = i * n + (j + 1) % n + 1, cc = (i + 1) * n + j + 1, d = (i + 1) * n + (j + 1) % n + 1;
                o += "f " + std::to_string(a) + " " + std::to_string(cc) + " " + std::to_string(d) + "\n";
                o += "f " + std::to_string(a) + " " + std::to_string(d) + " " + std::to_string(b) + "\n";
            }
        return o;
    }();
    std::atomic<int> ok{0}, busy{0}, other{0};
    std::vector<std::thread> clients;
    for (int k = 0; k < 12; ++k)
        clients.emplace_back([&, k] {
            auto c = s.client();
            // distinct sizes: no cache hits
            auto r = c.Post(("/v1/thumbnails?spp=4&views=1&size=" + std::to_string(32 + k)).c_str(), ico, "model/obj");
            if (r && r->status == 200) ++ok;
            else if (r && r->status == 429 && !r->get_header_value("Retry-After").empty()) ++busy;
            else ++other;
        });
    for (auto& t : clients) t.join();
    EXPECT_EQ(ok + busy, 12);
    EXPECT_EQ(other, 0);
    EXPECT_GE(ok, 1);
    EXPECT_GE(busy, 1);
    auto c = s.client();
    EXPECT_EQ(c.Get("/healthz")->status, 200);
    EXPECT_EQ(c.Get("/readyz")->status, 200);
    const std::string metrics = c.Get("/metrics")->body;
    EXPECT_NE(metrics.find("vantage_http_requests_total{route=\"/v1/thumbnails\",status=\"429\"}"), std::string::npos);
}

TEST(Http, AsyncJobsReportProgressAndCanBeCancelled) {
    const fs::path armadillo = sharedModels() / "odedstein-meshes/armadillo.obj";
    if (!fs::exists(armadillo)) GTEST_SKIP() << "../shared/models is absent";
    server::Config config = testConfig();
    config.roiMaxVertices = 4000;
    TestServer s(config);
    auto c = s.client();
    const std::string body = readFile(armadillo);
    auto r = c.Post("/v1/jobs?size=512&spp=256", body, "model/obj");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 202);
    const std::string id = json::parse(r->body)["id"];
    EXPECT_EQ(json::parse(r->body)["status_url"], "/v1/jobs/" + id);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    json st = json::parse(c.Get(("/v1/jobs/" + id).c_str())->body);
    EXPECT_TRUE(st["status"] == "running" || st["status"] == "queued") << st.dump();
    EXPECT_GE(st["progress"].get<double>(), 0.0);
    auto start = std::chrono::steady_clock::now();
    r = c.Delete(("/v1/jobs/" + id).c_str());
    ASSERT_EQ(r->status, 200);
    for (int i = 0; i < 500; ++i) {
        st = json::parse(c.Get(("/v1/jobs/" + id).c_str())->body);
        if (st["status"] != "running") break;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    EXPECT_EQ(st["status"], "cancelled") << st.dump();
    // Cancellation is checked per geodesic source, per ROI stage and per render tile: seconds at
    // most, even with the tests beside it competing for the two cores.
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 8.0);

    // A small job runs to the end: done, progress 1, the result inside.
    r = c.Post("/v1/jobs?size=32&views=1", readFile(sharedModels() / "npm-bunny/bunny.obj"), "model/obj");
    const std::string id2 = json::parse(r->body)["id"];
    for (int i = 0; i < 500; ++i) {
        st = json::parse(c.Get(("/v1/jobs/" + id2).c_str())->body);
        if (st["status"] == "done" || st["status"] == "failed") break;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    EXPECT_EQ(st["status"], "done");
    EXPECT_EQ(st["progress"], 1.0);
    EXPECT_GE(st["result"]["views"].size(), 1u);
}

TEST(Http, AJobPastItsTimeLimitFailsWithTimeout) {
    const fs::path armadillo = sharedModels() / "odedstein-meshes/armadillo.obj";
    if (!fs::exists(armadillo)) GTEST_SKIP() << "../shared/models is absent";
    server::Config config = testConfig();
    config.roiMaxVertices = 4000;
    config.timeLimitSeconds = 0.3;
    TestServer s(config);
    auto c = s.client();
    auto start = std::chrono::steady_clock::now();
    auto r = c.Post("/v1/thumbnails?size=512&spp=256", readFile(armadillo), "model/obj");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 504);
    EXPECT_EQ(errorOf(r)["code"], "timeout");
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 10.0);
}

/// A textured quad as multipart: quad.obj, quad.mtl and a 64² PNG (engine/image's encoder).
httplib::MultipartFormDataItems texturedQuad() {
    engine::Image tex;
    tex.width = tex.height = 64, tex.channels = 3;
    for (int i = 0; i < 64 * 64 * 3; ++i) tex.pixels.push_back(uint8_t(i * 7));
    const std::vector<uint8_t> png = engine::encodePng(tex);
    const std::string obj = "mtllib quad.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0.2\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
                            "usemtl t\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\n";
    return {{"model", obj, "quad.obj", "model/obj"},
            {"mtl", "newmtl t\nKd 1 1 1\nmap_Kd tex.png\n", "quad.mtl", "text/plain"},
            {"tex", std::string(png.begin(), png.end()), "tex.png", "image/png"}};
}

uint64_t metricValue(const std::string& metrics, const std::string& name) {
    size_t at = metrics.find("\n" + name + " ");
    return at == std::string::npos ? ~uint64_t(0) : std::stoull(metrics.substr(at + name.size() + 2));
}

TEST(Http, ASecondRequestWithTheSameTextureTakesItFromTheTextureCache) {
    for (size_t budget : {size_t(128) << 20, size_t(0)}) {
        SCOPED_TRACE(budget);
        server::Config config = testConfig();
        config.cacheTextureBytes = budget;
        TestServer s(config);
        auto c = s.client();
        // Two sample counts: two result-cache entries, one texture at one reduction.
        auto a = c.Post("/v1/thumbnails?size=32&spp=1&views=1", texturedQuad());
        auto b = c.Post("/v1/thumbnails?size=32&spp=2&views=1", texturedQuad());
        ASSERT_TRUE(a && b);
        ASSERT_EQ(a->status, 200) << a->body;
        ASSERT_EQ(b->status, 200) << b->body;
        EXPECT_EQ(json::parse(a->body)["warnings"].dump().find("tex.png"), std::string::npos) << a->body;
        const std::string metrics = c.Get("/metrics")->body;
        EXPECT_EQ(metricValue(metrics, "vantage_texture_cache_requests_total{result=\"hit\"}"), budget ? 1u : 0u) << metrics;
        EXPECT_EQ(metricValue(metrics, "vantage_texture_cache_requests_total{result=\"miss\"}"), budget ? 1u : 0u);
        EXPECT_EQ(metricValue(metrics, "vantage_texture_cache_entries"), budget ? 1u : 0u);
        // 64² RGB at 2 × 32 = 64 pixels: kept whole, 12288 bytes, and the key's 66 (SHA-256 in hex, "/0").
        EXPECT_EQ(metricValue(metrics, "vantage_texture_cache_bytes"), budget ? 64u * 64 * 3 + 66 : 0u);
        auto aj = json::parse(a->body), bj = json::parse(b->body);
        EXPECT_EQ(aj["views"][0]["direction"], bj["views"][0]["direction"]);  // the same texture, the same choice
    }
}

TEST(Http, ACacheHitGivesIdenticalBytesAnEtagAnd304) {
    TestServer s(testConfig());
    auto c = s.client();
    const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n";
    auto a = c.Post("/v1/thumbnails?size=32", tri, "model/obj");
    auto b = c.Post("/v1/thumbnails?size=32", tri, "model/obj");
    ASSERT_TRUE(a && b);
    ASSERT_EQ(a->status, 200);
    ASSERT_EQ(b->status, 200);
    EXPECT_EQ(a->body, b->body);
    const std::string etag = a->get_header_value("ETag");
    EXPECT_FALSE(etag.empty());
    EXPECT_EQ(etag, b->get_header_value("ETag"));
    auto n = c.Post("/v1/thumbnails?size=32", {{"If-None-Match", etag}}, tri, "model/obj");
    EXPECT_EQ(n->status, 304);
    EXPECT_TRUE(n->body.empty());
    // Other options are another entry.
    auto d = c.Post("/v1/thumbnails?size=40", tri, "model/obj");
    EXPECT_NE(d->get_header_value("ETag"), etag);
    const std::string metrics = c.Get("/metrics")->body;
    EXPECT_NE(metrics.find("vantage_cache_requests_total{result=\"hit\"} 2"), std::string::npos) << metrics;
    EXPECT_NE(metrics.find("vantage_cache_requests_total{result=\"miss\"} 2"), std::string::npos);
    EXPECT_NE(metrics.find("vantage_stage_duration_seconds_count{stage=\"roi\"} 2"), std::string::npos);
    EXPECT_EQ(metrics.find("vantage_rays_traced_total 0\n"), std::string::npos);
    auto spec = c.Get("/openapi.json");
    ASSERT_EQ(spec->status, 200);
    EXPECT_EQ(json::parse(spec->body)["openapi"], "3.0.3");
}

TEST(Config, TheShippedFileIsTheEmbeddedDefaults) {
    const std::string file = (fs::path(VANTAGE_SOURCE_DIR) / "config/vantage.json").string();
    server::Config fromFile = server::loadConfig({"--config", file});
    EXPECT_EQ(server::describeConfig(fromFile), server::describeConfig(server::Config{}));
}

TEST(Config, EnvironmentThenFlagsOverrideTheFile) {
    const fs::path dir = fs::temp_directory_path() / "vantage-config-test";
    fs::create_directories(dir);
    const std::string file = (dir / "c.json").string();
    std::ofstream(file) << R"({"server": {"port": 1111}, "queue": {"workers": 3}, "auth": {"api_keys": ["k1"]}})";
    setenv("VANTAGE_SERVER_PORT", "2222", 1);
    setenv("VANTAGE_QUEUE_MAX_QUEUED", "5", 1);
    server::Config c = server::loadConfig({"--config", file, "--queue.max_queued=7", "--host", "127.0.0.1"});
    EXPECT_EQ(c.port, 2222);  // environment over the file
    EXPECT_EQ(c.workers, 3);  // the file over the default
    EXPECT_EQ(c.maxQueued, 7u);  // the flag over the environment
    EXPECT_EQ(c.host, "127.0.0.1");
    EXPECT_EQ(c.apiKeys, std::vector<std::string>{"k1"});
    EXPECT_EQ(server::describeConfig(c).find("k1"), std::string::npos);  // redacted
    unsetenv("VANTAGE_SERVER_PORT");
    unsetenv("VANTAGE_QUEUE_MAX_QUEUED");
    EXPECT_THROW(server::loadConfig({"--queue.workerz", "2"}), engine::Error);
    EXPECT_THROW(server::loadConfig({"--server.port", "http"}), engine::Error);
    EXPECT_THROW(server::loadConfig({"--server.port", "70000"}), engine::Error);
    std::ofstream(file) << R"({"server": {"prot": 1}})";
    EXPECT_THROW(server::loadConfig({"--config", file}), engine::Error);
    fs::remove_all(dir);
}

TEST(Http, IdenticalRequestsInFlightShareOneJob) {
    TestServer s(testConfig());
    const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n";
    std::vector<std::string> bodies(6);
    std::vector<std::thread> clients;
    for (size_t k = 0; k < bodies.size(); ++k)
        clients.emplace_back([&, k] {
            auto c = s.client();
            auto r = c.Post("/v1/thumbnails?size=256&spp=64", tri, "model/obj");
            bodies[k] = r && r->status == 200 ? r->body : "failed";
        });
    for (auto& t : clients) t.join();
    for (const auto& b : bodies) EXPECT_EQ(b, bodies[0]);
    EXPECT_NE(bodies[0], "failed");
    const std::string metrics = s.client().Get("/metrics")->body;
    EXPECT_NE(metrics.find("vantage_stage_duration_seconds_count{stage=\"roi\"} 1\n"), std::string::npos) << metrics;
}

TEST(Http, WarmUpRunsABuiltInClosedModelAndTheServiceServesAfterIt) {
    // The warm-up model: one closed, connected sphere of 24 × 48 quads' worth of vertices.
    engine::MemoryFileSet files;
    files.add("warm-up.obj", server::warmUpModelObj());
    engine::Surface s = engine::prepare(engine::loadScene(files, "warm-up.obj"));
    EXPECT_EQ(s.mesh.positions.size(), size_t(2 + 23 * 48));
    EXPECT_EQ(s.mesh.triangles.size(), size_t(2 * 23 * 48));  // closed: F = 2V − 4
    EXPECT_EQ(s.components.count, 1u);

    server::HttpService service(testConfig());
    EXPECT_GT(service.warmUp(), 0.0);
    const int port = service.bind();
    std::thread serving([&] { service.run(); });
    httplib::Client c("127.0.0.1", port);
    bool ready = false;
    for (int i = 0; i < 200 && !ready; ++i) {
        auto r = c.Get("/readyz");
        ready = r && r->status == 200;
        if (!ready) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    EXPECT_TRUE(ready);
    service.shutdown();
    serving.join();
}
