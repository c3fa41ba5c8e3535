// The shared job queue of scale-out (queue.backend = redis): jobs in a Redis stream read by one
// consumer group across every replica, their state, progress and results in Redis hashes with a
// TTL, so any replica answers GET and DELETE for any job. A job whose worker died is reclaimed
// after the visibility timeout (XAUTOCLAIM); a live worker keeps its claim fresh.
#pragma once

#include "job_store.hpp"

#include <atomic>
#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace vantage::server {

/// Redis could not be reached or answered with an error: the request gets 503.
class BackendUnavailable : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

class RedisJobs : public JobStore {
  public:
    struct Settings {
        std::string url = "redis://127.0.0.1:6379";
        size_t maxQueued = 16;           // across the cluster: stream entries not yet finished
        int workers = 1;
        double timeLimitSeconds = 120;
        double visibilitySeconds = 30;   // an unrefreshed claim older than this is taken over
        double ttlSeconds = 3600;        // job state and results
        std::string prefix = "vantage";
    };
    using Runner = JobRunner;
    /// Called with the final state ("done", "failed", "cancelled") of each job this replica's
    /// workers finish.
    using FinishedFn = std::function<void(const std::string& state)>;

    RedisJobs(Settings, Runner, FinishedFn onFinished = {});
    ~RedisJobs();
    RedisJobs(const RedisJobs&) = delete;
    RedisJobs& operator=(const RedisJobs&) = delete;

    /// An identical request (same cache key) still known returns the first one's id; nullopt
    /// when the cluster's queue is full. These throw BackendUnavailable while Redis is away.
    std::optional<std::string> submit(const SharedJobRequest&, For) override;
    std::optional<Job::Snapshot> find(const std::string& id) override;
    bool cancel(const std::string& id) override;
    std::optional<Job::Snapshot> wait(const std::string& id, std::chrono::milliseconds timeout) override;
    /// Redis answers and the cluster's queue has room.
    bool ready() override;
    /// Stops taking new work here; each worker finishes the job it holds (others can take the
    /// rest from the stream).
    void drain(std::chrono::milliseconds grace) override;
    bool draining() const override { return stopping_; }
    Gauges gauges() override;

  private:
    /// Cluster-wide: jobs waiting or running, and the age of the oldest in seconds.
    std::pair<size_t, double> depth();
    class Connection;
    void workerLoop(int index);
    void process(Connection&, const std::string& entryId, const std::string& jobId, const std::string& consumer);
    std::string key(const std::string& kind, const std::string& id) const { return settings_.prefix + ":" + kind + ":" + id; }
    std::string stream() const { return settings_.prefix + ":jobs"; }

    Settings settings_;
    Runner runner_;
    FinishedFn onFinished_;
    std::string host_;
    int port_ = 6379;
    std::atomic<bool> stopping_{false};
    std::unique_ptr<Connection> requests_;  // the request path's connection (guarded by its own mutex)
    std::vector<std::thread> workers_;
};

}  // namespace vantage::server
