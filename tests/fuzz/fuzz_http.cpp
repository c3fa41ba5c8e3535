// libFuzzer target for the HTTP layer itself: the input is the bytes a client sends on one
// connection (request lines, headers, framing, bodies, pipelined requests), served through the
// real connection loop (GuardedServer), cpp-httplib's parser and the service's router and
// handlers, on one end of a socketpair whose other end sends the input, shuts down its sending
// side and reads the answers.
#include "config.hpp"
#include "http_service.hpp"

#include <spdlog/spdlog.h>

#include <sys/socket.h>
#include <unistd.h>

#include <cstdlib>
#include <thread>

namespace {

vantage::server::Config fuzzConfig() {
    vantage::server::Config c;
    c.host = "127.0.0.1";
    c.port = 0;
    c.warmUp = false;
    c.maxUploadBytes = 1 << 20;
    c.maxInflightBodyBytes = 4 << 20;
    c.headTimeoutSeconds = c.bodyTimeoutSeconds = 1;
    c.readTimeoutSeconds = 1;
    c.defaultSize = 16, c.maxSize = 32;
    c.defaultSamplesPerPixel = 1, c.maxSamplesPerPixel = 2;
    c.defaultViews = 1, c.maxViews = 2;
    c.roiMaxVertices = 64;
    c.maxTriangles = c.maxVertices = 20000;
    c.maxImagePixels = 1 << 16;
    c.timeLimitSeconds = 5;
    c.maxQueued = 4;
    c.cacheMaxBytes = 1 << 20;
    c.shutdownGraceSeconds = 1;
    return c;
}

vantage::server::HttpService& service() {
    static vantage::server::HttpService* s = [] {
        spdlog::set_level(spdlog::level::off);
        auto* created = new vantage::server::HttpService(fuzzConfig());  // lives as long as the process
        created->bind();  // a listening socket (never accepted on): the connection loop runs while it is open
        // Its workers stop before the process's statics are destroyed (registered after the
        // statics it uses were made, so it runs before their destructors): a worker still
        // running at exit locked a destroyed mutex ("pthread_mutex_lock failed", 1 exit in 29).
        std::atexit([] { service().shutdown(); });
        return created;
    }();
    return *s;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    int pair[2];
    if (socketpair(AF_UNIX, SOCK_STREAM, 0, pair) != 0) return 0;
    std::thread client([&] {
        for (size_t off = 0; off < size;) {
            const ssize_t n = send(pair[1], data + off, size - off, MSG_NOSIGNAL);
            if (n <= 0) break;
            off += size_t(n);
        }
        shutdown(pair[1], SHUT_WR);
        char sink[16384];
        while (recv(pair[1], sink, sizeof sink, 0) > 0) {
        }
    });
    service().serveConnection(pair[0]);  // closes pair[0]
    client.join();
    close(pair[1]);
    return 0;
}
