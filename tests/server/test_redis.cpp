// Scale-out: replicas sharing one Redis Streams queue (a redis-server started here on a free
// loopback port). Skips with a message when redis-server is not installed.
#include "config.hpp"
#include "http_service.hpp"
#include "test_server.hpp"

#include <gtest/gtest.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <thread>

using namespace vantage;
using nlohmann::json;

namespace {

int freePort() {
    int fd = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
    socklen_t len = sizeof a;
    getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
    close(fd);
    return ntohs(a.sin_port);
}

class RedisServer {
  public:
    explicit RedisServer(int port) : port_(port) { start(); }
    ~RedisServer() { stop(); }
    void start() {
        pid_ = fork();
        if (pid_ == 0) {
            std::string p = std::to_string(port_);
            execlp("redis-server", "redis-server", "--port", p.c_str(), "--bind", "127.0.0.1", "--save", "", "--appendonly", "no",
                   "--loglevel", "warning", nullptr);
            _exit(127);
        }
        httplib::Client probe("127.0.0.1", port_);  // wait until it accepts connections
        for (int i = 0; i < 100; ++i) {
            int fd = socket(AF_INET, SOCK_STREAM, 0);
            sockaddr_in a{};
            a.sin_family = AF_INET;
            a.sin_port = htons(uint16_t(port_));
            a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
            bool up = connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
            close(fd);
            if (up) return;
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
    }
    void stop() {
        if (pid_ > 0) {
            kill(pid_, SIGKILL);
            waitpid(pid_, nullptr, 0);
            pid_ = -1;
        }
    }

  private:
    int port_;
    pid_t pid_ = -1;
};

bool haveRedis() { return std::system("command -v redis-server > /dev/null 2>&1") == 0; }

server::Config replicaConfig(int redisPort) {
    server::Config c;
    c.host = "127.0.0.1";
    c.port = 0;
    c.roiMaxVertices = 600;
    c.defaultSize = 48;
    c.defaultViews = 1;
    c.defaultSamplesPerPixel = 2;
    c.logLevel = "warn";
    c.shutdownGraceSeconds = 2;
    c.queueBackend = "redis";
    c.redisUrl = "redis://127.0.0.1:" + std::to_string(redisPort);
    c.cacheMaxBytes = 0;  // every answer through the shared queue
    return c;
}

/// One service of the cluster, in this process.
using Replica = vantage::test::TestServer;

const std::string kTetra = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n";

json waitDone(httplib::Client& c, const std::string& id) {
    json st;
    for (int i = 0; i < 600; ++i) {
        auto r = c.Get(("/v1/jobs/" + id).c_str());
        if (!r || r->status != 200) break;
        st = json::parse(r->body);
        if (st["status"] != "queued" && st["status"] != "running") break;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return st;
}

}  // namespace

TEST(Redis, AJobSubmittedToOneReplicaIsVisibleAndDoneOnAnother) {
    if (!haveRedis()) GTEST_SKIP() << "redis-server is not installed: scale-out tests skipped";
    const int port = freePort();
    RedisServer redis(port);
    Replica a(replicaConfig(port)), b(replicaConfig(port));
    auto ca = a.client(), cb = b.client();
    auto r = ca.Post("/v1/jobs?size=40", kTetra, "model/obj");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 202) << r->body;
    const std::string id = json::parse(r->body)["id"];
    json st = waitDone(cb, id);
    EXPECT_EQ(st["status"], "done") << st.dump();
    EXPECT_EQ(st["result"]["views"][0]["image"]["width"], 40);
    // A duplicate returns the first job; a synchronous request works through the queue too.
    auto dup = cb.Post("/v1/jobs?size=40", kTetra, "model/obj");
    EXPECT_EQ(json::parse(dup->body)["id"], id);
    auto sync = cb.Post("/v1/thumbnails?size=32", kTetra, "model/obj");
    ASSERT_TRUE(sync);
    EXPECT_EQ(sync->status, 200) << sync->body;
    EXPECT_EQ(ca.Get("/v1/jobs/ffffffffffffffff")->status, 404);
    const std::string metrics = ca.Get("/metrics")->body;
    EXPECT_NE(metrics.find("vantage_cluster_queue_depth"), std::string::npos);
    // Whichever replica's worker ran them, the two jobs are counted as finished.
    auto finished = [](const std::string& m) {
        const std::string key = "vantage_jobs_finished_total{state=\"done\"} ";
        const size_t at = m.find(key);
        return at == std::string::npos ? 0 : std::stoi(m.substr(at + key.size()));
    };
    EXPECT_EQ(finished(metrics) + finished(cb.Get("/metrics")->body), 2) << metrics;
}

TEST(Redis, RedisGoingAwayGivesClear503sAndTheReplicaRecovers) {
    if (!haveRedis()) GTEST_SKIP() << "redis-server is not installed: scale-out tests skipped";
    const int port = freePort();
    RedisServer redis(port);
    Replica a(replicaConfig(port));
    auto c = a.client();
    EXPECT_EQ(c.Get("/readyz")->status, 200);
    redis.stop();
    auto r = c.Post("/v1/jobs", kTetra, "model/obj");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 503);
    EXPECT_EQ(json::parse(r->body)["error"]["code"], "unavailable");
    EXPECT_FALSE(r->get_header_value("Retry-After").empty());
    EXPECT_EQ(c.Get("/readyz")->status, 503);
    EXPECT_EQ(c.Get("/healthz")->status, 200);  // alive, not ready
    redis.start();
    json st;
    for (int i = 0; i < 50; ++i) {  // no restart: it reconnects by itself
        r = c.Post("/v1/jobs?size=36", kTetra, "model/obj");
        if (r && r->status == 202) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    ASSERT_EQ(r->status, 202) << r->body;
    st = waitDone(c, json::parse(r->body)["id"]);
    EXPECT_EQ(st["status"], "done") << st.dump();
    EXPECT_EQ(c.Get("/readyz")->status, 200);
}

TEST(Redis, TheClusterQueueLimitAndCancellationHold) {
    if (!haveRedis()) GTEST_SKIP() << "redis-server is not installed: scale-out tests skipped";
    const int port = freePort();
    RedisServer redis(port);
    server::Config cfg = replicaConfig(port);
    cfg.maxQueued = 2;
    Replica a(cfg), b(cfg);
    auto ca = a.client(), cb = b.client();
    std::vector<int> statuses;
    std::vector<std::string> ids;
    for (int k = 0; k < 6; ++k) {  // distinct and slow enough to pile up
        auto r = (k % 2 ? cb : ca).Post(("/v1/jobs?spp=512&size=" + std::to_string(200 + k)).c_str(), kTetra, "model/obj");
        statuses.push_back(r ? r->status : -1);
        if (r && r->status == 202) ids.push_back(json::parse(r->body)["id"]);
    }
    EXPECT_GE(std::count(statuses.begin(), statuses.end(), 429), 1);
    EXPECT_GE(ids.size(), 1u);
    for (const auto& id : ids) {
        auto d = cb.Delete(("/v1/jobs/" + id).c_str());
        ASSERT_TRUE(d);
        EXPECT_EQ(d->status, 200);
    }
    for (const auto& id : ids) {
        json st = waitDone(ca, id);
        EXPECT_TRUE(st["status"] == "cancelled" || st["status"] == "done") << st.dump();
    }
}
