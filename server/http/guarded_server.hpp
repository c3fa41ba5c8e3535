// cpp-httplib's server with the connection handling a hostile client needs, which 0.11 lacks
// (measured in issue 19): a deadline for a whole request head and for a body's progress (its
// read timeout applies per read), a body cut off past the upload limit however it is framed
// (chunked bodies ignored set_payload_max_length), a bound on what all uploads hold together, a
// bound on connections (in total and per client address), pipelined requests answered in order
// (its per-request SocketStream dropped what it had read ahead), and an answer for a client
// that has half-closed its side (SocketStream::is_writable took EOF for a dead peer).
//
// httplib still parses and routes: GuardedServer overrides its per-connection loop
// (process_and_close_socket) and hands process_request a stream of its own; connections each
// get a thread (ConnectionThreads), so that connections held open by slow clients never stand
// between /healthz and a thread.
#pragma once

#include <httplib.h>

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace vantage::server {

/// What a connection may take. Defaults are the embedded configuration's.
struct ConnectionLimits {
    double headTimeoutSeconds = 10;        // request line and headers, from when the server waits for them
    double bodyTimeoutSeconds = 10;        // the body's grace period ...
    double bodyMinBytesPerSecond = 65536;  // ... after which it must have kept this average rate
    double ioTimeoutSeconds = 30;          // any one read or write (server.read_timeout_s)
    double keepAliveSeconds = 5;           // an idle kept-alive connection is closed after this
    size_t keepAliveMaxRequests = 100;     // requests on one connection
    size_t maxHeadBytes = 64 << 10;        // request line and headers together (431 beyond)
    size_t maxBodyBytes = size_t(64) << 20;  // payload of one request (413 beyond)
    size_t maxInflightBodyBytes = size_t(256) << 20;  // bodies all requests hold while uploading (503 beyond)
    size_t maxConnections = 256;           // open connections (503 beyond)
    size_t maxConnectionsPerClient = 32;   // per client address (503 beyond) ...
    std::vector<std::string> unlimitedPaths;  // ... except for these paths (health, readiness, metrics)
    /// Peers whose X-Forwarded-For names the client (nginx in front): addresses, or IPv4
    /// networks as a.b.c.d/bits.
    std::vector<std::string> trustedProxies;
};

/// `address` is one of `proxies` (exact, or inside an IPv4 a.b.c.d/bits entry).
bool trustedProxy(const std::vector<std::string>& proxies, const std::string& address);

/// The upload bytes all connections hold at once; reserve() fails past the bound.
class InflightBudget {
  public:
    explicit InflightBudget(size_t maxBytes) : max_(maxBytes) {}
    bool reserve(size_t bytes);
    void release(size_t bytes);
    size_t held() const { return held_; }

  private:
    const size_t max_;
    std::atomic<size_t> held_{0};
};

/// What the server answered by itself, before or instead of a route: for the log and metrics.
struct Refusal {
    int status = 0;
    std::string code, message, client;
};

/// One thread per accepted connection, up to a bound; past it a connection is handled on the
/// accepting thread, where GuardedServer refuses it at once.
class ConnectionThreads : public httplib::TaskQueue {
  public:
    explicit ConnectionThreads(size_t maxThreads) : max_(maxThreads) {}
    void enqueue(std::function<void()> fn) override;
    /// Waits for every connection thread to end.
    void shutdown() override;

  private:
    const size_t max_;
    std::mutex mutex_;
    std::condition_variable done_;
    size_t live_ = 0;
};

class GuardedServer : public httplib::Server {
  public:
    using RefusalFn = std::function<void(const Refusal&)>;
    GuardedServer(ConnectionLimits, std::shared_ptr<InflightBudget>, RefusalFn onRefusal);
    ~GuardedServer() override;

    /// The address a request comes from: the peer, or for a trusted proxy the last address of
    /// X-Forwarded-For that is not itself a trusted proxy.
    std::string clientAddress(const httplib::Request&) const;
    /// The client of this request closed its connection (or reset it); pipelined bytes do not count.
    bool clientGone(const httplib::Request&) const;
    /// The connection closes after this request's answer (the answer says Connection: close).
    void closeAfterResponse(const httplib::Request&);
    /// The connection's stream has answered by itself (a limit or a deadline): the route must not.
    bool refused(const httplib::Request&) const;
    size_t openConnections() const { return open_; }
    /// Serves one connected socket on the calling thread, as an accepted one is, and closes it.
    void serveSocket(int sock) { process_and_close_socket(sock); }

    struct Connection;

  private:
    bool process_and_close_socket(socket_t sock) override;
    void serveConnection(Connection&);
    bool admit(Connection&);
    void checkFraming(Connection&, httplib::Request&);
    void checkClient(Connection&, const httplib::Request&, bool proxy);
    Connection* find(const httplib::Request&) const;

    const ConnectionLimits limits_;
    std::shared_ptr<InflightBudget> budget_;
    RefusalFn onRefusal_;
    std::atomic<size_t> open_{0};
    mutable std::mutex mutex_;
    std::map<std::pair<std::string, int>, Connection*> connections_;  // by peer address and port
    std::map<std::string, size_t> perClient_;
};

}  // namespace vantage::server
