// A small load client for a running `vantage serve`: N requests of one model at concurrency C,
// then throughput, latency percentiles, answers by status and the server's resident memory
// before and after. load_http --port P [--pid PID] --file MODEL --type CONTENT_TYPE
//                             [--requests N] [--concurrency C] [--query 'size=256&views=2'] [--vary 1]
// --vary 1 makes every request distinct (min_elevation differs by 0.001°), so that neither the
// cache nor the sharing of identical jobs in flight answers it: the cost of the work itself.
#include <httplib.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace {

/// VmRSS and VmHWM of a process in MiB (0 when unreadable).
std::pair<double, double> residentMiB(int pid) {
    if (pid <= 0) return {0, 0};
    std::ifstream in("/proc/" + std::to_string(pid) + "/status");
    double rss = 0, hwm = 0;
    for (std::string line; std::getline(in, line);) {
        if (line.rfind("VmRSS:", 0) == 0) rss = std::atof(line.c_str() + 6) / 1024;
        if (line.rfind("VmHWM:", 0) == 0) hwm = std::atof(line.c_str() + 6) / 1024;
    }
    return {rss, hwm};
}

}  // namespace

int main(int argc, char** argv) {
    int port = 8080, pid = 0, requests = 100, concurrency = 8, vary = 0;
    std::string file, type = "model/gltf-binary", query = "size=256&views=2";
    for (int i = 1; i + 1 < argc; i += 2) {
        std::string a = argv[i], v = argv[i + 1];
        if (a == "--port") port = std::stoi(v);
        else if (a == "--pid") pid = std::stoi(v);
        else if (a == "--file") file = v;
        else if (a == "--type") type = v;
        else if (a == "--requests") requests = std::stoi(v);
        else if (a == "--concurrency") concurrency = std::stoi(v);
        else if (a == "--query") query = v;
        else if (a == "--vary") vary = std::stoi(v);
    }
    std::ifstream in(file, std::ios::binary);
    if (!in) {
        std::fprintf(stderr, "load_http: cannot read '%s'\n", file.c_str());
        return 1;
    }
    const std::string body((std::istreambuf_iterator<char>(in)), {});
    const auto before = residentMiB(pid);
    std::atomic<int> next{0};
    std::mutex mutex;
    std::vector<double> latencies;
    std::map<int, int> statuses;
    const auto start = std::chrono::steady_clock::now();
    std::vector<std::thread> clients;
    for (int c = 0; c < concurrency; ++c)
        clients.emplace_back([&] {
            httplib::Client client("127.0.0.1", port);
            client.set_read_timeout(600);
            client.set_write_timeout(600);
            client.set_keep_alive(true);
            for (int i; (i = next++) < requests;) {
                std::string q = query;
                if (vary) {
                    char buf[64];
                    std::snprintf(buf, sizeof buf, "&min_elevation=%.3f", -10.0 - 0.001 * i);
                    q += buf;
                }
                auto t0 = std::chrono::steady_clock::now();
                auto r = client.Post(("/v1/thumbnails?" + q).c_str(), body, type.c_str());
                double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
                std::lock_guard lock(mutex);
                latencies.push_back(ms);
                ++statuses[r ? r->status : -1];
            }
        });
    for (auto& t : clients) t.join();
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const auto after = residentMiB(pid);
    std::sort(latencies.begin(), latencies.end());
    auto pct = [&](double p) { return latencies.empty() ? 0 : latencies[std::min(latencies.size() - 1, size_t(p * double(latencies.size())))]; };
    std::printf("%s (%zu bytes) ?%s%s: %d requests at concurrency %d in %.1f s: %.2f req/s; latency ms p50 %.0f p95 %.0f p99 %.0f; ",
                file.substr(file.rfind('/') + 1).c_str(), body.size(), query.c_str(), vary ? " (each distinct)" : "", requests, concurrency, seconds,
                double(requests) / seconds, pct(0.5), pct(0.95), pct(0.99));
    std::printf("status");
    for (const auto& [s, n] : statuses) std::printf(" %d×%d", s, n);
    std::printf("; server RSS %.0f → %.0f MiB (peak %.0f)\n", before.first, after.first, after.second);
    return 0;
}
