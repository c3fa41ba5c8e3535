// What a hostile or careless client can do to the service (issue 19), over real sockets on
// 127.0.0.1 against the real server: bodies past the limit however framed, the upload budget,
// slow heads, connection bounds, pipelining, half-closed clients, ambiguous framing, invalid
// UTF-8 and NUL bytes, 405s, abandoned synchronous jobs, and finished async jobs kept through
// synchronous floods.
#include "config.hpp"
#include "http_service.hpp"
#include "test_server.hpp"

#include <gtest/gtest.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <map>
#include <thread>

using namespace vantage;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

using vantage::test::TestServer;

const std::string kTriangle = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

server::Config smallConfig() {
    server::Config c;
    c.host = "127.0.0.1";
    c.port = 0;
    c.roiMaxVertices = 600;
    c.defaultSize = 32;
    c.defaultViews = 1;
    c.defaultSamplesPerPixel = 1;
    c.logLevel = "warn";
    c.shutdownGraceSeconds = 1;
    c.warmUp = false;
    return c;
}

/// A client socket that sends raw bytes and reads what comes back.
class Raw {
  public:
    explicit Raw(int port, int sendBuffer = 0) {
        fd_ = socket(AF_INET, SOCK_STREAM, 0);
        if (sendBuffer > 0) setsockopt(fd_, SOL_SOCKET, SO_SNDBUF, &sendBuffer, sizeof sendBuffer);
        sockaddr_in addr{};
        addr.sin_family = AF_INET;
        addr.sin_port = htons(uint16_t(port));
        inet_pton(AF_INET, "127.0.0.1", &addr.sin_addr);
        connected_ = connect(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0;
    }
    ~Raw() { close(fd_); }
    bool connected() const { return connected_; }
    /// false when the connection no longer takes bytes.
    bool send(const std::string& s) {
        for (size_t off = 0; off < s.size();) {
            const ssize_t n = ::send(fd_, s.data() + off, s.size() - off, MSG_NOSIGNAL);
            if (n <= 0) return false;
            off += size_t(n);
        }
        return true;
    }
    void shutdownSending() { ::shutdown(fd_, SHUT_WR); }
    bool readable(int ms = 0) const {
        pollfd p{fd_, POLLIN, 0};
        return ::poll(&p, 1, ms) > 0;
    }
    /// Reads until the peer closes, `until` appears `count` times, or `seconds` pass; `closed`
    /// tells whether the peer closed (EOF or reset).
    std::string read(double seconds, const std::string& until = "", int count = 1) {
        const auto end = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
        while (Clock::now() < end) {
            if (!until.empty() && occurrences(got_, until) >= count) break;
            const int ms = int(std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now()).count());
            if (!readable(std::max(ms, 1))) continue;
            char buf[16384];
            const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
            if (n <= 0) {
                closed_ = true;
                break;
            }
            got_.append(buf, size_t(n));
        }
        return got_;
    }
    bool closed() const { return closed_; }
    /// Waits up to `seconds` for the peer to close; true when it did.
    bool closesWithin(double seconds) {
        read(seconds);
        return closed_;
    }
    static int occurrences(const std::string& s, const std::string& what) {
        int n = 0;
        for (size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + what.size())) ++n;
        return n;
    }

  private:
    int fd_ = -1;
    bool connected_ = false, closed_ = false;
    std::string got_;
};

std::string statusLine(const std::string& response) { return response.substr(0, response.find("\r\n")); }

json bodyJson(const std::string& response) {
    const size_t at = response.find("\r\n\r\n");
    return json::parse(at == std::string::npos ? std::string("null") : response.substr(at + 4), nullptr, false);
}

std::string chunk(const std::string& data) {
    char size[32];
    std::snprintf(size, sizeof size, "%zx\r\n", data.size());
    return size + data + "\r\n";
}

}  // namespace

// Finding 1: a chunked body is cut off once it passes limits.max_upload_bytes.
TEST(Hardening, AChunkedBodyPastTheLimitIs413AndTheConnectionClosedEarly) {
    server::Config config = smallConfig();
    config.maxUploadBytes = 2 << 20;
    TestServer s(config);
    Raw raw(s.port(), 64 << 10);
    ASSERT_TRUE(raw.connected());
    ASSERT_TRUE(raw.send("POST /v1/thumbnails HTTP/1.1\r\nHost: x\r\nContent-Type: model/obj\r\nTransfer-Encoding: chunked\r\n\r\n"));
    const std::string piece = chunk(std::string(64 << 10, '0'));
    size_t sent = 0;
    while (sent < (size_t(64) << 20) && !raw.readable() && raw.send(piece)) sent += piece.size();
    const std::string response = raw.read(10, "}}");
    EXPECT_EQ(statusLine(response), "HTTP/1.1 413 Payload Too Large") << response.substr(0, 200);
    EXPECT_EQ(bodyJson(response)["error"]["code"], "too_large");
    EXPECT_NE(response.find("Connection: close"), std::string::npos);
    EXPECT_LE(sent, config.maxUploadBytes + (1u << 20)) << "the client had sent " << sent << " bytes";
    EXPECT_TRUE(raw.closesWithin(5));
}

// Finding 1: limits.max_inflight_body_bytes bounds what all uploads hold together.
TEST(Hardening, UploadsPastTheInflightBudgetAre503WithRetryAfter) {
    server::Config config = smallConfig();
    config.maxUploadBytes = 2 << 20;
    config.maxInflightBodyBytes = 3 << 20;
    TestServer s(config);
    const std::string head = "POST /v1/thumbnails HTTP/1.1\r\nHost: x\r\nContent-Type: model/obj\r\nTransfer-Encoding: chunked\r\n\r\n";
    Raw first(s.port()), second(s.port());
    ASSERT_TRUE(first.send(head + chunk(std::string(1900 << 10, '0'))));  // held: its body is not finished
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    ASSERT_TRUE(second.send(head));
    for (int i = 0; i < 24 && !second.readable() && second.send(chunk(std::string(64 << 10, '0'))); ++i) {
    }
    const std::string response = second.read(10, "}}");
    EXPECT_EQ(statusLine(response), "HTTP/1.1 503 Service Unavailable") << response.substr(0, 200);
    EXPECT_NE(response.find("Retry-After: "), std::string::npos);
    EXPECT_EQ(bodyJson(response)["error"]["code"], "unavailable");
    // The first upload, once finished, is read as usual (a valid OBJ of zeros has no faces).
    ASSERT_TRUE(first.send(chunk("\n") + "0\r\n\r\n"));
    const std::string answer = first.read(30, "}}");
    EXPECT_EQ(statusLine(answer), "HTTP/1.1 422 Unprocessable Entity") << answer.substr(0, 300);
}

// Finding 2: connections that trickle their heads are cut at server.head_timeout_s, and
// /healthz is answered while they last, however many there are beyond the old thread count.
TEST(Hardening, TricklingHeadsAreCutAtTheHeadDeadlineAndHealthStaysAnswerable) {
    server::Config config = smallConfig();
    config.headTimeoutSeconds = 2;
    TestServer s(config);
    std::vector<std::unique_ptr<Raw>> slow;
    for (int i = 0; i < 24; ++i) {
        slow.push_back(std::make_unique<Raw>(s.port()));
        ASSERT_TRUE(slow.back()->send("GET /healthz HTTP/1.1\r\nHost: x\r\nX-Slow: "));
    }
    std::atomic<bool> stop{false};
    std::thread trickle([&] {
        while (!stop) {
            for (auto& r : slow) r->send("a");
            std::this_thread::sleep_for(std::chrono::milliseconds(200));
        }
    });
    int answered = 0;
    for (int i = 0; i < 10; ++i) {
        auto c = s.client(3);
        auto r = c.Get("/healthz");
        answered += r && r->status == 200;
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    stop = true;
    trickle.join();
    EXPECT_EQ(answered, 10);
    for (auto& r : slow) {
        const std::string response = r->read(5, "}}");
        EXPECT_EQ(statusLine(response), "HTTP/1.1 408 Request Timeout") << response;
        EXPECT_TRUE(r->closesWithin(3));
    }
}

// Finding 2: a body that stops arriving is cut by its progress deadline, not kept for ever.
TEST(Hardening, AStalledBodyIsCutByItsProgressDeadline) {
    server::Config config = smallConfig();
    config.bodyTimeoutSeconds = 1;
    config.bodyMinBytesPerSecond = 1000;
    TestServer s(config);
    Raw raw(s.port());
    ASSERT_TRUE(raw.send("POST /v1/thumbnails HTTP/1.1\r\nHost: x\r\nContent-Type: model/obj\r\nContent-Length: 100000\r\n\r\nv 0 0 0\n"));
    for (int i = 0; i < 30 && !raw.readable(); ++i) {  // 10 bytes/s: far below 1000 after the first second
        raw.send("v 0 0 0\n  ");
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    const std::string response = raw.read(5, "}}");
    EXPECT_EQ(statusLine(response), "HTTP/1.1 408 Request Timeout") << response;
    EXPECT_TRUE(raw.closesWithin(3));
}

// Finding 2: connections per client address are bounded; a request past the bound is told so,
// and health, readiness and metrics are still answered.
TEST(Hardening, ConnectionsPastThePerClientBoundAre503ButHealthIsAnswered) {
    server::Config config = smallConfig();
    config.maxConnectionsPerClient = 4;
    TestServer s(config);
    std::vector<std::unique_ptr<Raw>> held;
    for (int i = 0; i < 4; ++i) held.push_back(std::make_unique<Raw>(s.port()));
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    Raw extra(s.port());
    ASSERT_TRUE(extra.send("GET /openapi.json HTTP/1.1\r\nHost: x\r\n\r\n"));
    const std::string response = extra.read(5, "}}");
    EXPECT_EQ(statusLine(response), "HTTP/1.1 503 Service Unavailable") << response;
    EXPECT_NE(response.find("Retry-After: "), std::string::npos);
    EXPECT_TRUE(extra.closesWithin(3));
    for (const char* path : {"/healthz", "/readyz", "/metrics"}) {
        Raw probe(s.port());
        ASSERT_TRUE(probe.send(std::string("GET ") + path + " HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n"));
        EXPECT_EQ(statusLine(probe.read(5)), "HTTP/1.1 200 OK") << path;
    }
    held.clear();
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    auto r = s.client(5).Get("/healthz");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200);
}

// Finding 2: behind a trusted proxy, the client is the X-Forwarded-For address.
TEST(Hardening, BehindATrustedProxyRequestsAreCountedPerForwardedClient) {
    server::Config config = smallConfig();
    config.maxConnectionsPerClient = 1;
    config.trustedProxies = {"10.9.9.9", "127.0.0.0/8"};
    TestServer s(config);
    // Two connections from the proxy: more than one per client, but two clients.
    Raw a(s.port()), b(s.port());
    ASSERT_TRUE(a.send("GET /healthz HTTP/1.1\r\nHost: x\r\nX-Forwarded-For: 10.0.0.1\r\n\r\n"));
    ASSERT_TRUE(b.send("GET /healthz HTTP/1.1\r\nHost: x\r\nX-Forwarded-For: 10.0.0.2\r\n\r\n"));
    EXPECT_EQ(statusLine(a.read(5, "}")), "HTTP/1.1 200 OK");
    EXPECT_EQ(statusLine(b.read(5, "}")), "HTTP/1.1 200 OK");
    // One client with a request still arriving on one connection and another on the second.
    Raw c(s.port()), d(s.port());
    ASSERT_TRUE(c.send("POST /v1/jobs HTTP/1.1\r\nHost: x\r\nX-Forwarded-For: 10.0.0.3\r\nContent-Type: model/obj\r\nContent-Length: 100\r\n\r\nv"));
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    ASSERT_TRUE(d.send("GET /openapi.json HTTP/1.1\r\nHost: x\r\nX-Forwarded-For: 10.0.0.3\r\n\r\n"));
    EXPECT_EQ(statusLine(d.read(5, "}}")), "HTTP/1.1 503 Service Unavailable");
}

// Finding 3: synchronous requests do not push finished async jobs out of queue.keep_finished.
TEST(Hardening, FinishedAsyncJobsOutliveSynchronousFloods) {
    server::Config config = smallConfig();
    config.keepFinishedJobs = 20;
    config.cacheMaxBytes = 0;  // every request a job
    TestServer s(config);
    auto c = s.client();
    std::vector<std::string> ids;
    for (int i = 0; i < 10; ++i) {
        auto r = c.Post(("/v1/jobs?size=" + std::to_string(16 + i)).c_str(), kTriangle, "model/obj");
        ASSERT_TRUE(r);
        ASSERT_EQ(r->status, 202);
        ids.push_back(json::parse(r->body)["id"]);
    }
    for (const auto& id : ids) {
        for (int i = 0; i < 500; ++i) {
            auto r = c.Get(("/v1/jobs/" + id).c_str());
            ASSERT_TRUE(r);
            if (json::parse(r->body)["status"] == "done") break;
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
    }
    for (int i = 0; i < 50; ++i) {
        auto r = c.Post(("/v1/thumbnails?size=" + std::to_string(40 + i)).c_str(), kTriangle, "model/obj");
        ASSERT_TRUE(r);
        ASSERT_EQ(r->status, 200) << r->body;
    }
    for (const auto& id : ids) {
        auto r = c.Get(("/v1/jobs/" + id).c_str());
        ASSERT_TRUE(r);
        EXPECT_EQ(r->status, 200) << id;
        if (r->status == 200) {
            EXPECT_EQ(json::parse(r->body)["status"], "done");
        }
    }
}

// Finding 4: invalid UTF-8 (and NUL) from a request is an error like any other, never a 500.
TEST(Hardening, InvalidUtf8AnywhereInARequestGivesItsOwnErrorNotA500) {
    server::Config config = smallConfig();
    config.logJson = true;
    TestServer s(config);
    auto c = s.client();
    auto expect = [](const httplib::Result& r, int status, const std::string& code) {
        ASSERT_TRUE(r);
        EXPECT_EQ(r->status, status) << r->body;
        EXPECT_FALSE(r->has_header("EXCEPTION_WHAT"));
        json j = json::parse(r->body, nullptr, false);
        ASSERT_FALSE(j.is_discarded()) << r->body;
        EXPECT_EQ(j["error"]["code"], code) << r->body;
    };
    expect(c.Post("/v1/thumbnails?format=%FF", kTriangle, "model/obj"), 400, "bad_option");
    expect(c.Post("/v1/thumbnails?%FF=1", kTriangle, "model/obj"), 400, "bad_option");
    expect(c.Post("/v1/thumbnails", kTriangle, "\xff\xfe"), 415, "unsupported");
    const std::string gltf = "{\"asset\":{\"version\":\"2.0\",\"generator\":\"\xff\xfe\"}}";
    auto r = c.Post("/v1/thumbnails", gltf, "model/gltf+json");
    ASSERT_TRUE(r);
    EXPECT_LT(r->status, 500) << r->body;
    EXPECT_FALSE(json::parse(r->body, nullptr, false).is_discarded());
    // The same as an async job: its failure can be read.
    r = c.Post("/v1/jobs", gltf, "model/gltf+json");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 202);
    const std::string id = json::parse(r->body)["id"];
    json st;
    for (int i = 0; i < 200; ++i) {
        r = c.Get(("/v1/jobs/" + id).c_str());
        ASSERT_TRUE(r);
        ASSERT_EQ(r->status, 200) << r->body;
        st = json::parse(r->body);
        if (st["status"] != "queued" && st["status"] != "running") break;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    EXPECT_NE(st["status"], "done");
    // With JSON logs, a request id that is not UTF-8 does not break even /healthz.
    r = c.Get("/healthz", {{"X-Request-Id", "\xff"}});
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200);
    EXPECT_NE(r->get_header_value("X-Request-Id"), "\xff");
    // A NUL byte does not cut the message short.
    r = c.Post("/v1/thumbnails?format=png%00after", kTriangle, "model/obj");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 400);
    EXPECT_NE(json::parse(r->body)["error"]["message"].get<std::string>().find("\\x00after"), std::string::npos) << r->body;
    // None of this was a bug.
    auto m = c.Get("/metrics");
    ASSERT_TRUE(m);
    EXPECT_EQ(m->body.find("status=\"500\""), std::string::npos);
}

// Finding 5: two requests in one write get two answers, in order.
TEST(Hardening, PipelinedRequestsAreAnsweredInOrder) {
    TestServer s(smallConfig());
    Raw raw(s.port());
    ASSERT_TRUE(raw.send("GET /healthz HTTP/1.1\r\nHost: x\r\nX-Request-Id: first\r\n\r\n"
                         "GET /readyz HTTP/1.1\r\nHost: x\r\nX-Request-Id: second\r\n\r\n"));
    const std::string response = raw.read(5, "\"ready\"}");
    ASSERT_EQ(Raw::occurrences(response, "HTTP/1.1 200 OK"), 2) << response;
    const size_t first = response.find("X-Request-Id: first"), second = response.find("X-Request-Id: second");
    ASSERT_NE(first, std::string::npos);
    ASSERT_NE(second, std::string::npos);
    EXPECT_LT(first, second);
    EXPECT_NE(response.find("\"ready\""), std::string::npos);
}

// Finding 6: an HTTP/1.0 client that shuts down its sending side still gets its answer.
TEST(Hardening, AHalfClosedHttp10ClientGetsItsAnswer) {
    TestServer s(smallConfig());
    for (int i = 0; i < 5; ++i) {
        Raw raw(s.port());
        ASSERT_TRUE(raw.send("GET /healthz HTTP/1.0\r\n\r\n"));
        raw.shutdownSending();
        const std::string response = raw.read(5);
        EXPECT_EQ(statusLine(response), "HTTP/1.1 200 OK") << "attempt " << i << ": " << response;
        EXPECT_TRUE(raw.closed());
    }
}

// Finding 7 and 9: ambiguous or invalid framing is 400 and the connection is closed.
TEST(Hardening, AmbiguousFramingIs400AndClosesTheConnection) {
    TestServer s(smallConfig());
    const std::vector<std::string> heads = {
        "POST /v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: model/obj\r\nContent-Length: 5\r\nContent-Length: 6\r\n\r\n",
        "POST /v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: model/obj\r\nContent-Length: 5\r\nTransfer-Encoding: chunked\r\n\r\n",
        "POST /v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: model/obj\r\nContent-Length: -1\r\n\r\n",
        "POST /v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: model/obj\r\nTransfer-Encoding: gzip\r\n\r\n",
    };
    for (const auto& head : heads) {
        Raw raw(s.port());
        ASSERT_TRUE(raw.send(head + "0\r\n\r\nGET /healthz HTTP/1.1\r\nHost: x\r\n\r\n"));
        const std::string response = raw.read(5);
        EXPECT_EQ(statusLine(response), "HTTP/1.1 400 Bad Request") << head;
        EXPECT_EQ(bodyJson(response)["error"]["code"], "invalid_input") << response;
        EXPECT_TRUE(raw.closed()) << head;
        EXPECT_EQ(Raw::occurrences(response, "HTTP/1.1"), 1) << "a smuggled request was answered: " << response;
    }
}

// Finding 9: a method a route does not have is 405 with Allow, with a body or without.
TEST(Hardening, OtherMethodsOnExistingRoutesAre405WithAllow) {
    TestServer s(smallConfig());
    auto c = s.client();
    auto expect405 = [](const httplib::Result& r, const std::string& allow) {
        ASSERT_TRUE(r);
        EXPECT_EQ(r->status, 405) << r->body;
        EXPECT_EQ(r->get_header_value("Allow"), allow);
        EXPECT_EQ(json::parse(r->body)["error"]["code"], "method_not_allowed");
    };
    expect405(c.Put("/v1/thumbnails", kTriangle, "model/obj"), "POST");
    expect405(c.Put("/v1/thumbnails"), "POST");
    expect405(c.Patch("/v1/jobs/abc", kTriangle, "model/obj"), "GET, HEAD, DELETE");
    expect405(c.Options("/healthz"), "GET, HEAD");
    expect405(c.Get("/v1/thumbnails"), "POST");
    auto r = c.Put("/v2/nothing", kTriangle, "model/obj");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 404);
}

// Finding 8: a synchronous job whose client has gone is cancelled: the next request runs now.
TEST(Hardening, AnAbandonedSynchronousJobIsCancelled) {
    server::Config config = smallConfig();
    config.timeLimitSeconds = 600;
    config.maxSize = 4096;
    config.maxSamplesPerPixel = 4096;
    TestServer s(config);
    {
        Raw raw(s.port());
        const std::string head = "POST /v1/thumbnails?size=4096&spp=4096&views=4 HTTP/1.1\r\nHost: x\r\nContent-Type: model/obj\r\nContent-Length: " +
                                 std::to_string(kTriangle.size()) + "\r\n\r\n";
        ASSERT_TRUE(raw.send(head + kTriangle));
        std::this_thread::sleep_for(std::chrono::milliseconds(500));  // queued and running
    }  // gone
    auto c = s.client(60);
    auto r = c.Post("/v1/thumbnails?size=16", kTriangle, "model/obj");
    ASSERT_TRUE(r) << "the short request waited past 60 s behind the abandoned one";
    EXPECT_EQ(r->status, 200);
    auto m = c.Get("/metrics");
    ASSERT_TRUE(m);
    EXPECT_NE(m->body.find("vantage_jobs_finished_total{state=\"cancelled\"} 1"), std::string::npos) << m->body;
}

// Finding 9: a model whose triangles all have zero area is 422, like one without triangles.
TEST(Hardening, AModelOfOnlyZeroAreaTrianglesIs422) {
    TestServer s(smallConfig());
    auto r = s.client().Post("/v1/thumbnails", "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 0 0\nf 1 2 3\nf 1 4 2\n", "model/obj");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 422) << r->body;
    EXPECT_EQ(json::parse(r->body)["error"]["code"], "unprocessable");
}

// Finding 9: a model at 1e-38 units is rescaled and gets the views of the same model at 1.
TEST(Hardening, AModelScaledTo1e38IsRenderedLikeAnyOther) {
    // A lopsided tetrahedron with a spike, so that its best views are well defined.
    const double v[5][3] = {{0, 0, 0}, {1, 0, 0}, {0, 0.8, 0}, {0.2, 0.3, 0.6}, {0.3, 0.3, 1.6}};
    const char* faces = "f 1 3 2\nf 1 2 4\nf 2 3 5\nf 3 1 4\nf 2 5 4\nf 3 4 5\n";
    auto model = [&](double scale) {
        std::string obj;
        char line[128];
        for (const auto& p : v) {
            std::snprintf(line, sizeof line, "v %.9g %.9g %.9g\n", p[0] * scale, p[1] * scale, p[2] * scale);
            obj += line;
        }
        return obj + faces;
    };
    TestServer s(smallConfig());
    auto c = s.client();
    auto unit = c.Post("/v1/thumbnails?views=2", model(1), "model/obj");
    auto tiny = c.Post("/v1/thumbnails?views=2", model(1e-38), "model/obj");
    ASSERT_TRUE(unit);
    ASSERT_TRUE(tiny);
    ASSERT_EQ(unit->status, 200) << unit->body;
    ASSERT_EQ(tiny->status, 200) << tiny->body;
    const json a = json::parse(unit->body)["views"], b = json::parse(tiny->body)["views"];
    ASSERT_EQ(a.size(), b.size());
    for (size_t i = 0; i < a.size(); ++i) {
        double d = 0;
        for (int k = 0; k < 3; ++k) d += a[i]["direction"][k].get<double>() * b[i]["direction"][k].get<double>();
        EXPECT_GT(d, 0.99) << "view " << i << ": " << a[i]["direction"].dump() << " vs " << b[i]["direction"].dump();
        EXPECT_FALSE(b[i]["image"]["data_base64"].get<std::string>().empty());
    }
}

// Finding 10: model.files lists each uploaded file with its own SHA-256; model.sha256 stays the
// digest of the upload set.
TEST(Hardening, TheResultListsEachUploadedFileWithItsOwnDigest) {
    TestServer s(smallConfig());
    const std::string mtl = "newmtl red\nKd 1 0 0\n";
    const std::string obj = "mtllib m.mtl\nusemtl red\n" + kTriangle;
    auto r = s.client().Post("/v1/thumbnails", httplib::MultipartFormDataItems{{"a", obj, "m.obj", "model/obj"}, {"b", mtl, "m.mtl", "text/plain"}});
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200) << r->body;
    const json model = json::parse(r->body)["model"];
    ASSERT_EQ(model["files"].size(), 2u) << model.dump();
    std::map<std::string, json> byName;
    for (const auto& f : model["files"]) byName[f["name"]] = f;
    EXPECT_EQ(byName["m.mtl"]["bytes"], mtl.size());
    // printf 'newmtl red\nKd 1 0 0\n' | sha256sum
    EXPECT_EQ(byName["m.mtl"]["sha256"], "5b70d6d675de5e8823d8e307b908d8ac1369eb68c75e5da1462365e583f0abb6");
    EXPECT_EQ(byName["m.obj"]["bytes"], obj.size());
    EXPECT_EQ(model["sha256"].get<std::string>().size(), 64u);
    EXPECT_NE(model["sha256"], byName["m.obj"]["sha256"]);
}
