#include "redis_jobs.hpp"

#include "vantage/engine/core/error.hpp"

#include <hiredis/hiredis.h>
#include <unistd.h>

#include <mutex>

namespace vantage::server {
namespace {

using Clock = std::chrono::steady_clock;

/// A copy of a hiredis reply, so that nothing outlives freeReplyObject.
struct Reply {
    int type = REDIS_REPLY_NIL;
    long long integer = 0;
    std::string str;
    std::vector<Reply> elements;
    bool nil() const { return type == REDIS_REPLY_NIL; }
};

Reply copyReply(const redisReply* r) {
    Reply out;
    out.type = r->type;
    out.integer = r->integer;
    if (r->str) out.str.assign(r->str, r->len);
    for (size_t i = 0; i < r->elements; ++i) out.elements.push_back(copyReply(r->element[i]));
    return out;
}

JobState stateOf(const std::string& s) {
    if (s == "running") return JobState::Running;
    if (s == "done") return JobState::Done;
    if (s == "failed") return JobState::Failed;
    if (s == "cancelled") return JobState::Cancelled;
    return JobState::Queued;
}

std::map<std::string, std::string> hashOf(const Reply& r) {
    std::map<std::string, std::string> m;
    for (size_t i = 0; i + 1 < r.elements.size(); i += 2) m[r.elements[i].str] = r.elements[i + 1].str;
    return m;
}

}  // namespace

/// One hiredis connection, reconnected on demand; a failure throws BackendUnavailable.
class RedisJobs::Connection {
  public:
    Connection(std::string host, int port) : host_(std::move(host)), port_(port) {}
    ~Connection() {
        if (ctx_) redisFree(ctx_);
    }
    Reply command(const std::vector<std::string>& args, int timeoutMs = 2000) {
        std::lock_guard lock(mutex_);
        for (int attempt = 0; attempt < 2; ++attempt) {
            if (!ctx_) connect();
            timeval tv{timeoutMs / 1000, (timeoutMs % 1000) * 1000};
            redisSetTimeout(ctx_, tv);
            std::vector<const char*> argv;
            std::vector<size_t> lens;
            for (const auto& a : args) argv.push_back(a.data()), lens.push_back(a.size());
            auto* r = static_cast<redisReply*>(redisCommandArgv(ctx_, int(args.size()), argv.data(), lens.data()));
            if (!r) {  // connection broken: once more on a fresh one
                redisFree(ctx_);
                ctx_ = nullptr;
                continue;
            }
            Reply out = copyReply(r);
            freeReplyObject(r);
            if (out.type == REDIS_REPLY_ERROR) throw BackendUnavailable("redis: " + out.str);
            return out;
        }
        throw BackendUnavailable("redis at " + host_ + ":" + std::to_string(port_) + " is unreachable");
    }

  private:
    void connect() {
        timeval tv{1, 0};
        ctx_ = redisConnectWithTimeout(host_.c_str(), port_, tv);
        if (!ctx_ || ctx_->err) {
            std::string why = ctx_ ? ctx_->errstr : "no memory";
            if (ctx_) redisFree(ctx_);
            ctx_ = nullptr;
            throw BackendUnavailable("redis at " + host_ + ":" + std::to_string(port_) + " is unreachable: " + why);
        }
    }
    std::string host_;
    int port_;
    std::mutex mutex_;
    redisContext* ctx_ = nullptr;
};

RedisJobs::RedisJobs(Settings s, Runner runner, FinishedFn onFinished)
    : settings_(std::move(s)), runner_(std::move(runner)), onFinished_(std::move(onFinished)) {
    std::string rest = settings_.url;
    if (rest.rfind("redis://", 0) == 0) rest = rest.substr(8);
    if (auto slash = rest.find('/'); slash != std::string::npos) rest = rest.substr(0, slash);
    if (auto colon = rest.rfind(':'); colon != std::string::npos) {
        host_ = rest.substr(0, colon);
        port_ = std::atoi(rest.c_str() + colon + 1);
    } else {
        host_ = rest;
    }
    if (host_.empty() || port_ <= 0 || port_ > 65535)
        throw engine::Error(engine::ErrorCode::InvalidInput, "config: queue.redis_url '" + settings_.url + "' is not redis://HOST:PORT");
    requests_ = std::make_unique<Connection>(host_, port_);
    for (int i = 0; i < std::max(1, settings_.workers); ++i) workers_.emplace_back([this, i] { workerLoop(i); });
}

RedisJobs::~RedisJobs() { drain(std::chrono::milliseconds(0)); }

void RedisJobs::drain(std::chrono::milliseconds) {
    stopping_ = true;
    for (auto& w : workers_)
        if (w.joinable()) w.join();
}

std::optional<Job::Snapshot> RedisJobs::wait(const std::string& id, std::chrono::milliseconds timeout) {
    const auto end = Clock::now() + timeout;
    for (;;) {
        auto s = find(id);
        if (!s || (s->state != JobState::Queued && s->state != JobState::Running) || Clock::now() >= end) return s;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
}

JobStore::Gauges RedisJobs::gauges() {
    Gauges g;
    try {
        auto [depth, age] = this->depth();
        g.clusterDepth = double(depth), g.oldestAgeSeconds = age;
    } catch (const BackendUnavailable&) {
        g.clusterDepth = -1;
    }
    return g;
}

std::optional<std::string> RedisJobs::submit(const SharedJobRequest& r, For) {
    const std::string ttl = std::to_string(int64_t(settings_.ttlSeconds));
    // A duplicate (same files and options) that is still known returns the first job.
    const std::string dedup = key("dedup", r.cacheKey);
    Reply existing = requests_->command({"GET", dedup});
    if (!existing.nil()) {
        Reply state = requests_->command({"HGET", key("job", existing.str), "state"});
        if (!state.nil() && state.str != "failed" && state.str != "cancelled") return existing.str;
    }
    Reply length = requests_->command({"XLEN", stream()});
    if (size_t(length.integer) >= settings_.maxQueued) return std::nullopt;
    const std::string id = newJobId();
    std::vector<std::string> files = {"HSET", key("files", id)};
    for (const auto& [name, bytes] : r.files) files.push_back("f:" + name), files.push_back(bytes);
    files.push_back("entry"), files.push_back(r.entry);
    files.push_back("sha256"), files.push_back(r.sha256);
    files.push_back("query"), files.push_back(r.query);
    files.push_back("cache_key"), files.push_back(r.cacheKey);
    requests_->command(files);
    requests_->command({"EXPIRE", key("files", id), ttl});
    const auto now = std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
    requests_->command({"HSET", key("job", id), "state", "queued", "progress", "0", "stage", "", "submitted_ms", now});
    requests_->command({"EXPIRE", key("job", id), ttl});
    requests_->command({"SET", dedup, id, "EX", ttl});
    requests_->command({"XADD", stream(), "*", "id", id});
    return id;
}

std::optional<Job::Snapshot> RedisJobs::find(const std::string& id) {
    Reply h = requests_->command({"HGETALL", key("job", id)});
    if (h.elements.empty()) return std::nullopt;
    auto m = hashOf(h);
    Job::Snapshot s;
    s.state = stateOf(m["state"]);
    s.progress = float(std::atof(m["progress"].c_str()));
    s.stage = m["stage"];
    if (s.state == JobState::Done) s.result = std::make_shared<const std::string>(m["result"]);
    s.errorCode = m["error_code"];
    s.errorMessage = m["error_message"];
    return s;
}

bool RedisJobs::cancel(const std::string& id) {
    Reply exists = requests_->command({"EXISTS", key("job", id)});
    if (exists.integer == 0) return false;
    requests_->command({"SET", key("cancel", id), "1", "EX", std::to_string(int64_t(settings_.ttlSeconds))});
    // A job nobody has started yet is cancelled right here; a running one by its worker.
    Reply state = requests_->command({"HGET", key("job", id), "state"});
    if (state.str == "queued")
        requests_->command({"HSET", key("job", id), "state", "cancelled", "error_code", "cancelled", "error_message", "cancelled before it ran"});
    return true;
}

bool RedisJobs::ready() {
    if (stopping_) return false;
    try {
        Reply length = requests_->command({"XLEN", stream()}, 500);
        return size_t(length.integer) < settings_.maxQueued;
    } catch (const BackendUnavailable&) {
        return false;
    }
}

std::pair<size_t, double> RedisJobs::depth() {
    Reply length = requests_->command({"XLEN", stream()}, 500);
    Reply first = requests_->command({"XRANGE", stream(), "-", "+", "COUNT", "1"}, 500);
    double age = 0;
    if (!first.elements.empty() && !first.elements[0].elements.empty()) {
        const std::string& entry = first.elements[0].elements[0].str;  // "ms-seq"
        long long ms = std::atoll(entry.c_str());
        long long now = std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
        age = double(now - ms) / 1000;
    }
    return {size_t(length.integer), age};
}

void RedisJobs::workerLoop(int index) {
    char host[256] = {};
    gethostname(host, sizeof host - 1);
    const std::string consumer = std::string(host) + "-" + std::to_string(getpid()) + "-" + std::to_string(index);
    Connection conn(host_, port_);
    bool grouped = false;
    const std::string visibility = std::to_string(int64_t(settings_.visibilitySeconds * 1000));
    while (!stopping_) {
        try {
            if (!grouped) {
                try {
                    conn.command({"XGROUP", "CREATE", stream(), "workers", "0", "MKSTREAM"});
                } catch (const BackendUnavailable& e) {
                    if (std::string(e.what()).find("BUSYGROUP") == std::string::npos) throw;
                }
                grouped = true;
            }
            // First a job whose worker stopped refreshing its claim, then a new one.
            std::string entryId, jobId;
            Reply claimed = conn.command({"XAUTOCLAIM", stream(), "workers", consumer, visibility, "0-0", "COUNT", "1"});
            if (claimed.elements.size() >= 2 && !claimed.elements[1].elements.empty()) {
                const Reply& e = claimed.elements[1].elements[0];
                if (e.elements.size() >= 2 && e.elements[1].elements.size() >= 2) entryId = e.elements[0].str, jobId = e.elements[1].elements[1].str;
            }
            if (entryId.empty()) {
                Reply r = conn.command({"XREADGROUP", "GROUP", "workers", consumer, "COUNT", "1", "BLOCK", "500", "STREAMS", stream(), ">"}, 3000);
                if (!r.nil() && !r.elements.empty() && r.elements[0].elements.size() >= 2 && !r.elements[0].elements[1].elements.empty()) {
                    const Reply& e = r.elements[0].elements[1].elements[0];
                    if (e.elements.size() >= 2 && e.elements[1].elements.size() >= 2) entryId = e.elements[0].str, jobId = e.elements[1].elements[1].str;
                }
            }
            if (!entryId.empty()) process(conn, entryId, jobId, consumer);
        } catch (const BackendUnavailable&) {
            grouped = false;
            std::this_thread::sleep_for(std::chrono::milliseconds(200));  // Redis away: retry until it is back
        }
    }
}

void RedisJobs::process(Connection& conn, const std::string& entryId, const std::string& jobId, const std::string& consumer) {
    const std::string ttl = std::to_string(int64_t(settings_.ttlSeconds));
    auto finishEntry = [&] {
        conn.command({"XACK", stream(), "workers", entryId});
        conn.command({"XDEL", stream(), entryId});
    };
    Reply state = conn.command({"HGET", key("job", jobId), "state"});
    if (state.nil() || state.str == "done" || state.str == "cancelled" || state.str == "failed") {
        finishEntry();  // done elsewhere (a reclaimed duplicate delivery) or expired
        return;
    }
    Reply filesReply = conn.command({"HGETALL", key("files", jobId)});
    auto fields = hashOf(filesReply);
    SharedJobRequest request;
    for (auto& [name, value] : fields) {
        if (name.rfind("f:", 0) == 0) request.files.emplace_back(name.substr(2), std::move(value));
    }
    request.entry = fields["entry"], request.sha256 = fields["sha256"], request.query = fields["query"], request.cacheKey = fields["cache_key"];
    conn.command({"HSET", key("job", jobId), "state", "running", "worker", consumer});

    std::atomic<bool> cancel{false}, timedOut{false}, finished{false};
    std::mutex progressMutex;
    std::string stage;
    float progress = 0;
    // The heartbeat keeps the claim fresh, writes progress, and carries DELETE and the time
    // limit into the work, on its own connection.
    std::thread heartbeat([&] {
        Connection hb(host_, port_);
        const auto start = Clock::now();
        while (!finished) {
            std::this_thread::sleep_for(std::chrono::milliseconds(100));
            try {
                hb.command({"XCLAIM", stream(), "workers", consumer, "0", entryId, "JUSTID"});
                std::string s;
                float p;
                {
                    std::lock_guard lock(progressMutex);
                    s = stage, p = progress;
                }
                hb.command({"HSET", key("job", jobId), "stage", s, "progress", std::to_string(p)});
                if (hb.command({"EXISTS", key("cancel", jobId)}).integer) cancel = true;
            } catch (const BackendUnavailable&) {
            }
            if (std::chrono::duration<double>(Clock::now() - start).count() > settings_.timeLimitSeconds) timedOut = true, cancel = true;
        }
    });
    std::vector<std::string> fin = {"HSET", key("job", jobId)};
    try {
        auto result = runner_(request, cancel, [&](std::string_view s, float p) {
            std::lock_guard lock(progressMutex);
            stage = std::string(s), progress = p;
        });
        fin.insert(fin.end(), {"state", "done", "progress", "1", "stage", "done", "result", *result});
    } catch (const engine::Error& e) {
        std::string code(engine::errorCodeName(e.code()));
        std::string st = "failed";
        if (e.code() == engine::ErrorCode::Cancelled) {
            if (timedOut) code = "timeout";
            else st = "cancelled";
        }
        fin.insert(fin.end(), {"state", st, "error_code", code, "error_message", timedOut ? "the job ran past its time limit" : e.what()});
    } catch (const std::exception& e) {
        fin.insert(fin.end(), {"state", "failed", "error_code", "internal", "error_message", e.what()});
    }
    finished = true;
    heartbeat.join();
    conn.command(fin);
    conn.command({"EXPIRE", key("job", jobId), ttl});
    conn.command({"DEL", key("files", jobId)});
    finishEntry();
    if (onFinished_) onFinished_(fin[3]);  // fin: HSET key state <state> ...
}

}  // namespace vantage::server
