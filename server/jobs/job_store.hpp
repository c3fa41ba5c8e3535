// Where jobs wait, run and are looked up: the service talks to this interface only. Two
// implementations: MemoryJobStore (this process: a bounded queue and worker pool, the embedded
// default) and RedisJobs (every replica sharing one Redis Streams queue; queue.backend = redis).
#pragma once

#include "job_queue.hpp"

#include <atomic>
#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace vantage::server {

/// What any worker needs to run a job (serialisable: files, model name, options as a query).
struct SharedJobRequest {
    std::vector<std::pair<std::string, std::string>> files;  // name → bytes
    std::string entry, sha256, query, cacheKey;
};

/// Runs a job; throws engine::Error to fail it. `cancel` is polled by the work.
using JobRunner = std::function<std::shared_ptr<const std::string>(const SharedJobRequest&, const std::atomic<bool>& cancel,
                                                                    const std::function<void(std::string_view, float)>& progress)>;

class JobStore {
  public:
    virtual ~JobStore() = default;
    /// Who submits: a synchronous request that waits for the job, or an asynchronous client that
    /// comes back for it with GET.
    enum class For { Waiter, Later };
    /// The job's id: a new one, or the one already known for the same cache key (a duplicate).
    /// nullopt when the queue is full. May throw BackendUnavailable.
    virtual std::optional<std::string> submit(const SharedJobRequest&, For) = 0;
    /// A job that is finished already (a cache hit), so it can be looked up like any other;
    /// nullopt where the store keeps no such jobs.
    virtual std::optional<std::string> finished(std::shared_ptr<const std::string>) { return std::nullopt; }
    virtual std::optional<Job::Snapshot> find(const std::string& id) = 0;
    /// false for an unknown id.
    virtual bool cancel(const std::string& id) = 0;
    /// The finished snapshot, or the current one when `timeout` passes first.
    virtual std::optional<Job::Snapshot> wait(const std::string& id, std::chrono::milliseconds timeout) = 0;
    /// A synchronous request stops waiting for its job (answered, or its client went away): a
    /// job that nobody else waits for or asked for is dropped, or cancelled while unfinished;
    /// true when it was cancelled.
    virtual bool release(const std::string&) { return false; }
    /// Accepts work (reachable, room in the queue).
    virtual bool ready() = 0;
    /// Stops accepting; lets queued and running work finish within `grace`, cancels the rest.
    virtual void drain(std::chrono::milliseconds grace) = 0;
    virtual bool draining() const = 0;

    struct Gauges {
        size_t queued = 0, running = 0;
        std::map<std::string, size_t> byState;
        double clusterDepth = -2, oldestAgeSeconds = 0;  // -2: not shared; -1: unreachable
    };
    virtual Gauges gauges() = 0;
};

/// This process's queue (JobQueue) behind the interface; identical requests in flight share
/// one job.
class MemoryJobStore : public JobStore {
  public:
    MemoryJobStore(JobQueue::Settings, JobRunner, JobQueue::FinishedFn onFinished = {});
    std::optional<std::string> submit(const SharedJobRequest&, For) override;
    std::optional<std::string> finished(std::shared_ptr<const std::string>) override;
    std::optional<Job::Snapshot> find(const std::string& id) override;
    bool cancel(const std::string& id) override;
    std::optional<Job::Snapshot> wait(const std::string& id, std::chrono::milliseconds timeout) override;
    bool release(const std::string& id) override { return queue_.release(id); }
    bool ready() override { return !queue_.draining() && !queue_.full(); }
    void drain(std::chrono::milliseconds grace) override { queue_.drain(grace); }
    bool draining() const override { return queue_.draining(); }
    Gauges gauges() override;

  private:
    JobRunner runner_;
    JobQueue queue_;
    std::mutex inflightMutex_;
    std::map<std::string, std::weak_ptr<Job>> inflight_;  // cache key → its job while queued or running
};

}  // namespace vantage::server
