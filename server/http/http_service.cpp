// Routes, uploads, authentication, the result cache, metrics and request logs.
#include <spdlog/spdlog.h>

#include "http_service.hpp"

#include "guarded_server.hpp"
#include "job_store.hpp"
#include "metrics.hpp"
#include "openapi_document.hpp"
#include "pipeline.hpp"
#include "redis_jobs.hpp"
#include "result_cache.hpp"
#include "texture_cache.hpp"
#include "ui_page.hpp"

#include "vantage/api/error_response.hpp"
#include "vantage/api/options.hpp"
#include "vantage/api/result.hpp"
#include "vantage/api/upload.hpp"
#include "vantage/engine/core/error.hpp"

#include <httplib.h>
#include <nlohmann/json.hpp>
#include <openssl/crypto.h>

#include <chrono>
#include <map>
#include <mutex>
#include <random>
#include <regex>
#include <thread>

namespace vantage::server {
namespace {

using Clock = std::chrono::steady_clock;

/// An error on its way to the client: code name, message, optional Retry-After seconds.
struct HttpError {
    std::string code, message;
    int retryAfter = 0;
};

void sendError(httplib::Response& res, const HttpError& e) {
    res.status = api::httpStatusFor(e.code);
    if (e.code == "method_not_allowed") res.status = 405;
    if (e.code == "busy" || e.code == "unavailable") res.status = e.code == "busy" ? 429 : 503;
    if (e.retryAfter > 0) res.set_header("Retry-After", std::to_string(e.retryAfter));
    res.set_content(api::errorJson(e.code, e.message), "application/json");
}

std::string randomHex(size_t bytes) {
    thread_local std::mt19937_64 rng{std::random_device{}()};
    static constexpr char digits[] = "0123456789abcdef";
    std::string out;
    for (size_t i = 0; i < bytes; ++i) {
        auto b = uint8_t(rng());
        out += digits[b >> 4], out += digits[b & 15];
    }
    return out;
}

/// nlohmann's dump throws on invalid UTF-8 (type_error 316); what a request put there is
/// replaced (U+FFFD) instead.
std::string dumpSafe(const nlohmann::json& j) { return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace); }

std::string statusJson(const std::string& id, const Job::Snapshot& s) {
    nlohmann::json j = {{"id", id}, {"status", jobStateName(s.state)}, {"progress", s.progress}, {"stage", s.stage}};
    std::string head = dumpSafe(j);
    head.pop_back();
    if (s.state == JobState::Done && s.result) return head + ",\"result\":" + *s.result + "}";
    if (s.state == JobState::Failed || s.state == JobState::Cancelled) {
        nlohmann::json e = {{"code", s.errorCode.empty() ? "cancelled" : s.errorCode}, {"message", s.errorMessage}};
        return head + ",\"error\":" + dumpSafe(e) + "}";
    }
    return head + "}";
}

/// A request id from the client is echoed and logged: only a short token is taken.
bool validRequestId(const std::string& id) {
    return !id.empty() && id.size() <= 64 && std::all_of(id.begin(), id.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.' || c == ':';
    });
}

/// The methods a path answers on a server with the API routes, the health routes and/or the web
/// page ("": no route has the path); the Allow header of a 405.
std::string allowedMethods(const std::string& path, bool api, bool health, bool page) {
    if (api && (path == "/v1/thumbnails" || path == "/v1/jobs")) return "POST";
    if (page && isPagePath(path)) return "GET, HEAD";
    if (api && std::regex_match(path, std::regex(R"(/v1/jobs/[0-9a-zA-Z]{1,64})"))) return "GET, HEAD, DELETE";
    if (api && path == "/openapi.json") return "GET, HEAD";
    if (health && (path == "/healthz" || path == "/readyz" || path == "/metrics")) return "GET, HEAD";
    return "";
}

/// `method` is one of the comma-separated `methods`.
bool listed(const std::string& methods, const std::string& method) {
    return (", " + methods + ",").find(", " + method + ",") != std::string::npos;
}

ConnectionLimits connectionLimits(const Config& c) {
    ConnectionLimits l;
    l.headTimeoutSeconds = c.headTimeoutSeconds;
    l.bodyTimeoutSeconds = c.bodyTimeoutSeconds;
    l.bodyMinBytesPerSecond = c.bodyMinBytesPerSecond;
    l.ioTimeoutSeconds = c.readTimeoutSeconds;
    l.maxBodyBytes = c.maxUploadBytes;
    l.maxInflightBodyBytes = c.maxInflightBodyBytes;
    l.maxConnections = c.maxConnections;
    l.maxConnectionsPerClient = c.maxConnectionsPerClient;
    l.trustedProxies = c.trustedProxies;
    l.unlimitedPaths = {"/healthz", "/readyz", "/metrics"};
    return l;
}

}  // namespace

struct HttpService::Impl {
    explicit Impl(Config c)
        : config(std::move(c)), cache(config.cacheMaxBytes), textureCache(config.cacheTextureBytes), budget(std::make_shared<InflightBudget>(config.maxInflightBodyBytes)),
          main(std::make_unique<GuardedServer>(connectionLimits(config), budget, [this](const Refusal& r) { refused(r); })),
          side(std::make_unique<GuardedServer>(connectionLimits(config), budget, [this](const Refusal& r) { refused(r); })) {
        for (const auto& key : config.apiKeys) keyDigests.push_back(api::sha256Hex(key));
        settings.load.maxUploadBytes = config.maxUploadBytes;
        settings.load.maxTriangles = config.maxTriangles;
        settings.load.maxVertices = config.maxVertices;
        settings.load.maxImagePixels = config.maxImagePixels;
        settings.load.maxInflatedBytes = config.maxInflatedBytes;
        if (config.cacheTextureBytes > 0) settings.load.textureCache = &textureCache;
        settings.roiMaxVertices = config.roiMaxVertices;
        settings.maxPathLength = config.renderPathLength;
        if (!config.environmentMap.empty()) settings.environmentMap = render::loadEnvironmentMap(config.environmentMap);
        settings.shadowCatcher = config.shadowCatcher;
        defaults.width = defaults.height = config.defaultSize;
        defaults.maxViews = config.defaultViews;
        defaults.samplesPerPixel = config.defaultSamplesPerPixel;
        defaults.format = render::parseImageFormat(config.defaultFormat);
        defaults.minElevationDeg = config.defaultMinElevationDeg;
        limits = {config.maxSize, config.maxSamplesPerPixel, config.maxViews};
        auto runner = [this](const SharedJobRequest& r, const std::atomic<bool>& cancel, const auto& progress) {
            return runJob(r, cancel, progress);
        };
        if (config.queueBackend == "redis") {
            RedisJobs::Settings rs;
            rs.url = config.redisUrl;
            rs.maxQueued = config.maxQueued;
            rs.workers = config.workers;
            rs.timeLimitSeconds = config.timeLimitSeconds;
            rs.visibilitySeconds = config.redisVisibilitySeconds;
            rs.ttlSeconds = config.redisTtlSeconds;
            jobs = std::make_unique<RedisJobs>(rs, runner, [this](const std::string& state) { metrics.job(state); });
        } else {
            jobs = std::make_unique<MemoryJobStore>(
                JobQueue::Settings{config.maxQueued, config.workers, config.timeLimitSeconds, config.keepFinishedJobs}, runner,
                [this](const Job&, const Job::Snapshot& s) { metrics.job(jobStateName(s.state)); });
        }
        routes(*main, true);
        if (config.metricsPort) routes(*side, false);
    }

    /// A job, on this replica's worker (whichever store queued it).
    std::shared_ptr<const std::string> runJob(const SharedJobRequest& r, const std::atomic<bool>& cancel,
                                                 const std::function<void(std::string_view, float)>& progress) {
        engine::MemoryFileSet files;
        for (const auto& [name, bytes] : r.files) files.add(name, std::string_view(bytes));
        api::ThumbnailOptions o = api::parseOptions(api::parseQueryString(r.query), defaults, limits);
        api::ThumbnailResult result = runPipeline(files, r.entry, r.sha256, o, settings, &cancel, progress);
        for (const auto& [name, bytes] : r.files) result.files.push_back({name, bytes.size(), api::sha256Hex(bytes)});
        for (const auto& [stage, ms] : result.timingsMs) metrics.stage(stage, ms / 1e3);
        metrics.rays(result.raysTraced);
        auto body = std::make_shared<const std::string>(api::resultJson(result));
        cache.put(r.cacheKey, body);
        return body;
    }

    SharedJobRequest sharedRequest(const api::Upload& up, const api::ThumbnailOptions& o, const std::string& key) const {
        SharedJobRequest r;
        for (const auto& name : up.files.names()) {
            auto bytes = up.files.find(name);
            r.files.emplace_back(name, std::string(reinterpret_cast<const char*>(bytes->data()), bytes->size()));
        }
        r.entry = up.entry, r.sha256 = up.sha256, r.query = api::optionsQuery(o), r.cacheKey = key;
        return r;
    }

    std::string submitJob(const api::Upload& up, const api::ThumbnailOptions& o, const std::string& key, JobStore::For who) {
        if (jobs->draining()) throw HttpError{"unavailable", "the service is shutting down", 5};
        auto id = jobs->submit(sharedRequest(up, o, key), who);
        if (!id) throw HttpError{"busy", "the job queue is full; retry later", 5};
        return *id;
    }

    Config config;
    PipelineSettings settings;
    api::ThumbnailOptions defaults;
    api::OptionLimits limits;
    Metrics metrics;
    ResultCache cache;
    ServiceTextureCache textureCache;
    std::vector<std::string> keyDigests;
    std::unique_ptr<JobStore> jobs;  // this process's queue, or the cluster's in Redis
    std::shared_ptr<InflightBudget> budget;  // upload bytes held by the main and metrics ports together
    std::unique_ptr<GuardedServer> main, side;
    int sidePort = 0;

    using Handler = std::function<void(const httplib::Request&, httplib::Response&)>;

    /// Every route goes through here: request id, authentication, errors as JSON, one log
    /// line, metrics.
    Handler wrap(const std::string& route, bool needsKey, Handler h) {
        return [this, route, needsKey, h](const httplib::Request& req, httplib::Response& res) {
            const auto start = Clock::now();
            const std::string given = req.get_header_value("X-Request-Id");
            const std::string requestId = validRequestId(given) ? given : randomHex(8);
            res.set_header("X-Request-Id", requestId);
            try {
                if (needsKey && !authorized(req)) throw HttpError{"unauthorized", "a valid 'Authorization: Bearer KEY' header is required"};
                h(req, res);
            } catch (const HttpError& e) {
                sendError(res, e);
            } catch (const api::BadOption& e) {
                sendError(res, {"bad_option", e.what()});
            } catch (const BackendUnavailable& e) {
                sendError(res, {"unavailable", e.what(), 2});
            } catch (const engine::Error& e) {
                sendError(res, {std::string(engine::errorCodeName(e.code())), e.what()});
            } catch (const std::bad_alloc&) {
                sendError(res, {"too_large", "the request needs more memory than the service allows"});
            } catch (const std::exception& e) {
                logInternal(req, requestId, e.what());
                sendError(res, {"internal", "internal error"});
            } catch (...) {
                logInternal(req, requestId, "an exception that is not a std::exception");
                sendError(res, {"internal", "internal error"});
            }
            if (res.status == -1) res.status = 200;  // cpp-httplib's "not set"
            const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
            metrics.request(route, res.status, seconds);
            logRequest(req, res, requestId, seconds);
        };
    }

    void logRequest(const httplib::Request& req, const httplib::Response& res, const std::string& requestId, double seconds) {
        const std::string jobId = res.get_header_value("X-Job-Id");
        const std::string method = api::printable(req.method, 32), path = api::printable(req.path);
        if (config.logJson) {
            nlohmann::json j = {{"method", method}, {"path", path}, {"status", res.status}, {"bytes", res.body.size()},
                                {"ms", seconds * 1e3}, {"request_id", requestId}, {"job_id", jobId}};
            spdlog::info("{}", dumpSafe(j));
        } else {
            spdlog::info("{} {} {} {}B {:.1f}ms request={} job={}", method, path, res.status, res.body.size(), seconds * 1e3, requestId,
                         jobId.empty() ? "-" : jobId);
        }
    }

    /// A 500: a bug, logged with what was thrown (never sent to the client).
    void logInternal(const httplib::Request& req, const std::string& requestId, const std::string& what) {
        spdlog::error("{}", logText(config.logJson, "request " + requestId + " " + api::printable(req.method, 32) + " " +
                                                        api::printable(req.path) + ": " + api::printable(what, 1024)));
    }

    /// What a connection's stream answered by itself (limits, deadlines, framing): logged and
    /// counted like a route's answer.
    void refused(const Refusal& r) {
        metrics.request("connection", r.status, 0);
        spdlog::info("{}", logText(config.logJson, "connection from " + r.client + " refused: " + std::to_string(r.status) + " " + r.code + ": " +
                                                       api::printable(r.message)));
    }

    /// Bearer keys compared by their SHA-256 in constant time: neither the key's bytes nor its
    /// length change the comparison's duration.
    bool authorized(const httplib::Request& req) const {
        if (keyDigests.empty()) return true;
        const std::string header = req.get_header_value("Authorization");
        if (header.rfind("Bearer ", 0) != 0) return false;
        const std::string digest = api::sha256Hex(header.substr(7));
        bool ok = false;
        for (const auto& k : keyDigests) ok |= CRYPTO_memcmp(k.data(), digest.data(), k.size()) == 0;
        return ok;
    }

    std::shared_ptr<api::Upload> upload(const httplib::Request& req) {
        if (req.is_multipart_form_data()) {
            std::vector<api::UploadPart> parts;
            for (const auto& [field, f] : req.files) parts.push_back({f.name, f.filename, api::printable(f.content_type), f.content});
            if (parts.empty()) throw HttpError{"invalid_input", "a multipart body without parts"};
            return std::make_shared<api::Upload>(api::uploadFromParts(parts));
        }
        return std::make_shared<api::Upload>(api::uploadFromBody(api::printable(req.get_header_value("Content-Type")), req.body));
    }

    /// Names and values are printable() before they are parsed, so that a message quoting one
    /// is valid UTF-8 and whole (valid options are plain ASCII and unchanged by it).
    api::ThumbnailOptions options(const httplib::Request& req) const {
        api::QueryParams params;
        for (const auto& [name, value] : req.params) params.emplace_back(api::printable(name, 64), api::printable(value, 128));
        return api::parseOptions(params, defaults, limits);
    }

    static std::string etagOf(const std::string& key) {
        std::string tag = "\"";
        tag.append(key, 0, 32);
        tag += '"';
        return tag;
    }

    void thumbnails(GuardedServer& server, const httplib::Request& req, httplib::Response& res) {
        api::ThumbnailOptions o = options(req);
        auto up = upload(req);
        const std::string key = api::sha256Hex(up->sha256 + "|" + api::normalizedOptions(o));
        const std::string etag = etagOf(key);
        res.set_header("ETag", etag);
        if (auto hit = cache.get(key)) {
            metrics.cache(true);
            if (req.get_header_value("If-None-Match") == etag) {
                res.status = 304;
                return;
            }
            res.set_content(*hit, "application/json");
            return;
        }
        metrics.cache(false);
        const std::string id = submitJob(*up, o, key, JobStore::For::Waiter);
        up.reset();  // the job has its copy
        res.set_header("X-Job-Id", id);
        std::optional<Job::Snapshot> s;
        for (;;) {
            s = jobs->wait(id, std::chrono::milliseconds(250));
            if (!s) throw HttpError{"internal", "job " + id + " vanished"};
            if (s->state != JobState::Queued && s->state != JobState::Running) break;
            if (server.clientGone(req)) {
                // Nobody reads the answer: the job is cancelled unless someone else waits for it.
                const bool cancelled = jobs->release(id);
                throw HttpError{"cancelled", cancelled ? "the client went away; its job was cancelled" : "the client went away"};
            }
        }
        jobs->release(id);  // answered here; its result lives on in the cache
        if (s->state == JobState::Done) {
            res.set_content(*s->result, "application/json");
            return;
        }
        throw HttpError{s->errorCode.empty() ? "cancelled" : s->errorCode, s->errorMessage};
    }

    void createJob(const httplib::Request& req, httplib::Response& res) {
        api::ThumbnailOptions o = options(req);
        auto up = upload(req);
        const std::string key = api::sha256Hex(up->sha256 + "|" + api::normalizedOptions(o));
        std::optional<std::string> id;
        if (auto hit = cache.get(key)) {
            metrics.cache(true);
            id = jobs->finished(hit);  // the memory store keeps it as a done job; Redis dedups itself
        } else {
            metrics.cache(false);
        }
        if (!id) id = submitJob(*up, o, key, JobStore::For::Later);
        res.status = 202;
        res.set_header("X-Job-Id", *id);
        res.set_header("Location", "/v1/jobs/" + *id);
        res.set_content(nlohmann::json{{"id", *id}, {"status_url", "/v1/jobs/" + *id}}.dump(), "application/json");
    }

    void routes(GuardedServer& s, bool api) {
        if (api) {
            s.Post("/v1/thumbnails", wrap("/v1/thumbnails", true, [this, &s](auto& q, auto& r) { thumbnails(s, q, r); }));
            s.Post("/v1/jobs", wrap("/v1/jobs", true, [this](auto& q, auto& r) { createJob(q, r); }));
            s.Get(R"(/v1/jobs/([0-9a-zA-Z]{1,64}))", wrap("/v1/jobs/{id}", true, [this](const httplib::Request& q, httplib::Response& r) {
                      const std::string id = q.matches[1];
                      auto found = jobs->find(id);
                      if (!found) throw HttpError{"not_found", "no job '" + id + "'"};
                      r.set_header("X-Job-Id", id);
                      r.set_content(statusJson(id, *found), "application/json");
                  }));
            s.Delete(R"(/v1/jobs/([0-9a-zA-Z]{1,64}))", wrap("/v1/jobs/{id}", true, [this](const httplib::Request& q, httplib::Response& r) {
                         const std::string id = q.matches[1];
                         if (!jobs->cancel(id)) throw HttpError{"not_found", "no job '" + id + "'"};
                         auto found = jobs->wait(id, std::chrono::milliseconds(500));  // let a running job stop
                         r.set_header("X-Job-Id", id);
                         r.set_content(found ? statusJson(id, *found) : "{}", "application/json");
                     }));
            s.Get("/openapi.json", wrap("/openapi.json", false, [](auto&, httplib::Response& r) {
                      r.set_content(std::string(openApiDocument()), "application/json");
                  }));
            // The web page needs no key (it asks for one when the API does).
            if (config.ui)
                for (const PageResource& p : pageResources())
                    s.Get(pageRoutePattern(p), wrap(std::string(p.path), false, [&p](auto&, httplib::Response& r) { servePageResource(p, r); }));
        }
        if (!api || !config.metricsPort) {
            s.Get("/healthz", wrap("/healthz", false, [](auto&, httplib::Response& r) { r.set_content("{\"status\":\"ok\"}", "application/json"); }));
            s.Get("/readyz", wrap("/readyz", false, [this](auto&, httplib::Response& r) {
                      if (jobs->draining()) throw HttpError{"unavailable", "draining", 5};
                      if (!jobs->ready()) throw HttpError{"unavailable", "the job queue is full (or Redis is unreachable)", 5};
                      r.set_content("{\"status\":\"ready\"}", "application/json");
                  }));
            s.Get("/metrics", wrap("/metrics", false, [this](auto&, httplib::Response& r) { r.set_content(metricsText(), "text/plain; version=0.0.4"); }));
        }
        const bool health = !api || !config.metricsPort;
        const bool page = api && config.ui;
        s.set_error_handler([](const httplib::Request&, httplib::Response& res) {
            if (!res.body.empty()) return;
            const char* code = res.status == 404 ? "not_found" : res.status == 413 ? "too_large" : res.status == 405 ? "invalid_input"
                               : res.status < 500 ? "invalid_input" : "internal";
            std::string message = res.status == 404 ? "no such route" : res.status == 413 ? "the upload exceeds limits.max_upload_bytes" : "bad request";
            res.set_content(api::errorJson(code, message), "application/json");
        });
        // What cpp-httplib answers itself (no route, 413 while reading the body) is logged and
        // counted here; the routes' own answers carry X-Request-Id and were logged by wrap().
        s.set_logger([this, &s](const httplib::Request& req, const httplib::Response& res) {
            if (res.has_header("X-Request-Id") || s.refused(req)) return;  // logged by wrap() or refused()
            metrics.request("unmatched", res.status, 0);
            logRequest(req, res, "-", 0);
        });
        // Before the body is read: a request the connection has answered itself (a limit, a
        // deadline, ambiguous framing) goes no further; a method a path does not have is 405.
        s.set_pre_routing_handler([this, &s, api, health, page](const httplib::Request& req, httplib::Response& res) {
            if (s.refused(req)) return httplib::Server::HandlerResponse::Handled;
            const std::string allow = allowedMethods(req.path, api, health, page);
            if (allow.empty() || listed(allow, req.method)) return httplib::Server::HandlerResponse::Unhandled;
            res.set_header("Allow", allow);
            res.set_header("Connection", "close");  // its body, if any, is not read
            s.closeAfterResponse(req);
            sendError(res, {"method_not_allowed", api::printable(req.method, 32) + " is not one of " + allow + " on this path"});
            return httplib::Server::HandlerResponse::Handled;
        });
        // A bug that escaped wrap() (or the error handler): logged and counted, the exception's
        // text kept out of the answer (cpp-httplib's default puts it in a header).
        s.set_exception_handler([this](const httplib::Request& req, httplib::Response& res, std::exception_ptr ep) {
            std::string what = "unknown exception";
            try {
                std::rethrow_exception(ep);
            } catch (const std::exception& e) {
                what = e.what();
            } catch (...) {
            }
            logInternal(req, "-", what);
            metrics.request("unmatched", 500, 0);
            res.headers.clear();
            res.status = 500;
            res.set_content(api::errorJson("internal", "internal error"), "application/json");
        });
        s.set_payload_max_length(config.maxUploadBytes);
        s.set_tcp_nodelay(true);
        s.set_read_timeout(config.readTimeoutSeconds);
        s.set_write_timeout(config.readTimeoutSeconds);
    }

    std::string metricsText() const {
        JobStore::Gauges j = jobs->gauges();
        Gauges g;
        g.queueDepth = j.queued;
        g.running = j.running;
        g.jobsByState = j.byState;
        g.clusterQueueDepth = j.clusterDepth, g.clusterOldestAgeSeconds = j.oldestAgeSeconds;
        g.cacheBytes = cache.bytes();
        g.cacheEntries = cache.entries();
        g.textureCacheHits = textureCache.hits(), g.textureCacheMisses = textureCache.misses();
        g.textureCacheBytes = textureCache.bytes(), g.textureCacheEntries = textureCache.entries();
        g.ready = !jobs->draining() && jobs->ready();
        return metrics.text(g);
    }
};

HttpService::HttpService(Config c) : impl_(std::make_unique<Impl>(std::move(c))) {}
HttpService::~HttpService() {
    if (impl_) impl_->jobs->drain(std::chrono::milliseconds(0));
}

double HttpService::warmUp() {
    const auto start = std::chrono::steady_clock::now();
    engine::MemoryFileSet files;
    files.add("warm-up.obj", warmUpModelObj());
    api::ThumbnailOptions o = impl_->defaults;
    o.width = o.height = 64;
    o.samplesPerPixel = 4;
    o.maxViews = 2;
    o.heatmap = true;
    runPipeline(files, "warm-up.obj", "", o, impl_->settings);
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

int HttpService::bind() {
    auto& i = *impl_;
    int port = i.config.port;
    if (port == 0) port = i.main->bind_to_any_port(i.config.host);
    else if (!i.main->bind_to_port(i.config.host, port)) port = -1;
    if (port < 0) throw engine::Error(engine::ErrorCode::InvalidInput, "cannot listen on " + i.config.host + ":" + std::to_string(i.config.port));
    if (i.config.metricsPort) {
        if (!i.side->bind_to_port(i.config.host, i.config.metricsPort))
            throw engine::Error(engine::ErrorCode::InvalidInput, "cannot listen on metrics port " + std::to_string(i.config.metricsPort));
        i.sidePort = i.config.metricsPort;
    }
    return port;
}

int HttpService::metricsPort() const { return impl_->sidePort; }

void HttpService::serveConnection(int socket) { impl_->main->serveSocket(socket); }

void HttpService::run() {
    auto& i = *impl_;
    std::thread side;
    if (i.sidePort) side = std::thread([&] { i.side->listen_after_bind(); });
    i.main->listen_after_bind();
    if (side.joinable()) side.join();
}

void HttpService::shutdown() {
    auto& i = *impl_;
    spdlog::info("{}", logText(i.config.logJson, fmt::format("shutting down: draining jobs for up to {:g} s", i.config.shutdownGraceSeconds)));
    i.jobs->drain(std::chrono::milliseconds(int64_t(i.config.shutdownGraceSeconds * 1000)));
    i.main->stop();
    if (i.sidePort) i.side->stop();
}

}  // namespace vantage::server
