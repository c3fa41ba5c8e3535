#include "job_queue.hpp"

#include "vantage/engine/core/error.hpp"

#include <algorithm>
#include <random>

namespace vantage::server {

using Clock = std::chrono::steady_clock;

const char* jobStateName(JobState s) {
    switch (s) {
        case JobState::Queued: return "queued";
        case JobState::Running: return "running";
        case JobState::Done: return "done";
        case JobState::Failed: return "failed";
        case JobState::Cancelled: return "cancelled";
    }
    return "unknown";
}

void Job::setProgress(std::string stage, float progress) {
    std::lock_guard lock(mutex_);
    s_.stage = std::move(stage);
    s_.progress = std::max(s_.progress, std::clamp(progress, 0.f, 1.f));
}

Job::Snapshot Job::snapshot() const {
    std::lock_guard lock(mutex_);
    Snapshot s = s_;
    auto now = Clock::now();
    if (s.state == JobState::Queued) s.queuedMs = std::chrono::duration<double, std::milli>(now - submitted_).count();
    if (s.state == JobState::Running) s.runMs = std::chrono::duration<double, std::milli>(now - started_).count();
    return s;
}

JobQueue::JobQueue(Settings s, FinishedFn onFinished) : settings_(s), onFinished_(std::move(onFinished)) {
    for (int i = 0; i < std::max(1, settings_.workers); ++i) workers_.emplace_back([this] { workerLoop(); });
    watchdog_ = std::thread([this] { watchdogLoop(); });
}

JobQueue::~JobQueue() { drain(std::chrono::milliseconds(0)); }

std::string newJobId() {
    std::random_device rd;
    static constexpr char digits[] = "0123456789abcdef";
    std::string id;
    for (int i = 0; i < 4; ++i) {
        uint32_t r = rd();
        for (int k = 0; k < 8; ++k) id += digits[(r >> (4 * k)) & 15];
    }
    return id;
}

std::shared_ptr<Job> JobQueue::submit(JobWork work, For who) {
    std::lock_guard lock(mutex_);
    if (draining_ || queue_.size() >= settings_.maxQueued) return nullptr;
    auto job = std::make_shared<Job>(newJobId(), std::move(work));
    job->submitted_ = Clock::now();
    job->waiters_ = who == For::Waiter;
    job->kept_ = who == For::Later;
    jobs_[job->id()] = job;
    queue_.push_back(job);
    wake_.notify_one();
    return job;
}

std::shared_ptr<Job> JobQueue::finished(std::shared_ptr<const std::string> result) {
    auto job = std::make_shared<Job>(newJobId(), nullptr);
    job->submitted_ = job->started_ = Clock::now();
    job->kept_ = true;
    {
        std::lock_guard lock(mutex_);
        jobs_[job->id()] = job;
    }
    finish(*job, JobState::Done, std::move(result), "", "");
    return job;
}

std::shared_ptr<Job> JobQueue::find(const std::string& id) const {
    std::lock_guard lock(mutex_);
    auto it = jobs_.find(id);
    return it == jobs_.end() ? nullptr : it->second;
}

bool JobQueue::cancel(const std::string& id) {
    std::shared_ptr<Job> job;
    bool wasQueued = false;
    {
        std::lock_guard lock(mutex_);
        auto it = jobs_.find(id);
        if (it == jobs_.end()) return false;
        job = it->second;
        auto q = std::find(queue_.begin(), queue_.end(), job);
        if (q != queue_.end()) queue_.erase(q), wasQueued = true;
    }
    job->cancel_ = true;
    if (wasQueued) finish(*job, JobState::Cancelled, nullptr, "cancelled", "cancelled before it ran");
    return true;
}

void JobQueue::join(Job& job, For who) {
    std::lock_guard lock(mutex_);
    if (who == For::Waiter) ++job.waiters_;
    else job.kept_ = true;
}

bool JobQueue::release(const std::string& id) {
    std::shared_ptr<Job> job;
    {
        std::lock_guard lock(mutex_);
        auto it = jobs_.find(id);
        if (it == jobs_.end()) return false;
        job = it->second;
        if (job->waiters_ > 0) --job->waiters_;
        if (job->waiters_ > 0 || job->kept_) return false;
        const auto st = job->snapshot().state;
        if (st != JobState::Queued && st != JobState::Running) {
            jobs_.erase(it);
            return false;
        }
    }
    // No one waits for it any more: the worker is freed for the next job. finish() drops it.
    return cancel(id);
}

bool JobQueue::wait(const Job& job, std::chrono::milliseconds timeout) const {
    std::unique_lock lock(job.mutex_);
    return job.finished_.wait_for(lock, timeout, [&] {
        return job.s_.state == JobState::Done || job.s_.state == JobState::Failed || job.s_.state == JobState::Cancelled;
    });
}

size_t JobQueue::queued() const {
    std::lock_guard lock(mutex_);
    return queue_.size();
}

size_t JobQueue::running() const {
    std::lock_guard lock(mutex_);
    return runningJobs_.size();
}

bool JobQueue::full() const {
    std::lock_guard lock(mutex_);
    return queue_.size() >= settings_.maxQueued;
}

std::map<JobState, size_t> JobQueue::countByState() const {
    std::vector<std::shared_ptr<Job>> all;
    {
        std::lock_guard lock(mutex_);
        for (const auto& [id, j] : jobs_) all.push_back(j);
    }
    std::map<JobState, size_t> counts;
    for (auto s : {JobState::Queued, JobState::Running, JobState::Done, JobState::Failed, JobState::Cancelled}) counts[s] = 0;
    for (const auto& j : all) ++counts[j->snapshot().state];
    return counts;
}

void JobQueue::finish(Job& job, JobState state, std::shared_ptr<const std::string> result, std::string code, std::string message) {
    Job::Snapshot snap;
    {
        std::lock_guard lock(job.mutex_);
        job.s_.state = state;
        job.s_.result = std::move(result);
        job.s_.errorCode = std::move(code);
        job.s_.errorMessage = std::move(message);
        if (state == JobState::Done) job.s_.progress = 1;
        job.s_.runMs = std::chrono::duration<double, std::milli>(Clock::now() - job.started_).count();
        snap = job.s_;
    }
    job.finished_.notify_all();
    {
        // Only asynchronous jobs count towards keepFinished: a synchronous request's job stays
        // until that request has its answer (release), or goes now when no one waits for it.
        std::lock_guard lock(mutex_);
        if (job.kept_) {
            finishedOrder_.push_back(job.id());
            while (finishedOrder_.size() > settings_.keepFinished) {
                jobs_.erase(finishedOrder_.front());
                finishedOrder_.pop_front();
            }
        } else if (job.waiters_ == 0) {
            jobs_.erase(job.id());
        }
    }
    if (onFinished_) onFinished_(job, snap);
}

void JobQueue::workerLoop() {
    for (;;) {
        std::shared_ptr<Job> job;
        {
            std::unique_lock lock(mutex_);
            wake_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
            if (queue_.empty()) return;  // stopping with nothing left
            job = queue_.front();
            queue_.pop_front();
            runningJobs_.push_back(job);
        }
        {
            std::lock_guard lock(job->mutex_);
            job->started_ = Clock::now();
            job->s_.state = JobState::Running;
        }
        JobState state = JobState::Done;
        std::shared_ptr<const std::string> result;
        std::string code, message;
        try {
            if (job->cancel_) throw engine::Error(engine::ErrorCode::Cancelled, "cancelled before it ran");
            result = job->work_(*job);
        } catch (const engine::Error& e) {
            code = engine::errorCodeName(e.code());
            message = e.what();
            state = JobState::Failed;
            if (e.code() == engine::ErrorCode::Cancelled) {
                if (job->timedOut_) code = "timeout", message = "the job ran past its time limit";
                else state = JobState::Cancelled;
            }
        } catch (const std::bad_alloc&) {
            state = JobState::Failed, code = "too_large", message = "the model needs more memory than the service allows";
        } catch (const std::exception& e) {
            state = JobState::Failed, code = "internal", message = e.what();
        }
        job->work_ = nullptr;  // what the work captured (the upload) is not kept with the result
        {
            std::lock_guard lock(mutex_);
            runningJobs_.erase(std::find(runningJobs_.begin(), runningJobs_.end(), job));
        }
        finish(*job, state, std::move(result), std::move(code), std::move(message));
    }
}

void JobQueue::watchdogLoop() {
    const auto limit = std::chrono::duration<double>(settings_.timeLimitSeconds);
    while (!stopping_) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        std::lock_guard lock(mutex_);
        for (const auto& job : runningJobs_) {
            std::lock_guard jl(job->mutex_);
            if (job->s_.state == JobState::Running && Clock::now() - job->started_ > limit && !job->cancel_) {
                job->timedOut_ = true;
                job->cancel_ = true;
            }
        }
    }
}

void JobQueue::drain(std::chrono::milliseconds grace) {
    draining_ = true;
    const auto deadline = Clock::now() + grace;
    while (Clock::now() < deadline) {
        {
            std::lock_guard lock(mutex_);
            if (queue_.empty() && runningJobs_.empty()) break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    std::vector<std::shared_ptr<Job>> left;
    {
        std::lock_guard lock(mutex_);
        left.assign(queue_.begin(), queue_.end());
        for (const auto& j : runningJobs_) j->cancel_ = true;
    }
    for (const auto& j : left) cancel(j->id());
    {
        std::lock_guard lock(mutex_);
        stopping_ = true;
    }
    wake_.notify_all();
    for (auto& w : workers_)
        if (w.joinable()) w.join();
    if (watchdog_.joinable()) watchdog_.join();
}

}  // namespace vantage::server
