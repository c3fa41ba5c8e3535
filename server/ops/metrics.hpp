// Prometheus text exposition of the service's counters, gauges and histograms.
#pragma once

#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <vector>

namespace vantage::server {

class Histogram {
  public:
    Histogram();
    void observe(double seconds);
    /// The _bucket, _sum and _count lines of `name` with `labels` ("" or `stage="roi"`).
    std::string text(const std::string& name, const std::string& labels) const;

  private:
    std::vector<double> bounds_;
    std::vector<uint64_t> counts_;  // one per bound, plus +Inf
    double sum_ = 0;
    uint64_t count_ = 0;
};

/// What the scrape adds from the moment: queue and jobs, cache size.
struct Gauges {
    size_t queueDepth = 0, running = 0, cacheBytes = 0, cacheEntries = 0;
    uint64_t textureCacheHits = 0, textureCacheMisses = 0;  // counters the texture cache keeps
    size_t textureCacheBytes = 0, textureCacheEntries = 0;
    std::map<std::string, size_t> jobsByState;
    bool ready = true;
    double clusterQueueDepth = -2, clusterOldestAgeSeconds = 0;  // -2: no shared queue; -1: unreachable
};

class Metrics {
  public:
    void request(const std::string& route, int status, double seconds);
    void stage(const std::string& stage, double seconds);
    void cache(bool hit);
    void rays(uint64_t n);
    void job(const std::string& finalState);
    std::string text(const Gauges&) const;

  private:
    mutable std::mutex mutex_;
    std::map<std::pair<std::string, int>, uint64_t> requests_;
    std::map<std::string, Histogram> requestSeconds_, stageSeconds_;
    std::map<std::string, uint64_t> jobsFinished_;
    uint64_t cacheHits_ = 0, cacheMisses_ = 0, rays_ = 0;
};

}  // namespace vantage::server
