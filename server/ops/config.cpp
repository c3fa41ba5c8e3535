#include "config.hpp"

#include "vantage/engine/core/error.hpp"

#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace vantage::server {
namespace {

using nlohmann::json;
using engine::Error;
using engine::ErrorCode;

/// One table binds each key to its field: the defaults, the file, the environment, the flags
/// and the description all come from it.
template <class F>
void forEachKey(Config& c, F&& f) {
    f("server.host", c.host);
    f("server.port", c.port);
    f("server.metrics_port", c.metricsPort);
    f("server.read_timeout_s", c.readTimeoutSeconds);
    f("server.head_timeout_s", c.headTimeoutSeconds);
    f("server.body_timeout_s", c.bodyTimeoutSeconds);
    f("server.body_min_bytes_per_s", c.bodyMinBytesPerSecond);
    f("server.max_connections", c.maxConnections);
    f("server.max_connections_per_client", c.maxConnectionsPerClient);
    f("server.trusted_proxies", c.trustedProxies);
    f("server.warm_up", c.warmUp);
    f("server.ui", c.ui);
    f("limits.max_upload_bytes", c.maxUploadBytes);
    f("limits.max_inflight_body_bytes", c.maxInflightBodyBytes);
    f("limits.max_triangles", c.maxTriangles);
    f("limits.max_vertices", c.maxVertices);
    f("limits.max_image_pixels", c.maxImagePixels);
    f("limits.max_inflated_bytes", c.maxInflatedBytes);
    f("limits.max_size", c.maxSize);
    f("limits.max_spp", c.maxSamplesPerPixel);
    f("limits.max_views", c.maxViews);
    f("queue.max_queued", c.maxQueued);
    f("queue.workers", c.workers);
    f("queue.time_limit_s", c.timeLimitSeconds);
    f("queue.keep_finished", c.keepFinishedJobs);
    f("queue.backend", c.queueBackend);
    f("queue.redis_url", c.redisUrl);
    f("queue.visibility_timeout_s", c.redisVisibilitySeconds);
    f("queue.result_ttl_s", c.redisTtlSeconds);
    f("cache.max_bytes", c.cacheMaxBytes);
    f("cache.texture_bytes", c.cacheTextureBytes);
    f("auth.api_keys", c.apiKeys);
    f("defaults.size", c.defaultSize);
    f("defaults.views", c.defaultViews);
    f("defaults.spp", c.defaultSamplesPerPixel);
    f("defaults.format", c.defaultFormat);
    f("defaults.min_elevation_deg", c.defaultMinElevationDeg);
    f("roi.max_vertices", c.roiMaxVertices);
    f("render.path_length", c.renderPathLength);
    f("render.environment_map", c.environmentMap);
    f("render.shadow_catcher", c.shadowCatcher);
    f("log.level", c.logLevel);
    f("log.json", c.logJson);
    f("shutdown.grace_s", c.shutdownGraceSeconds);
}

template <class T>
void assign(const std::string& key, T& field, const json& v) {
    try {
        field = v.get<T>();
    } catch (const std::exception&) {
        throw Error(ErrorCode::InvalidInput, "config: '" + key + "' has the wrong type (" + v.dump() + ")");
    }
}

/// A value given as text (environment, flag) read as the field's type.
template <class T>
void assignText(const std::string& key, T& field, const std::string& text) {
    if constexpr (std::is_same_v<T, std::string>) {
        field = text;
    } else if constexpr (std::is_same_v<T, std::vector<std::string>>) {
        field.clear();
        size_t start = 0;
        while (start <= text.size()) {
            size_t comma = text.find(',', start);
            std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
            if (!item.empty()) field.push_back(item);
            if (comma == std::string::npos) break;
            start = comma + 1;
        }
    } else if constexpr (std::is_same_v<T, bool>) {
        if (text == "true" || text == "1") field = true;
        else if (text == "false" || text == "0") field = false;
        else throw Error(ErrorCode::InvalidInput, "config: '" + key + "' wants true or false, not '" + text + "'");
    } else {
        json v;
        try {
            v = json::parse(text);
        } catch (const std::exception&) {
            throw Error(ErrorCode::InvalidInput, "config: '" + key + "' wants a number, not '" + text + "'");
        }
        if (!v.is_number() || (std::is_integral_v<T> && !v.is_number_integer()) || (std::is_unsigned_v<T> && v.is_number() && v.get<double>() < 0))
            throw Error(ErrorCode::InvalidInput, "config: '" + key + "' wants " + (std::is_integral_v<T> ? "a whole number" : "a number") + ", not '" + text + "'");
        assign(key, field, v);
    }
}

std::string envName(const std::string& key) {
    std::string n = "VANTAGE_";
    for (char c : key) n += c == '.' ? '_' : char(std::toupper(static_cast<unsigned char>(c)));
    return n;
}

void validate(const Config& c) {
    auto bad = [](const std::string& what) { throw Error(ErrorCode::InvalidInput, "config: " + what); };
    if (c.port < 0 || c.port > 65535) bad("server.port must be in 0..65535");
    if (c.metricsPort < 0 || c.metricsPort > 65535) bad("server.metrics_port must be in 0..65535");
    if (c.maxConnections < 1 || c.maxConnections > 900) bad("server.max_connections must be in 1..900");  // select() in httplib: fds < 1024
    if (c.maxConnectionsPerClient < 1) bad("server.max_connections_per_client must be at least 1");
    if (!(c.headTimeoutSeconds > 0) || !(c.bodyTimeoutSeconds > 0) || !(c.bodyMinBytesPerSecond > 0))
        bad("server.head_timeout_s, server.body_timeout_s and server.body_min_bytes_per_s must be positive");
    if (c.readTimeoutSeconds < 1) bad("server.read_timeout_s must be at least 1");
    if (c.maxInflightBodyBytes < c.maxUploadBytes) bad("limits.max_inflight_body_bytes must be at least limits.max_upload_bytes");
    if (c.workers < 1 || c.workers > 64) bad("queue.workers must be in 1..64");
    if (c.maxQueued < 1) bad("queue.max_queued must be at least 1");
    if (!(c.timeLimitSeconds > 0)) bad("queue.time_limit_s must be positive");
    if (c.queueBackend != "memory" && c.queueBackend != "redis") bad("queue.backend must be memory or redis");
    if (c.roiMaxVertices < 64 || c.roiMaxVertices > 50000) bad("roi.max_vertices must be in 64..50000");
    if (c.defaultSize < 16 || c.defaultSize > c.maxSize) bad("defaults.size must be in 16..limits.max_size");
    if (c.renderPathLength < 1 || c.renderPathLength > 64) bad("render.path_length must be in 1..64");
    if (c.logLevel != "trace" && c.logLevel != "debug" && c.logLevel != "info" && c.logLevel != "warn" && c.logLevel != "error")
        bad("log.level must be trace, debug, info, warn or error");
}

}  // namespace

Config loadConfig(const std::vector<std::string>& args, const std::string& defaultFile) {
    Config c;
    // --config and flags first pass: which file.
    std::string file;
    bool fileRequired = false;
    for (size_t i = 0; i < args.size(); ++i) {
        if (args[i] == "--config" && i + 1 < args.size()) file = args[i + 1], fileRequired = true;
        else if (args[i].rfind("--config=", 0) == 0) file = args[i].substr(9), fileRequired = true;
    }
    if (file.empty() && std::getenv("VANTAGE_CONFIG")) file = std::getenv("VANTAGE_CONFIG"), fileRequired = true;
    if (file.empty()) file = defaultFile;
    std::error_code ec;
    if (std::filesystem::is_regular_file(file, ec)) {
        std::ifstream in(file);
        json doc;
        try {
            doc = json::parse(in, nullptr, true, /*ignore_comments=*/true);
        } catch (const std::exception& e) {
            throw Error(ErrorCode::InvalidInput, "config: '" + file + "' is not JSON: " + e.what());
        }
        if (!doc.is_object()) throw Error(ErrorCode::InvalidInput, "config: '" + file + "' is not a JSON object");
        size_t used = 0;
        forEachKey(c, [&](const std::string& key, auto& field) {
            auto dot = key.find('.');
            auto section = doc.find(key.substr(0, dot));
            if (section == doc.end() || !section->is_object()) return;
            auto value = section->find(key.substr(dot + 1));
            if (value == section->end()) return;
            assign(key, field, *value);
            ++used;
        });
        // Unknown keys are mistakes worth stopping for (a typo would silently keep a default).
        size_t given = 0;
        for (const auto& [section, body] : doc.items())
            if (body.is_object()) given += body.size();
            else if (section != "_comment") throw Error(ErrorCode::InvalidInput, "config: '" + section + "' is not a section");
        if (given != used) {
            for (const auto& [section, body] : doc.items())
                if (body.is_object())
                    for (const auto& [name, value] : body.items()) {
                        bool known = false;
                        const std::string full = section + "." + name;  // clang 14 cannot capture structured bindings
                        forEachKey(c, [&](const std::string& key, auto&) { known = known || key == full; });
                        if (!known && name != "_comment") throw Error(ErrorCode::InvalidInput, "config: unknown key '" + section + "." + name + "'");
                    }
        }
    } else if (fileRequired) {
        throw Error(ErrorCode::InvalidInput, "config: cannot read '" + file + "'");
    }
    forEachKey(c, [&](const std::string& key, auto& field) {
        if (const char* v = std::getenv(envName(key).c_str())) assignText(key, field, v);
    });
    for (size_t i = 0; i < args.size(); ++i) {
        std::string a = args[i];
        if (a.rfind("--", 0) != 0) throw Error(ErrorCode::InvalidInput, "unexpected argument '" + a + "'");
        std::string key = a.substr(2), value;
        bool inlineValue = false;
        if (auto eq = key.find('='); eq != std::string::npos) value = key.substr(eq + 1), key = key.substr(0, eq), inlineValue = true;
        if (key == "port") key = "server.port";
        if (key == "host") key = "server.host";
        if (key == "config") {
            if (!inlineValue) ++i;
            continue;
        }
        if (!inlineValue) {
            if (i + 1 >= args.size()) throw Error(ErrorCode::InvalidInput, "flag '--" + key + "' needs a value");
            value = args[++i];
        }
        bool known = false;
        forEachKey(c, [&](const std::string& k, auto& field) {
            if (k == key) assignText(k, field, value), known = true;
        });
        if (!known) throw Error(ErrorCode::InvalidInput, "unknown flag '--" + key + "'");
    }
    validate(c);
    return c;
}

std::string describeConfig(const Config& config) {
    Config c = config;
    json doc = json::object();
    forEachKey(c, [&](const std::string& key, auto& field) {
        auto dot = key.find('.');
        if (key == "auth.api_keys") doc[key.substr(0, dot)][key.substr(dot + 1)] = std::to_string(c.apiKeys.size()) + " key(s), redacted";
        else doc[key.substr(0, dot)][key.substr(dot + 1)] = field;
    });
    return doc.dump();
}

std::string logText(bool asJson, const std::string& message) { return asJson ? json(message).dump() : message; }

std::string defaultConfigJson() {
    Config c;
    json doc = json::object();
    forEachKey(c, [&](const std::string& key, auto& field) {
        auto dot = key.find('.');
        doc[key.substr(0, dot)][key.substr(dot + 1)] = field;
    });
    return doc.dump(2) + "\n";
}

}  // namespace vantage::server
