// The connection loop, its stream and the admission of connections (see the header for why).
#include "guarded_server.hpp"

#include "vantage/api/error_response.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <thread>

namespace vantage::server {
namespace {

using Clock = std::chrono::steady_clock;

Clock::duration seconds(double s) { return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s)); }

/// poll() on one socket for `events`, at most `timeout`; the revents, 0 on timeout.
short pollSocket(int sock, short events, Clock::duration timeout) {
    pollfd p{sock, events, 0};
    const int ms = int(std::clamp<int64_t>(std::chrono::duration_cast<std::chrono::milliseconds>(timeout).count(), 0, 1 << 30));
    int n;
    do n = ::poll(&p, 1, ms);
    while (n < 0 && errno == EINTR);
    return n > 0 ? p.revents : 0;
}

const char* reasonPhrase(int status) {
    switch (status) {
        case 400: return "Bad Request";
        case 408: return "Request Timeout";
        case 413: return "Payload Too Large";
        case 431: return "Request Header Fields Too Large";
        case 503: return "Service Unavailable";
        default: return "Error";
    }
}

std::pair<std::string, int> peerOf(int sock) {
    sockaddr_storage a{};
    socklen_t n = sizeof a;
    if (getpeername(sock, reinterpret_cast<sockaddr*>(&a), &n) != 0) return {"", 0};
    char host[INET6_ADDRSTRLEN] = "";
    int port = 0;
    if (a.ss_family == AF_INET) {
        auto* v4 = reinterpret_cast<sockaddr_in*>(&a);
        inet_ntop(AF_INET, &v4->sin_addr, host, sizeof host), port = ntohs(v4->sin_port);
    } else if (a.ss_family == AF_INET6) {
        auto* v6 = reinterpret_cast<sockaddr_in6*>(&a);
        inet_ntop(AF_INET6, &v6->sin6_addr, host, sizeof host), port = ntohs(v6->sin6_port);
    }
    return {host, port};
}

std::string trim(std::string s) {
    const auto first = s.find_first_not_of(" \t"), last = s.find_last_not_of(" \t");
    return first == std::string::npos ? "" : s.substr(first, last - first + 1);
}

/// A Content-Length value: 1 to 19 decimal digits, nothing else (RFC 9110 §8.6).
bool validLength(const std::string& v) {
    return !v.empty() && v.size() <= 19 && std::all_of(v.begin(), v.end(), [](char c) { return c >= '0' && c <= '9'; });
}

}  // namespace

bool trustedProxy(const std::vector<std::string>& proxies, const std::string& address) {
    in_addr a{};
    const bool v4 = inet_pton(AF_INET, address.c_str(), &a) == 1;
    for (const auto& p : proxies) {
        if (p == address) return true;
        const size_t slash = p.find('/');
        if (!v4 || slash == std::string::npos) continue;
        in_addr net{};
        const int bits = std::atoi(p.c_str() + slash + 1);
        if (bits < 0 || bits > 32 || inet_pton(AF_INET, p.substr(0, slash).c_str(), &net) != 1) continue;
        const uint32_t mask = bits == 0 ? 0 : ~uint32_t(0) << (32 - bits);
        if ((ntohl(a.s_addr) & mask) == (ntohl(net.s_addr) & mask)) return true;
    }
    return false;
}

bool InflightBudget::reserve(size_t bytes) {
    size_t now = held_.load();
    do
        if (now + bytes > max_) return false;
    while (!held_.compare_exchange_weak(now, now + bytes));
    return true;
}

void InflightBudget::release(size_t bytes) { held_ -= bytes; }

void ConnectionThreads::enqueue(std::function<void()> fn) {
    {
        std::lock_guard lock(mutex_);
        if (live_ >= max_) {
            fn();  // the connection is refused at once (GuardedServer counts it over its bound)
            return;
        }
        ++live_;
    }
    std::thread([this, fn = std::move(fn)] {
        fn();
        std::lock_guard lock(mutex_);
        if (--live_ == 0) done_.notify_all();
    }).detach();
}

void ConnectionThreads::shutdown() {
    std::unique_lock lock(mutex_);
    done_.wait(lock, [&] { return live_ == 0; });
}

/// The bytes of one connection: a read-ahead buffer that lives as long as the connection (so a
/// pipelined request is kept), the deadlines of the request's head and body, and the body's
/// share of the upload budget. What it refuses it answers itself, then reads and writes nothing.
class ConnectionStream : public httplib::Stream {
  public:
    enum class Phase { Idle, Head, Body };
    using RefuseFn = std::function<void(int status, const std::string& code, const std::string& message, int retryAfter)>;

    ConnectionStream(int sock, std::string peerIp, int peerPort, const ConnectionLimits& limits, InflightBudget& budget,
                     std::function<bool()> stopping)
        : sock_(sock), peerIp_(std::move(peerIp)), peerPort_(peerPort), limits_(limits), budget_(budget), stopping_(std::move(stopping)) {
        buffer_.resize(64 << 10);
    }
    ~ConnectionStream() override { endRequest(); }

    /// Waits for the next request's first byte (keep-alive); false when none comes.
    bool awaitRequest() {
        endRequest();
        const auto start = Clock::now();
        headDeadline_ = start + seconds(limits_.headTimeoutSeconds);
        const auto idleUntil = start + seconds(std::min(limits_.keepAliveSeconds, limits_.headTimeoutSeconds));
        if (begin_ == end_ && fill(idleUntil, false) <= 0) return false;
        phase_ = Phase::Head;
        headBytes_ = 0;
        return true;
    }
    /// The head has been parsed: what follows is the body.
    void beginBody() {
        phase_ = Phase::Body;
        bodyStart_ = Clock::now();
        bodyBytes_ = 0;
    }
    /// The request is answered: its share of the upload budget is given back.
    void endRequest() {
        budget_.release(reserved_);
        reserved_ = 0;
        phase_ = Phase::Idle;
    }

    void refuse(int status, const std::string& code, const std::string& message, int retryAfter = 0) {
        if (refused_) return;
        refused_ = true;
        const std::string body = api::errorJson(code, message);
        std::string head = "HTTP/1.1 " + std::to_string(status) + " " + reasonPhrase(status) +
                           "\r\nContent-Type: application/json\r\nContent-Length: " + std::to_string(body.size()) + "\r\nConnection: close\r\n";
        if (retryAfter > 0) head += "Retry-After: " + std::to_string(retryAfter) + "\r\n";
        sendAll(head + "\r\n" + body);
        if (onRefuse_) onRefuse_(status, code, message, retryAfter);
    }
    void onRefuse(RefuseFn f) { onRefuse_ = std::move(f); }
    bool refused() const { return refused_; }

    /// Reads and drops what the client still sends, for a short while, so that closing does not
    /// reset the connection before the client has read the answer.
    void linger() {
        ::shutdown(sock_, SHUT_WR);
        const auto until = Clock::now() + std::chrono::seconds(1);
        size_t dropped = 0;
        char sink[16 << 10];
        while (dropped < (size_t(1) << 20) && !stopping_()) {
            const auto left = until - Clock::now();
            if (left <= Clock::duration::zero() || !(pollSocket(sock_, POLLIN, left) & (POLLIN | POLLHUP | POLLERR))) break;
            const ssize_t n = ::recv(sock_, sink, sizeof sink, 0);
            if (n <= 0) break;
            dropped += size_t(n);
        }
    }

    bool is_readable() const override { return begin_ < end_ || (pollSocket(sock_, POLLIN, {}) & POLLIN); }
    bool is_writable() const override {
        // Not SocketStream's peek for EOF: a client that has only shut down its sending side
        // still reads the answer.
        return !refused_ && (pollSocket(sock_, POLLOUT, seconds(limits_.ioTimeoutSeconds)) & POLLOUT);
    }

    ssize_t read(char* ptr, size_t size) override {
        if (refused_) return -1;
        if (begin_ == end_) {
            const ssize_t n = fill(phaseDeadline(), true);
            if (n <= 0) return n;
        }
        const size_t n = std::min(size, end_ - begin_);
        if (!account(n)) return -1;
        std::memcpy(ptr, buffer_.data() + begin_, n);
        begin_ += n;
        return ssize_t(n);
    }

    ssize_t write(const char* ptr, size_t size) override {
        if (refused_) return -1;
        return sendSome(ptr, size);
    }

    void get_remote_ip_and_port(std::string& ip, int& port) const override { ip = peerIp_, port = peerPort_; }
    void get_local_ip_and_port(std::string& ip, int& port) const override {
        sockaddr_storage a{};
        socklen_t n = sizeof a;
        ip.clear(), port = 0;
        if (getsockname(sock_, reinterpret_cast<sockaddr*>(&a), &n) != 0) return;
        char host[INET6_ADDRSTRLEN] = "";
        if (a.ss_family == AF_INET) {
            auto* v4 = reinterpret_cast<sockaddr_in*>(&a);
            inet_ntop(AF_INET, &v4->sin_addr, host, sizeof host), port = ntohs(v4->sin_port);
        } else if (a.ss_family == AF_INET6) {
            auto* v6 = reinterpret_cast<sockaddr_in6*>(&a);
            inet_ntop(AF_INET6, &v6->sin6_addr, host, sizeof host), port = ntohs(v6->sin6_port);
        }
        ip = host;
    }
    socket_t socket() const override { return sock_; }

  private:
    static constexpr size_t kBudgetStep = 256 << 10;

    Clock::time_point phaseDeadline() const {
        if (phase_ == Phase::Head) return headDeadline_;
        if (phase_ == Phase::Body)
            return bodyStart_ + seconds(limits_.bodyTimeoutSeconds + double(bodyBytes_) / std::max(1.0, limits_.bodyMinBytesPerSecond));
        return Clock::now() + seconds(limits_.ioTimeoutSeconds);
    }

    /// Counts bytes handed to the parser against the head and body limits and the budget.
    bool account(size_t n) {
        if (phase_ == Phase::Head) {
            headBytes_ += n;
            if (headBytes_ > limits_.maxHeadBytes) {
                refuse(431, "too_large", "the request head exceeds " + std::to_string(limits_.maxHeadBytes) + " bytes");
                return false;
            }
        } else if (phase_ == Phase::Body) {
            bodyBytes_ += n;
            // The bytes on the wire: the payload and, for a chunked body, its chunk lines.
            if (bodyBytes_ > limits_.maxBodyBytes + limits_.maxBodyBytes / 64 + (64 << 10)) {
                refuse(413, "too_large", "the upload exceeds limits.max_upload_bytes (" + std::to_string(limits_.maxBodyBytes) + ")");
                return false;
            }
            while (reserved_ < bodyBytes_) {
                if (!budget_.reserve(kBudgetStep)) {
                    refuse(503, "unavailable", "uploads in progress hold limits.max_inflight_body_bytes; retry later", 2);
                    return false;
                }
                reserved_ += kBudgetStep;
            }
        }
        return true;
    }

    /// Reads what the socket has into the buffer by `deadline` (and the per-read timeout):
    /// bytes read, 0 at the end of the stream, -1 on error or timeout (answered 408 in a request).
    ssize_t fill(Clock::time_point deadline, bool inRequest) {
        begin_ = end_ = 0;
        const auto readLimit = Clock::now() + seconds(limits_.ioTimeoutSeconds);
        for (;;) {
            if (stopping_()) return -1;
            const auto now = Clock::now();
            if (now >= deadline || now >= readLimit) {
                if (inRequest) {
                    const bool head = phase_ == Phase::Head;
                    refuse(408, "timeout",
                           head ? "the request head did not arrive within server.head_timeout_s"
                                : "the request body arrived slower than server.body_min_bytes_per_s allows");
                }
                return -1;
            }
            const auto slice = std::min<Clock::duration>({deadline - now, readLimit - now, std::chrono::milliseconds(250)});
            const short ev = pollSocket(sock_, POLLIN, slice);
            if (!ev) continue;
            const ssize_t n = ::recv(sock_, buffer_.data(), buffer_.size(), 0);
            if (n < 0 && (errno == EINTR || errno == EAGAIN)) continue;
            if (n <= 0) return n < 0 ? -1 : 0;
            end_ = size_t(n);
            return n;
        }
    }

    ssize_t sendSome(const char* ptr, size_t size) {
        if (!(pollSocket(sock_, POLLOUT, seconds(limits_.ioTimeoutSeconds)) & POLLOUT)) return -1;
        ssize_t n;
        do n = ::send(sock_, ptr, size, MSG_NOSIGNAL);
        while (n < 0 && errno == EINTR);
        return n;
    }
    void sendAll(const std::string& s) {
        for (size_t off = 0; off < s.size();) {
            const ssize_t n = sendSome(s.data() + off, s.size() - off);
            if (n <= 0) return;
            off += size_t(n);
        }
    }

    const int sock_;
    const std::string peerIp_;
    const int peerPort_;
    const ConnectionLimits& limits_;
    InflightBudget& budget_;
    std::function<bool()> stopping_;
    RefuseFn onRefuse_;
    std::vector<char> buffer_;
    size_t begin_ = 0, end_ = 0;
    Phase phase_ = Phase::Idle;
    Clock::time_point headDeadline_, bodyStart_;
    size_t headBytes_ = 0, bodyBytes_ = 0, reserved_ = 0;
    bool refused_ = false;
};

struct GuardedServer::Connection {
    Connection(int s, std::pair<std::string, int> peer, const ConnectionLimits& limits, InflightBudget& budget, std::function<bool()> stopping)
        : sock(s), peerIp(peer.first), peerPort(peer.second), stream(s, peer.first, peer.second, limits, budget, std::move(stopping)) {}
    const int sock;
    const std::string peerIp;
    const int peerPort;
    std::string countedClient;    // the per-client count this connection holds ("" for a trusted proxy)
    std::string requestClient;    // a proxied request's client, counted while it lasts
    std::atomic<bool> closeAfter{false};
    ConnectionStream stream;
};

GuardedServer::GuardedServer(ConnectionLimits limits, std::shared_ptr<InflightBudget> budget, RefusalFn onRefusal)
    : limits_(std::move(limits)), budget_(std::move(budget)), onRefusal_(std::move(onRefusal)) {
    const size_t threads = limits_.maxConnections + 16;
    new_task_queue = [threads] { return new ConnectionThreads(threads); };
}

GuardedServer::~GuardedServer() = default;

bool GuardedServer::process_and_close_socket(socket_t sock) {
    ++open_;
    // The kernel's receive buffer grows by autotuning to megabytes on a fast link: bytes a
    // client has pushed that no limit has seen yet. A fixed 256 KiB keeps what one connection
    // can hold ahead of the limits small (and turns autotuning off for it).
    const int receiveBuffer = 256 << 10;
    ::setsockopt(sock, SOL_SOCKET, SO_RCVBUF, &receiveBuffer, sizeof receiveBuffer);
    Connection c(sock, peerOf(sock), limits_, *budget_, [this] { return svr_sock_ == INVALID_SOCKET; });
    c.stream.onRefuse([this, &c](int status, const std::string& code, const std::string& message, int) {
        if (onRefusal_) onRefusal_({status, code, message, c.requestClient.empty() ? c.peerIp : c.requestClient});
    });
    {
        std::lock_guard lock(mutex_);
        connections_[{c.peerIp, c.peerPort}] = &c;
    }
    const bool admitted = admit(c);
    if (admitted) serveConnection(c);
    // Lets the client read the answer before the close; not on the accepting thread, which
    // handles a connection itself only far past server.max_connections.
    if (admitted || open_ <= limits_.maxConnections + 8) c.stream.linger();
    {
        std::lock_guard lock(mutex_);
        connections_.erase({c.peerIp, c.peerPort});
        if (!c.countedClient.empty() && --perClient_[c.countedClient] == 0) perClient_.erase(c.countedClient);
    }
    ::shutdown(sock, SHUT_RDWR);
    ::close(sock);
    --open_;
    return true;
}

/// Counts the connection (per client address unless it comes from a trusted proxy); refuses it
/// (503) past server.max_connections. The per-client bound is applied once the head names the
/// path, so that health, readiness and metrics stay answerable.
bool GuardedServer::admit(Connection& c) {
    {
        std::lock_guard lock(mutex_);
        if (!trustedProxy(limits_.trustedProxies, c.peerIp)) ++perClient_[c.countedClient = c.peerIp];
    }
    if (open_ <= limits_.maxConnections) return true;
    c.stream.refuse(503, "unavailable", "open connections are at server.max_connections; retry later", 1);
    return false;
}

/// A request whose client holds more than server.max_connections_per_client connections (or,
/// behind a trusted proxy, requests in progress) is refused, unless its path is exempt.
void GuardedServer::checkClient(Connection& c, const httplib::Request& req, bool proxy) {
    std::lock_guard lock(mutex_);
    size_t held = 0;
    if (proxy) {
        c.requestClient = clientAddress(req);
        held = ++perClient_[c.requestClient];
    } else {
        held = perClient_[c.peerIp];
    }
    const auto& exempt = limits_.unlimitedPaths;
    if (held <= limits_.maxConnectionsPerClient || std::find(exempt.begin(), exempt.end(), req.path) != exempt.end()) return;
    c.stream.refuse(503, "unavailable",
                    std::string("this client's ") + (proxy ? "requests" : "connections") + " are at server.max_connections_per_client; retry later", 1);
}

void GuardedServer::serveConnection(Connection& c) {
    const bool proxy = trustedProxy(limits_.trustedProxies, c.peerIp);
    for (size_t n = 0; n < limits_.keepAliveMaxRequests && svr_sock_ != INVALID_SOCKET; ++n) {
        if (!c.stream.awaitRequest()) return;
        bool closed = false, ok = false;
        const bool last = n + 1 == limits_.keepAliveMaxRequests;
        try {
            ok = process_request(c.stream, last, closed, [&](httplib::Request& req) {
                c.stream.beginBody();
                checkFraming(c, req);
                if (!c.stream.refused()) checkClient(c, req, proxy);
            });
        } catch (...) {
            // Thrown outside the routes (the error handler, the logger): the connection ends, the
            // service does not.
            ok = false;
        }
        if (!c.requestClient.empty()) {
            std::lock_guard lock(mutex_);
            if (--perClient_[c.requestClient] == 0) perClient_.erase(c.requestClient);
            c.requestClient.clear();
        }
        c.stream.endRequest();
        if (!ok || closed || c.stream.refused() || c.closeAfter) return;
    }
}

/// RFC 9112 §6.3: a message whose length is ambiguous is refused and the connection closed,
/// since a proxy may have framed it differently (request smuggling).
void GuardedServer::checkFraming(Connection& c, httplib::Request& req) {
    std::vector<std::string> lengths, encodings;
    for (auto [it, end] = req.headers.equal_range("Content-Length"); it != end; ++it) lengths.push_back(trim(it->second));
    for (auto [it, end] = req.headers.equal_range("Transfer-Encoding"); it != end; ++it) encodings.push_back(trim(it->second));
    auto refuse = [&](const std::string& message) { c.stream.refuse(400, "invalid_input", message); };
    if (!encodings.empty() && !lengths.empty()) return refuse("a request with both Content-Length and Transfer-Encoding");
    if (encodings.size() > 1 || (encodings.size() == 1 && strcasecmp(encodings[0].c_str(), "chunked") != 0))
        return refuse("Transfer-Encoding other than one 'chunked'");
    for (const auto& v : lengths) {
        if (!validLength(v)) return refuse("Content-Length is not a decimal byte count");
        if (v != lengths[0]) return refuse("two different Content-Length headers");
    }
    if (!lengths.empty() && std::stoull(lengths[0]) > limits_.maxBodyBytes) {
        return c.stream.refuse(413, "too_large",
                               "the upload of " + lengths[0] + " bytes exceeds limits.max_upload_bytes (" + std::to_string(limits_.maxBodyBytes) + ")");
    }
    // A request with neither header has no body (RFC 9112 §6.3), rather than one read to EOF.
    if (lengths.empty() && encodings.empty()) req.set_header("Content-Length", "0");
}

GuardedServer::Connection* GuardedServer::find(const httplib::Request& req) const {
    std::lock_guard lock(mutex_);
    auto it = connections_.find({req.remote_addr, req.remote_port});
    return it == connections_.end() ? nullptr : it->second;
}

std::string GuardedServer::clientAddress(const httplib::Request& req) const {
    const auto& proxies = limits_.trustedProxies;
    if (!trustedProxy(proxies, req.remote_addr)) return req.remote_addr;
    std::vector<std::string> hops;
    for (auto [it, end] = req.headers.equal_range("X-Forwarded-For"); it != end; ++it) {
        size_t start = 0;
        const std::string& v = it->second;
        while (start <= v.size()) {
            const size_t comma = std::min(v.find(',', start), v.size());
            if (auto hop = trim(v.substr(start, comma - start)); !hop.empty()) hops.push_back(hop.substr(0, 64));
            start = comma + 1;
        }
    }
    for (auto it = hops.rbegin(); it != hops.rend(); ++it)
        if (!trustedProxy(proxies, *it)) return *it;
    return req.remote_addr;
}

bool GuardedServer::clientGone(const httplib::Request& req) const {
    std::lock_guard lock(mutex_);
    auto it = connections_.find({req.remote_addr, req.remote_port});
    if (it == connections_.end()) return false;
    return pollSocket(it->second->sock, POLLRDHUP, {}) & (POLLRDHUP | POLLHUP | POLLERR);
}

void GuardedServer::closeAfterResponse(const httplib::Request& req) {
    if (auto* c = find(req)) c->closeAfter = true;
}

bool GuardedServer::refused(const httplib::Request& req) const {
    auto* c = find(req);
    return c && c->stream.refused();
}

}  // namespace vantage::server
