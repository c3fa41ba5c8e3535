#include "job_store.hpp"

namespace vantage::server {

MemoryJobStore::MemoryJobStore(JobQueue::Settings s, JobRunner runner, JobQueue::FinishedFn onFinished)
    : runner_(std::move(runner)), queue_(s, std::move(onFinished)) {}

std::optional<std::string> MemoryJobStore::submit(const SharedJobRequest& request, For who) {
    const auto queueFor = who == For::Waiter ? JobQueue::For::Waiter : JobQueue::For::Later;
    std::lock_guard lock(inflightMutex_);
    if (auto it = inflight_.find(request.cacheKey); it != inflight_.end()) {
        if (auto job = it->second.lock()) {
            auto st = job->snapshot().state;
            if ((st == JobState::Queued || st == JobState::Running) && !job->cancelFlag()) {
                queue_.join(*job, queueFor);
                return job->id();
            }
        }
        inflight_.erase(it);
    }
    auto shared = std::make_shared<SharedJobRequest>(request);
    auto job = queue_.submit([this, shared](Job& j) {
        return runner_(*shared, j.cancelFlag(), [&j](std::string_view stage, float p) { j.setProgress(std::string(stage), p); });
    }, queueFor);
    if (!job) return std::nullopt;
    for (auto it = inflight_.begin(); it != inflight_.end();)  // forget finished ones
        it = it->second.expired() ? inflight_.erase(it) : std::next(it);
    inflight_[request.cacheKey] = job;
    return job->id();
}

std::optional<std::string> MemoryJobStore::finished(std::shared_ptr<const std::string> result) {
    return queue_.finished(std::move(result))->id();
}

std::optional<Job::Snapshot> MemoryJobStore::find(const std::string& id) {
    auto job = queue_.find(id);
    if (!job) return std::nullopt;
    return job->snapshot();
}

bool MemoryJobStore::cancel(const std::string& id) {
    auto job = queue_.find(id);
    if (!job) return false;
    queue_.cancel(id);
    queue_.wait(*job, std::chrono::milliseconds(200));
    return true;
}

std::optional<Job::Snapshot> MemoryJobStore::wait(const std::string& id, std::chrono::milliseconds timeout) {
    auto job = queue_.find(id);
    if (!job) return std::nullopt;
    queue_.wait(*job, timeout);
    return job->snapshot();
}

JobStore::Gauges MemoryJobStore::gauges() {
    Gauges g;
    g.queued = queue_.queued();
    g.running = queue_.running();
    for (const auto& [state, n] : queue_.countByState()) g.byState[jobStateName(state)] = n;
    return g;
}

}  // namespace vantage::server
