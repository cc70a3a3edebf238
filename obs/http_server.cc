#include "obs/http_server.h"

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <openssl/err.h>
#include <openssl/ssl.h>
#include <openssl/x509.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <climits>
#include <cstring>
#include <deque>
#include <exception>
#include <thread>
#include <utility>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/container/flat_hash_map.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/synchronization/mutex.h"
#include "base/logging.h"
#include "obs/http_wire.h"
#include "obs/prometheus.h"
#include "obs/tls_server_context.h"

namespace rmarl::obs {
namespace {

using Clock = std::chrono::steady_clock;

// After its response the server reads (and drops) what a client still sends, for up to this
// long, before it closes: closing with unread bytes would reset the connection and could
// destroy the response in flight (the "lingering close" of RFC 9112 9.6).
constexpr std::chrono::milliseconds kLingerTime(1000);
// Closed slow connections are the attacker's to make: one summary line at most this often.
constexpr std::chrono::seconds kSlowLogInterval(60);
// The pause when accept fails for want of descriptors and no connection can make room.
constexpr std::chrono::milliseconds kAcceptBackoff(100);
// New connections taken per wakeup, so that a flood of them cannot starve the open ones.
constexpr int kMaxAcceptsPerWake = 64;

enum class Phase {
  kHandshake,  // TLS handshake.
  kReadHead,
  kInWorker,  // A worker has the complete request: no I/O, no deadline, never evicted.
  kWrite,
  kLinger,  // Response sent: waiting for the client to close.
};

struct Conn {
  int fd = -1;
  SSL* ssl = nullptr;  // Under TLS.
  std::string peer;    // The client's address, the key of the per-peer cap.
  std::string peer_cn;
  Phase phase = Phase::kReadHead;
  short events = POLLIN;  // What the next step waits for.
  Clock::time_point deadline;
  std::string in;      // The request head so far.
  size_t scanned = 0;  // Bytes of `in` searched for the head's end.
  std::string out;     // The response.
  size_t written = 0;
};

struct Job {
  uint64_t conn = 0;
  HttpRequestInfo info;
  const HttpHandler* handler = nullptr;
  bool head_only = false;
};

struct Answer {
  uint64_t conn = 0;
  std::string bytes;
};

// What an eviction closes first: connections done with their request, then those that have not
// sent one in full, then those a response is being written to.
int EvictionRank(Phase p) {
  switch (p) {
    case Phase::kLinger:
      return 0;
    case Phase::kHandshake:
    case Phase::kReadHead:
      return 1;
    case Phase::kWrite:
      return 2;
    case Phase::kInWorker:
      break;
  }
  return INT_MAX;
}

std::string AddressText(const sockaddr_storage& a) {
  char buf[INET6_ADDRSTRLEN] = {0};
  if (a.ss_family == AF_INET) {
    inet_ntop(AF_INET, &reinterpret_cast<const sockaddr_in&>(a).sin_addr, buf, sizeof(buf));
  } else if (a.ss_family == AF_INET6) {
    const in6_addr& v6 = reinterpret_cast<const sockaddr_in6&>(a).sin6_addr;
    // A v4 client of a dual-stack socket counts as its v4 address.
    if (IN6_IS_ADDR_V4MAPPED(&v6)) {
      inet_ntop(AF_INET, &v6.s6_addr[12], buf, sizeof(buf));
    } else {
      inet_ntop(AF_INET6, &v6, buf, sizeof(buf));
    }
  }
  return buf;
}

std::string PeerCommonName(SSL* ssl) {
  X509* cert = SSL_get1_peer_certificate(ssl);
  if (cert == nullptr) return "";
  char cn[256] = {0};
  X509_NAME_get_text_by_NID(X509_get_subject_name(cert), NID_commonName, cn, sizeof(cn) - 1);
  X509_free(cert);
  return cn;
}

absl::StatusOr<int> ListenSocket(const std::string& listen, const std::string& host, int port) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
  addrinfo* found = nullptr;
  const std::string service = std::to_string(port);
  if (const int rc =
          getaddrinfo(host.empty() ? nullptr : host.c_str(), service.c_str(), &hints, &found);
      rc != 0) {
    return absl::UnavailableError(
        absl::StrCat("http: cannot listen on ", listen, ": ", gai_strerror(rc)));
  }
  std::string why = "no address";
  for (const addrinfo* ai = found; ai != nullptr; ai = ai->ai_next) {
    const int fd =
        ::socket(ai->ai_family, ai->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, ai->ai_protocol);
    if (fd < 0) {
      why = std::strerror(errno);
      continue;
    }
    const int one = 1;
    setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
    if (::bind(fd, ai->ai_addr, ai->ai_addrlen) == 0 && ::listen(fd, SOMAXCONN) == 0) {
      freeaddrinfo(found);
      return fd;
    }
    why = std::strerror(errno);
    ::close(fd);
  }
  freeaddrinfo(found);
  return absl::UnavailableError(absl::StrCat("http: cannot listen on ", listen, ": ", why));
}

int BoundPort(int fd) {
  sockaddr_storage a{};
  socklen_t len = sizeof(a);
  if (getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0) return -1;
  if (a.ss_family == AF_INET) return ntohs(reinterpret_cast<const sockaddr_in&>(a).sin_port);
  if (a.ss_family == AF_INET6) return ntohs(reinterpret_cast<const sockaddr_in6&>(a).sin6_port);
  return -1;
}

absl::Status CheckOptions(const HttpServerOptions& o) {
  const std::pair<const char*, long> positive[] = {
      {"request_timeout_ms", o.request_timeout_ms},
      {"write_timeout_ms", o.write_timeout_ms},
      {"max_header_bytes", static_cast<long>(std::min<size_t>(o.max_header_bytes, LONG_MAX))},
      {"max_connections", o.max_connections},
      {"max_connections_per_peer", o.max_connections_per_peer},
      {"workers", o.workers}};
  for (const auto& [name, value] : positive) {
    if (value <= 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("http: ", name, " must be positive, got ", value));
    }
  }
  return absl::OkStatus();
}

}  // namespace

class HttpServer::Impl {
 public:
  Impl(HttpServerOptions options, std::map<std::string, HttpHandler> routes, int listen_fd,
       int wake_fd, std::unique_ptr<TlsServerContext> tls)
      : options_(std::move(options)),
        routes_(std::move(routes)),
        listen_fd_(listen_fd),
        wake_fd_(wake_fd),
        tls_(std::move(tls)),
        log_(GetLogger("http")) {
    const Clock::time_point now = Clock::now();
    next_reload_ = now + std::chrono::seconds(std::max(options_.reload_interval_s, 0));
    next_slow_log_ = now;
    for (int i = 0; i < options_.workers; ++i) workers_.emplace_back([this] { WorkerLoop(); });
    io_ = std::thread([this] { IoLoop(); });
  }

  ~Impl() {
    {
      absl::MutexLock l(&mu_);
      stop_ = true;
    }
    work_cv_.SignalAll();
    Wake();
    io_.join();
    for (std::thread& t : workers_) t.join();
    ::close(listen_fd_);
    ::close(wake_fd_);
  }

  HttpServerStats Stats() const {
    HttpServerStats s;
    s.accepted = n_.accepted.load();
    s.requests = n_.requests.load();
    s.timed_out = n_.timed_out.load();
    s.write_timed_out = n_.write_timed_out.load();
    s.evicted = n_.evicted.load();
    s.refused = n_.refused.load();
    s.oversize = n_.oversize.load();
    s.tls_handshake_failed = n_.tls_handshake_failed.load();
    s.tls_reloads = n_.tls_reloads.load();
    s.tls_reload_failed = n_.tls_reload_failed.load();
    s.open = n_.open.load();
    return s;
  }

 private:
  using ConnIt = std::map<uint64_t, Conn>::iterator;

  bool Stopping() {
    absl::MutexLock l(&mu_);
    return stop_;
  }

  void Wake() {
    const uint64_t one = 1;
    // Fails only when the counter is full, and then the I/O thread is to wake anyway.
    (void)!::write(wake_fd_, &one, sizeof(one));
  }

  // ---- The I/O thread. ----

  void IoLoop() {
    // SSL_write and SSL_shutdown write with write(2): a client gone would raise SIGPIPE and
    // kill the process. Blocked in this thread (the only one that writes to the sockets), it
    // stays pending here and the write fails with EPIPE instead.
    sigset_t pipe;
    sigemptyset(&pipe);
    sigaddset(&pipe, SIGPIPE);
    pthread_sigmask(SIG_BLOCK, &pipe, nullptr);
    std::vector<pollfd> fds;
    std::vector<uint64_t> ids;  // The connection of fds[i + 2].
    while (!Stopping()) {
      Clock::time_point now = Clock::now();
      Clock::time_point wake = now + std::chrono::hours(1);
      fds.clear();
      ids.clear();
      fds.push_back({wake_fd_, POLLIN, 0});
      const bool accepting = now >= accept_paused_until_;
      fds.push_back({listen_fd_, static_cast<short>(accepting ? POLLIN : 0), 0});
      if (!accepting) wake = std::min(wake, accept_paused_until_);
      for (const auto& [id, c] : conns_) {
        if (c.phase == Phase::kInWorker) continue;
        fds.push_back({c.fd, c.events, 0});
        ids.push_back(id);
        wake = std::min(wake, c.deadline);
      }
      if (tls_ != nullptr && options_.reload_interval_s > 0) wake = std::min(wake, next_reload_);
      if (slow_unlogged_ > 0) wake = std::min(wake, next_slow_log_);
      const int timeout_ms = static_cast<int>(std::clamp<int64_t>(
          std::chrono::ceil<std::chrono::milliseconds>(wake - now).count(), 0, INT_MAX));
      if (::poll(fds.data(), fds.size(), timeout_ms) < 0 && errno != EINTR) {
        log_->error("http: poll: {}", std::strerror(errno));
        ::poll(nullptr, 0, static_cast<int>(kAcceptBackoff.count()));  // Not to spin on it.
        continue;
      }
      now = Clock::now();
      if (fds[0].revents != 0) TakeAnswers(now);
      for (size_t i = 2; i < fds.size(); ++i) {
        if (fds[i].revents == 0) continue;
        if (const auto it = conns_.find(ids[i - 2]); it != conns_.end()) Step(it, now);
      }
      if ((fds[1].revents & POLLIN) != 0) Accept(now);
      Expire(now);
      MaybeReload(now);
      MaybeLogSlow(now);
    }
    while (!conns_.empty()) Close(conns_.begin());
  }

  void Accept(Clock::time_point now) {
    for (int i = 0; i < kMaxAcceptsPerWake; ++i) {
      sockaddr_storage addr{};
      socklen_t len = sizeof(addr);
      const int fd = ::accept4(listen_fd_, reinterpret_cast<sockaddr*>(&addr), &len,
                               SOCK_NONBLOCK | SOCK_CLOEXEC);
      if (fd >= 0) {
        Admit(fd, AddressText(addr), now);
        continue;
      }
      if (errno == EINTR || errno == ECONNABORTED) continue;
      if (errno == EMFILE || errno == ENFILE || errno == ENOBUFS || errno == ENOMEM) {
        // Out of descriptors: the connection that has waited longest makes room, else wait.
        if (Evict("")) continue;
        accept_paused_until_ = now + kAcceptBackoff;
        if (now >= next_accept_log_) {
          log_->error("http: accept: {}, and no connection to close for room",
                      std::strerror(errno));
          next_accept_log_ = now + kSlowLogInterval;
        }
      }
      return;  // EAGAIN: no more for now.
    }
  }

  void Admit(int fd, std::string peer, Clock::time_point now) {
    const auto count = [this](const std::string& p) {
      const auto it = per_peer_.find(p);
      return it == per_peer_.end() ? 0 : it->second;
    };
    bool room = true;
    if (count(peer) >= options_.max_connections_per_peer) {
      room = Evict(peer);
    } else if (static_cast<int64_t>(conns_.size()) >= options_.max_connections) {
      // Room from the peer that holds the most, so that one flooding address cannot push
      // the others' connections out.
      room = Evict(HeaviestPeer()) || Evict("");
    }
    if (!room) {
      ::close(fd);
      ++n_.refused;
      ++slow_unlogged_;
      return;
    }
    const int one = 1;
    setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
    Conn c;
    c.fd = fd;
    c.peer = std::move(peer);
    c.deadline = now + std::chrono::milliseconds(options_.request_timeout_ms);
    if (tls_ != nullptr) {
      // The SSL holds its own reference to the context: a reload leaves it alone.
      c.ssl = SSL_new(tls_->Get().get());
      if (c.ssl == nullptr) {
        ERR_clear_error();
        ::close(fd);
        ++n_.refused;
        return;
      }
      SSL_set_fd(c.ssl, fd);
      SSL_set_accept_state(c.ssl);
      c.phase = Phase::kHandshake;
    }
    ++per_peer_[c.peer];
    ++n_.accepted;
    ++n_.open;
    conns_.emplace(next_id_++, std::move(c));
  }

  std::string HeaviestPeer() const {
    std::string peer;
    int most = 0;
    for (const auto& [p, n] : per_peer_) {
      if (n > most) {
        most = n;
        peer = p;
      }
    }
    return peer;
  }

  // Closes the best connection to evict of `peer` (any peer when ""): the oldest of the lowest
  // EvictionRank. False when all of them are with a worker.
  bool Evict(const std::string& peer) {
    ConnIt victim = conns_.end();
    int best = INT_MAX;
    for (ConnIt it = conns_.begin(); it != conns_.end() && best > 0; ++it) {  // Oldest first.
      if (!peer.empty() && it->second.peer != peer) continue;
      if (const int rank = EvictionRank(it->second.phase); rank < best) {
        best = rank;
        victim = it;
      }
    }
    if (victim == conns_.end()) return false;
    Close(victim);
    ++n_.evicted;
    ++slow_unlogged_;
    return true;
  }

  void Close(ConnIt it) {
    Conn& c = it->second;
    if (c.ssl != nullptr) SSL_free(c.ssl);
    ::close(c.fd);
    if (const auto p = per_peer_.find(c.peer); p != per_peer_.end() && --p->second <= 0)
      per_peer_.erase(p);
    --n_.open;
    conns_.erase(it);
  }

  // Records what an SSL call that did not complete waits for; false when it failed instead.
  static bool SslWaits(Conn& c, int result) {
    const int e = SSL_get_error(c.ssl, result);
    if (e == SSL_ERROR_WANT_READ) {
      c.events = POLLIN;
      return true;
    }
    if (e == SSL_ERROR_WANT_WRITE) {
      c.events = POLLOUT;
      return true;
    }
    ERR_clear_error();
    return false;
  }

  // Takes a connection as far as its socket allows now.
  void Step(ConnIt it, Clock::time_point now) {
    Conn& c = it->second;
    if (c.phase == Phase::kHandshake) {
      ERR_clear_error();
      const int r = SSL_do_handshake(c.ssl);
      if (r != 1) {
        if (!SslWaits(c, r)) {
          ++n_.tls_handshake_failed;
          Close(it);
        }
        return;
      }
      c.peer_cn = PeerCommonName(c.ssl);
      c.phase = Phase::kReadHead;
    }
    switch (c.phase) {
      case Phase::kReadHead:
        return ReadHead(it, now);
      case Phase::kWrite:
        return Write(it, now);
      case Phase::kLinger:
        return Drain(it);
      case Phase::kHandshake:
      case Phase::kInWorker:
        return;
    }
  }

  void ReadHead(ConnIt it, Clock::time_point now) {
    Conn& c = it->second;
    char buf[4096];
    while (true) {
      // One byte past the cap is enough to know the head is too long.
      const size_t want = std::min(sizeof(buf), options_.max_header_bytes + 1 - c.in.size());
      ssize_t n;
      if (c.ssl != nullptr) {
        ERR_clear_error();
        const int r = SSL_read(c.ssl, buf, static_cast<int>(want));
        if (r <= 0) {
          if (!SslWaits(c, r)) Close(it);  // Closed, reset or a TLS alert.
          return;
        }
        n = r;
      } else {
        n = ::recv(c.fd, buf, want, 0);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
          c.events = POLLIN;
          return;
        }
        if (n <= 0) return Close(it);
      }
      c.in.append(buf, static_cast<size_t>(n));
      const size_t len = RequestHeadLength(c.in, c.scanned);
      c.scanned = c.in.size();
      if (len > 0 && len <= options_.max_header_bytes) return Dispatch(it, len, now);
      if (c.in.size() > options_.max_header_bytes) {
        ++n_.oversize;
        return Respond(it, FormatResponse(431, "text/plain", "request head too large\n"), now);
      }
    }
  }

  // A complete head: answered here when the method, path or head is wrong, else handed to a
  // worker (authorize, then the handler).
  void Dispatch(ConnIt it, size_t len, Clock::time_point now) {
    Conn& c = it->second;
    ++n_.requests;
    RequestHead head;
    const int bad = ParseRequestHead(absl::string_view(c.in).substr(0, len), &head);
    std::string().swap(c.in);
    if (bad != 0) {
      return Respond(it, FormatResponse(bad, "text/plain", "malformed request\n"), now);
    }
    const bool head_only = head.method == "HEAD";
    if (head.method != "GET" && !head_only) {
      return Respond(
          it, FormatResponse(405, "text/plain", "method not allowed\n", "Allow: GET, HEAD\r\n"),
          now);
    }
    const auto route = routes_.find(head.path);
    if (route == routes_.end()) {
      return Respond(it, FormatResponse(404, "text/plain", "not found\n", "", head_only), now);
    }
    Job job{it->first,
            HttpRequestInfo{head.path, std::move(head.authorization), c.peer_cn,
                            std::move(head.params), c.peer},
            &route->second, head_only};
    c.phase = Phase::kInWorker;
    {
      absl::MutexLock l(&mu_);
      jobs_.push_back(std::move(job));
    }
    work_cv_.Signal();
  }

  void Respond(ConnIt it, std::string bytes, Clock::time_point now) {
    Conn& c = it->second;
    c.out = std::move(bytes);
    c.written = 0;
    c.phase = Phase::kWrite;
    c.deadline = now + std::chrono::milliseconds(options_.write_timeout_ms);
    Write(it, now);
  }

  void Write(ConnIt it, Clock::time_point now) {
    Conn& c = it->second;
    while (c.written < c.out.size()) {
      const size_t left = std::min<size_t>(c.out.size() - c.written, INT_MAX);
      if (c.ssl != nullptr) {
        ERR_clear_error();
        const int r = SSL_write(c.ssl, c.out.data() + c.written, static_cast<int>(left));
        if (r <= 0) {
          if (!SslWaits(c, r)) Close(it);
          return;
        }
        c.written += static_cast<size_t>(r);
      } else {
        const ssize_t n = ::send(c.fd, c.out.data() + c.written, left, MSG_NOSIGNAL);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
          c.events = POLLOUT;
          return;
        }
        if (n <= 0) return Close(it);
        c.written += static_cast<size_t>(n);
      }
    }
    std::string().swap(c.out);
    if (c.ssl != nullptr) {
      ERR_clear_error();
      SSL_shutdown(c.ssl);  // close_notify; the client's is not waited for.
      ERR_clear_error();
    }
    ::shutdown(c.fd, SHUT_WR);
    c.phase = Phase::kLinger;
    c.events = POLLIN;
    c.deadline = now + kLingerTime;
    Drain(it);
  }

  void Drain(ConnIt it) {
    char buf[4096];
    for (int i = 0; i < 16; ++i) {  // Bounded: a client that keeps sending waits its turn.
      const ssize_t n = ::recv(it->second.fd, buf, sizeof(buf), 0);
      if (n > 0 || (n < 0 && errno == EINTR)) continue;
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return;
      return Close(it);  // The client closed (or reset): done.
    }
  }

  void TakeAnswers(Clock::time_point now) {
    uint64_t count;
    (void)!::read(wake_fd_, &count, sizeof(count));
    std::vector<Answer> answers;
    {
      absl::MutexLock l(&mu_);
      answers.swap(answers_);
    }
    for (Answer& a : answers) {
      if (const auto it = conns_.find(a.conn); it != conns_.end())
        Respond(it, std::move(a.bytes), now);
    }
  }

  void Expire(Clock::time_point now) {
    for (ConnIt it = conns_.begin(); it != conns_.end();) {
      const ConnIt c = it++;
      if (c->second.phase == Phase::kInWorker || c->second.deadline > now) continue;
      if (c->second.phase == Phase::kWrite) {
        ++n_.write_timed_out;
        ++slow_unlogged_;
      } else if (c->second.phase != Phase::kLinger) {
        ++n_.timed_out;
        ++slow_unlogged_;
      }
      Close(c);
    }
  }

  void MaybeReload(Clock::time_point now) {
    if (tls_ == nullptr || options_.reload_interval_s <= 0 || now < next_reload_) return;
    next_reload_ = now + std::chrono::seconds(options_.reload_interval_s);
    std::string error;
    switch (tls_->Reload(&error)) {
      case TlsServerContext::Reloaded::kReloaded:
        ++n_.tls_reloads;
        log_->info("http: TLS certificate {} reloaded; new connections use it", options_.tls_cert);
        break;
      case TlsServerContext::Reloaded::kFailed:
        ++n_.tls_reload_failed;
        log_->warn("http: changed TLS files do not load, the previous certificate still serves: {}",
                   error);
        break;
      case TlsServerContext::Reloaded::kUnchanged:
        break;
    }
  }

  void MaybeLogSlow(Clock::time_point now) {
    if (slow_unlogged_ == 0 || now < next_slow_log_) return;
    log_->info(
        "http: closed {} slow or surplus connections since the last such line (in all: {} at "
        "the request deadline, {} writes timed out, {} evicted at a cap, {} refused)",
        slow_unlogged_, n_.timed_out.load(), n_.write_timed_out.load(), n_.evicted.load(),
        n_.refused.load());
    slow_unlogged_ = 0;
    next_slow_log_ = now + kSlowLogInterval;
  }

  // ---- The workers. ----

  void WorkerLoop() {
    while (true) {
      Job job;
      {
        absl::MutexLock l(&mu_);
        while (!stop_ && jobs_.empty()) work_cv_.Wait(&mu_);
        if (stop_) return;
        job = std::move(jobs_.front());
        jobs_.pop_front();
      }
      std::string bytes = Run(job);
      {
        absl::MutexLock l(&mu_);
        answers_.push_back(Answer{job.conn, std::move(bytes)});
      }
      Wake();
    }
  }

  std::string Run(const Job& job) {
    try {
      if (options_.authorize) {
        const int code = options_.authorize(job.info);
        if (code != 200) {
          return FormatResponse(code, "text/plain",
                                code == 401 ? "unauthenticated\n" : "permission denied\n",
                                code == 401 ? "WWW-Authenticate: Bearer\r\n" : "", job.head_only);
        }
      }
      HttpRequestInfo info = job.info;
      info.server = Stats();
      const HttpResponse r = (*job.handler)(info);
      return FormatResponse(r.status, r.content_type, r.body, "", job.head_only);
    } catch (const std::exception& e) {
      log_->error("http: handler of {} threw: {}", job.info.path, e.what());
      return FormatResponse(500, "text/plain", "internal error\n", "", job.head_only);
    } catch (...) {
      log_->error("http: handler of {} threw", job.info.path);
      return FormatResponse(500, "text/plain", "internal error\n", "", job.head_only);
    }
  }

  const HttpServerOptions options_;
  const std::map<std::string, HttpHandler> routes_;
  const int listen_fd_;
  const int wake_fd_;  // eventfd: answers are ready, or the server stops.
  const std::unique_ptr<TlsServerContext> tls_;
  const std::shared_ptr<spdlog::logger> log_;

  // The I/O thread's own.
  std::map<uint64_t, Conn> conns_;                  // By accept order: the first is the oldest.
  absl::flat_hash_map<std::string, int> per_peer_;  // Open connections by address.
  uint64_t next_id_ = 0;
  Clock::time_point accept_paused_until_;
  Clock::time_point next_accept_log_;
  Clock::time_point next_reload_;
  Clock::time_point next_slow_log_;
  uint64_t slow_unlogged_ = 0;

  absl::Mutex mu_;
  absl::CondVar work_cv_;
  bool stop_ ABSL_GUARDED_BY(mu_) = false;
  std::deque<Job> jobs_ ABSL_GUARDED_BY(mu_);
  std::vector<Answer> answers_ ABSL_GUARDED_BY(mu_);

  struct Counters {
    std::atomic<uint64_t> accepted{0}, requests{0}, timed_out{0}, write_timed_out{0}, evicted{0},
        refused{0}, oversize{0}, tls_handshake_failed{0}, tls_reloads{0}, tls_reload_failed{0};
    std::atomic<int64_t> open{0};
  } n_;

  std::vector<std::thread> workers_;
  std::thread io_;  // Last: started once everything above is.
};

absl::StatusOr<std::unique_ptr<HttpServer>> HttpServer::Start(
    HttpServerOptions options, std::map<std::string, HttpHandler> routes) {
  const size_t colon = options.listen.rfind(':');
  int port = -1;
  if (colon == std::string::npos || !absl::SimpleAtoi(options.listen.substr(colon + 1), &port) ||
      port < 0 || port > 65535) {
    return absl::InvalidArgumentError(
        absl::StrCat("http listen address '", options.listen, "': expected HOST:PORT"));
  }
  std::string host = options.listen.substr(0, colon);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']')
    host = host.substr(1, host.size() - 2);
  if (absl::Status s = CheckOptions(options); !s.ok()) return s;
  std::unique_ptr<TlsServerContext> tls;
  if (!options.tls_cert.empty() || !options.tls_key.empty()) {
    if (options.tls_cert.empty() || options.tls_key.empty())
      return absl::InvalidArgumentError("http: TLS needs both a certificate and its key");
    absl::StatusOr<std::unique_ptr<TlsServerContext>> loaded = TlsServerContext::Load(
        {options.tls_cert, options.tls_key, options.tls_ca, options.require_client_cert});
    if (!loaded.ok()) return loaded.status();
    tls = *std::move(loaded);
  }
  absl::StatusOr<int> listen_fd = ListenSocket(options.listen, host, port);
  if (!listen_fd.ok()) return listen_fd.status();
  const int wake_fd = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (wake_fd < 0) {
    ::close(*listen_fd);
    return absl::InternalError(absl::StrCat("http: eventfd: ", std::strerror(errno)));
  }
  std::unique_ptr<HttpServer> s(new HttpServer());
  s->port_ = BoundPort(*listen_fd);
  s->tls_ = tls != nullptr;
  s->impl_ = std::make_unique<Impl>(std::move(options), std::move(routes), *listen_fd, wake_fd,
                                    std::move(tls));
  return s;
}

HttpServer::~HttpServer() = default;

HttpServerStats HttpServer::stats() const { return impl_->Stats(); }

std::string HttpServerMetricsText(const HttpServerStats& s) {
  Exposition e;
  e.Counter("rmarl_http_connections_accepted_total", "HTTP(S) connections accepted.",
            static_cast<double>(s.accepted));
  e.Gauge("rmarl_http_connections_open", "HTTP(S) connections open now.",
          static_cast<double>(s.open));
  e.Counter("rmarl_http_requests_total", "Complete HTTP request heads, whatever the answer.",
            static_cast<double>(s.requests));
  const char* closed_help =
      "HTTP(S) connections the server closed early, by cause: no complete request head in "
      "time (head_timeout), a response not taken in time (write_timeout), closed for a new "
      "connection at a cap (evicted), refused at a cap (refused), a head over the size cap "
      "(oversize), a failed TLS handshake (tls_handshake).";
  const std::pair<const char*, uint64_t> closed[] = {
      {"head_timeout", s.timed_out}, {"write_timeout", s.write_timed_out},
      {"evicted", s.evicted},        {"refused", s.refused},
      {"oversize", s.oversize},      {"tls_handshake", s.tls_handshake_failed}};
  for (const auto& [cause, n] : closed) {
    e.Counter("rmarl_http_connections_closed_total", closed_help, static_cast<double>(n),
              {{"cause", cause}});
  }
  const char* reload_help =
      "Changed certificate files seen by the HTTPS server: now in use (ok), or not loadable "
      "with the old ones kept (failed).";
  e.Counter("rmarl_http_tls_reloads_total", reload_help, static_cast<double>(s.tls_reloads),
            {{"result", "ok"}});
  e.Counter("rmarl_http_tls_reloads_total", reload_help,
            static_cast<double>(s.tls_reload_failed), {{"result", "failed"}});
  return e.Text();
}

}  // namespace rmarl::obs
