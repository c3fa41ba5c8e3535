// The HTTP service in this process on a free port of 127.0.0.1, for the HTTP tests: bound, run
// on a thread and ready once /healthz answers; shut down and joined when it goes.
#pragma once

#include "config.hpp"
#include "http_service.hpp"

#include <httplib.h>

#include <chrono>
#include <thread>

namespace vantage::test {

class TestServer {
  public:
    explicit TestServer(server::Config c) : service_(c) {
        port_ = service_.bind();
        thread_ = std::thread([this] { service_.run(); });
        httplib::Client probe("127.0.0.1", port_);
        for (int i = 0; i < 100 && !probe.Get("/healthz"); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ~TestServer() {
        service_.shutdown();
        thread_.join();
    }
    TestServer(const TestServer&) = delete;
    TestServer& operator=(const TestServer&) = delete;
    /// A client whose connect, read and write each give up after `timeoutSeconds`.
    httplib::Client client(int timeoutSeconds = 120) const {
        httplib::Client c("127.0.0.1", port_);
        c.set_connection_timeout(timeoutSeconds);
        c.set_read_timeout(timeoutSeconds);
        c.set_write_timeout(timeoutSeconds);
        return c;
    }
    int port() const { return port_; }

  private:
    server::HttpService service_;
    int port_ = 0;
    std::thread thread_;
};

}  // namespace vantage::test
