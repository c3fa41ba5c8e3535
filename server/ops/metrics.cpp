#include "metrics.hpp"

#include <cstdio>

#ifndef VANTAGE_VERSION
#define VANTAGE_VERSION "dev"
#endif

namespace vantage::server {

Histogram::Histogram()
    : bounds_{0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10, 30, 60, 120}, counts_(bounds_.size() + 1, 0) {}

void Histogram::observe(double s) {
    size_t i = 0;
    while (i < bounds_.size() && s > bounds_[i]) ++i;
    ++counts_[i];
    sum_ += s;
    ++count_;
}

std::string Histogram::text(const std::string& name, const std::string& labels) const {
    std::string out;
    char buf[256];
    uint64_t cumulative = 0;
    const std::string sep = labels.empty() ? "" : ",";
    for (size_t i = 0; i <= bounds_.size(); ++i) {
        cumulative += counts_[i];
        if (i < bounds_.size()) std::snprintf(buf, sizeof buf, "%s_bucket{%s%sle=\"%g\"} %llu\n", name.c_str(), labels.c_str(), sep.c_str(), bounds_[i], (unsigned long long)cumulative);
        else std::snprintf(buf, sizeof buf, "%s_bucket{%s%sle=\"+Inf\"} %llu\n", name.c_str(), labels.c_str(), sep.c_str(), (unsigned long long)cumulative);
        out += buf;
    }
    std::snprintf(buf, sizeof buf, "%s_sum{%s} %.6f\n%s_count{%s} %llu\n", name.c_str(), labels.c_str(), sum_, name.c_str(), labels.c_str(),
                  (unsigned long long)count_);
    return out + buf;
}

void Metrics::request(const std::string& route, int status, double seconds) {
    std::lock_guard lock(mutex_);
    ++requests_[{route, status}];
    requestSeconds_[route].observe(seconds);
}

void Metrics::stage(const std::string& stage, double seconds) {
    std::lock_guard lock(mutex_);
    stageSeconds_[stage].observe(seconds);
}

void Metrics::cache(bool hit) {
    std::lock_guard lock(mutex_);
    ++(hit ? cacheHits_ : cacheMisses_);
}

void Metrics::rays(uint64_t n) {
    std::lock_guard lock(mutex_);
    rays_ += n;
}

void Metrics::job(const std::string& finalState) {
    std::lock_guard lock(mutex_);
    ++jobsFinished_[finalState];
}

std::string Metrics::text(const Gauges& g) const {
    std::lock_guard lock(mutex_);
    std::string out;
    char buf[512];
    auto line = [&](const char* fmt, auto... args) {
        std::snprintf(buf, sizeof buf, fmt, args...);
        out += buf;
    };
    out += "# HELP vantage_build_info Build of this server.\n# TYPE vantage_build_info gauge\n";
    line("vantage_build_info{version=\"%s\"} 1\n", VANTAGE_VERSION);
    out += "# HELP vantage_http_requests_total HTTP requests by route and status.\n# TYPE vantage_http_requests_total counter\n";
    for (const auto& [key, n] : requests_) line("vantage_http_requests_total{route=\"%s\",status=\"%d\"} %llu\n", key.first.c_str(), key.second, (unsigned long long)n);
    out += "# HELP vantage_http_request_duration_seconds Request duration by route.\n# TYPE vantage_http_request_duration_seconds histogram\n";
    for (const auto& [route, h] : requestSeconds_) out += h.text("vantage_http_request_duration_seconds", "route=\"" + route + "\"");
    out += "# HELP vantage_stage_duration_seconds Pipeline stage duration.\n# TYPE vantage_stage_duration_seconds histogram\n";
    for (const auto& [stage, h] : stageSeconds_) out += h.text("vantage_stage_duration_seconds", "stage=\"" + stage + "\"");
    out += "# HELP vantage_queue_depth Jobs waiting for a worker.\n# TYPE vantage_queue_depth gauge\n";
    line("vantage_queue_depth %zu\n", g.queueDepth);
    out += "# HELP vantage_jobs_running Jobs being worked on.\n# TYPE vantage_jobs_running gauge\n";
    line("vantage_jobs_running %zu\n", g.running);
    out += "# HELP vantage_jobs Jobs known to this replica by state.\n# TYPE vantage_jobs gauge\n";
    for (const auto& [state, n] : g.jobsByState) line("vantage_jobs{state=\"%s\"} %zu\n", state.c_str(), n);
    out += "# HELP vantage_jobs_finished_total Jobs finished by final state.\n# TYPE vantage_jobs_finished_total counter\n";
    for (const auto& [state, n] : jobsFinished_) line("vantage_jobs_finished_total{state=\"%s\"} %llu\n", state.c_str(), (unsigned long long)n);
    out += "# HELP vantage_cache_requests_total Result cache lookups.\n# TYPE vantage_cache_requests_total counter\n";
    line("vantage_cache_requests_total{result=\"hit\"} %llu\nvantage_cache_requests_total{result=\"miss\"} %llu\n",
         (unsigned long long)cacheHits_, (unsigned long long)cacheMisses_);
    out += "# HELP vantage_cache_bytes Bytes held by the result cache.\n# TYPE vantage_cache_bytes gauge\n";
    line("vantage_cache_bytes %zu\nvantage_cache_entries %zu\n", g.cacheBytes, g.cacheEntries);
    out += "# HELP vantage_texture_cache_requests_total Decoded-texture cache lookups.\n# TYPE vantage_texture_cache_requests_total counter\n";
    line("vantage_texture_cache_requests_total{result=\"hit\"} %llu\nvantage_texture_cache_requests_total{result=\"miss\"} %llu\n",
         (unsigned long long)g.textureCacheHits, (unsigned long long)g.textureCacheMisses);
    out += "# HELP vantage_texture_cache_bytes Bytes of decoded textures held between requests.\n# TYPE vantage_texture_cache_bytes gauge\n";
    line("vantage_texture_cache_bytes %zu\nvantage_texture_cache_entries %zu\n", g.textureCacheBytes, g.textureCacheEntries);
    out += "# HELP vantage_rays_traced_total Rays traced by the renderer.\n# TYPE vantage_rays_traced_total counter\n";
    line("vantage_rays_traced_total %llu\n", (unsigned long long)rays_);
    if (g.clusterQueueDepth > -2) {
        out += "# HELP vantage_cluster_queue_depth Jobs waiting or running across the cluster (-1: Redis unreachable).\n# TYPE vantage_cluster_queue_depth gauge\n";
        line("vantage_cluster_queue_depth %.0f\n", g.clusterQueueDepth);
        out += "# HELP vantage_cluster_oldest_job_age_seconds Age of the oldest unfinished job.\n# TYPE vantage_cluster_oldest_job_age_seconds gauge\n";
        line("vantage_cluster_oldest_job_age_seconds %.3f\n", g.clusterOldestAgeSeconds);
    }
    out += "# HELP vantage_ready Whether this replica accepts work.\n# TYPE vantage_ready gauge\n";
    line("vantage_ready %d\n", g.ready ? 1 : 0);
    return out;
}

}  // namespace vantage::server
