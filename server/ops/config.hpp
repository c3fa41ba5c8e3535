// The service's configuration: embedded defaults → config/vantage.json (or --config FILE) →
// VANTAGE_* environment variables → command-line flags, the later winning. A key `a.b_c` is
// overridden by VANTAGE_A_B_C and by --a.b_c VALUE (or --a.b_c=VALUE); --port and --host name
// server.port and server.host.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace vantage::server {

struct Config {
    // server
    std::string host = "0.0.0.0";
    int port = 8080;
    int metricsPort = 0;  // 0: health and metrics on the main port
    int readTimeoutSeconds = 30;         // any one socket read or write
    double headTimeoutSeconds = 10;      // a request's line and headers, all of them
    double bodyTimeoutSeconds = 10;      // a body's grace period, after which ...
    double bodyMinBytesPerSecond = 65536;  // ... it must have kept this average rate
    size_t maxConnections = 256;         // open connections, each with its thread; 503 beyond
    size_t maxConnectionsPerClient = 32; // per client address; 503 beyond
    std::vector<std::string> trustedProxies;  // peers whose X-Forwarded-For names the client
    // One built-in model through the whole pipeline before listening: thread pools, Embree,
    // the PNG encoder and the allocator are set up then, not during the first request (it ran
    // 0.1–0.3 s slower than the ones after it). The OpenImageIO module is not: it is loaded by
    // the first request that needs it (WebP or EXR output, a texture neither PNG nor JPEG).
    bool warmUp = true;
    bool ui = true;  // the web page at GET / (no key needed; it asks for one when the API does)
    // limits
    size_t maxUploadBytes = size_t(64) << 20;
    size_t maxInflightBodyBytes = size_t(256) << 20;  // bodies all requests hold while uploading; 503 beyond
    size_t maxTriangles = 5'000'000;
    size_t maxVertices = 5'000'000;
    uint64_t maxImagePixels = uint64_t(8192) * 8192;
    uint64_t maxInflatedBytes = uint64_t(256) << 20;  // what a 3MF's zip entries inflate to, together
    int maxSize = 2048;
    int maxSamplesPerPixel = 1024;
    int maxViews = 8;
    // queue
    size_t maxQueued = 16;
    int workers = 1;
    double timeLimitSeconds = 120;
    size_t keepFinishedJobs = 200;
    std::string queueBackend = "memory";
    std::string redisUrl = "redis://127.0.0.1:6379";
    double redisVisibilitySeconds = 30;  // a claim not refreshed for this long is taken over
    double redisTtlSeconds = 3600;       // job state and results in Redis
    // cache
    size_t cacheMaxBytes = size_t(256) << 20;
    size_t cacheTextureBytes = size_t(128) << 20;  // decoded textures between requests; 0: none
    // auth
    std::vector<std::string> apiKeys;
    // defaults of a request
    int defaultSize = 256;
    int defaultViews = 4;
    int defaultSamplesPerPixel = 10;
    std::string defaultFormat = "png";
    float defaultMinElevationDeg = -10;
    // algorithms
    size_t roiMaxVertices = 4000;
    int renderPathLength = 8;
    std::string environmentMap;  // an equirectangular HDR/EXR lighting the models; "": the studio
    bool shadowCatcher = false;  // a soft ground shadow under every model
    // logging and shutdown
    std::string logLevel = "info";
    bool logJson = false;
    double shutdownGraceSeconds = 20;
};

/// Builds the configuration from the layers above; `args` are the command-line words after
/// `serve`. Throws engine::Error(InvalidInput) naming a bad key or value.
Config loadConfig(const std::vector<std::string>& args, const std::string& defaultFile = "config/vantage.json");

/// The effective configuration as JSON, API keys redacted.
std::string describeConfig(const Config&);

/// A log message as the configured format wants it: as is, or as a JSON string for JSON lines.
std::string logText(bool json, const std::string& message);

/// Every key with its default, as a JSON document (the content of config/vantage.json).
std::string defaultConfigJson();

}  // namespace vantage::server
