// A bounded queue of jobs and a pool of workers that run them: progress per stage,
// cancellation that reaches into the work, a time limit per job, and a drain for shutdown.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace vantage::server {

enum class JobState { Queued, Running, Done, Failed, Cancelled };

/// 32 random hex digits (std::random_device): a job's id, unguessable and unique in practice.
std::string newJobId();
const char* jobStateName(JobState);

class Job;

/// What a job does: returns its result (the response body); throws engine::Error to fail.
using JobWork = std::function<std::shared_ptr<const std::string>(Job&)>;

class Job {
  public:
    Job(std::string id, JobWork work) : id_(std::move(id)), work_(std::move(work)) {}
    const std::string& id() const { return id_; }
    /// Set by DELETE, the time limit or shutdown; the work polls it.
    const std::atomic<bool>& cancelFlag() const { return cancel_; }
    void setProgress(std::string stage, float progress);

    struct Snapshot {
        JobState state = JobState::Queued;
        float progress = 0;
        std::string stage;
        std::shared_ptr<const std::string> result;
        std::string errorCode, errorMessage;
        double queuedMs = 0, runMs = 0;
    };
    Snapshot snapshot() const;

  private:
    friend class JobQueue;
    const std::string id_;
    // Guarded by the queue's mutex: synchronous requests waiting for the job, and whether an
    // asynchronous client asked for it (then it is kept for GET once finished).
    int waiters_ = 0;
    bool kept_ = false;
    JobWork work_;
    std::atomic<bool> cancel_{false};
    std::atomic<bool> timedOut_{false};
    mutable std::mutex mutex_;
    mutable std::condition_variable finished_;
    Snapshot s_;
    std::chrono::steady_clock::time_point submitted_, started_;
};

class JobQueue {
  public:
    struct Settings {
        size_t maxQueued = 16;        // waiting, not counting the running ones
        int workers = 1;              // each job uses every core through TBB
        double timeLimitSeconds = 120;
        size_t keepFinished = 200;    // finished jobs kept for GET (with their results), oldest dropped first
    };
    using FinishedFn = std::function<void(const Job&, const Job::Snapshot&)>;

    JobQueue(Settings, FinishedFn onFinished = {});
    ~JobQueue();
    JobQueue(const JobQueue&) = delete;
    JobQueue& operator=(const JobQueue&) = delete;

    /// Who a job is for: a synchronous request waiting for it, or an asynchronous client that
    /// comes back with GET (only those jobs are kept, `keepFinished` of them).
    enum class For { Waiter, Later };

    /// nullptr when the queue is full or draining.
    std::shared_ptr<Job> submit(JobWork, For = For::Later);
    /// Another request shares a job in flight (identical upload and options).
    void join(Job&, For);
    /// A synchronous request stops waiting (answered, or its client went away). A job that no
    /// one else waits for and no asynchronous client asked for is dropped when finished, and
    /// cancelled when still queued or running; true when it was cancelled.
    bool release(const std::string& id);
    /// A job that is finished already (a cache hit), so that it can be looked up like any other.
    std::shared_ptr<Job> finished(std::shared_ptr<const std::string> result);
    std::shared_ptr<Job> find(const std::string& id) const;
    /// false for an unknown id.
    bool cancel(const std::string& id);
    /// Waits until the job has finished or `timeout` passed; true when finished.
    bool wait(const Job&, std::chrono::milliseconds timeout) const;

    size_t queued() const;
    size_t running() const;
    std::map<JobState, size_t> countByState() const;
    bool full() const;
    bool draining() const { return draining_; }
    /// Stops accepting; waits up to `grace` for queued and running jobs, then cancels the rest
    /// and waits for the workers.
    void drain(std::chrono::milliseconds grace);

  private:
    void workerLoop();
    void watchdogLoop();
    void finish(Job&, JobState, std::shared_ptr<const std::string>, std::string code, std::string message);

    Settings settings_;
    FinishedFn onFinished_;
    mutable std::mutex mutex_;
    std::condition_variable wake_;
    std::deque<std::shared_ptr<Job>> queue_;
    std::map<std::string, std::shared_ptr<Job>> jobs_;
    std::deque<std::string> finishedOrder_;
    std::vector<std::shared_ptr<Job>> runningJobs_;
    std::atomic<bool> draining_{false}, stopping_{false};
    std::vector<std::thread> workers_;
    std::thread watchdog_;
};

}  // namespace vantage::server
