// `vantage serve`: the HTTP API v1 of DESIGN.md on cpp-httplib, in front of the job queue, the
// result cache and the pipeline.
#pragma once

#include "config.hpp"

#include <memory>

namespace vantage::server {

class HttpService {
  public:
    explicit HttpService(Config);
    ~HttpService();
    HttpService(const HttpService&) = delete;
    HttpService& operator=(const HttpService&) = delete;

    /// Binds the configured host and port (port 0: any free port); returns the port. Throws
    /// engine::Error(InvalidInput) when the address cannot be bound.
    int bind();
    /// Runs a small built-in model through the pipeline with this service's settings, so that
    /// what is set up once per process is set up before the first request; returns its ms.
    double warmUp();
    /// The metrics/health port when configured separately (after bind()), else 0.
    int metricsPort() const;
    /// Serves until shutdown(); call from its own thread after bind().
    void run();
    /// Serves one connected socket as the main port serves an accepted one, on the calling
    /// thread, and closes it (after bind(), with or without run()): the HTTP fuzz target's entry.
    void serveConnection(int socket);
    /// Stops accepting jobs (readiness turns 503), lets running and queued jobs finish within
    /// the grace period, cancels the rest, then stops the listeners.
    void shutdown();

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace vantage::server
