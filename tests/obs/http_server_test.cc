// HttpServer over loopback: routes, authorization before the handler, HTTPS with required
// client certificates (certificates made in the test), the query, HEAD and other methods, and
// a bad address. Then the slow clients of the security review: scrapes must answer while
// dozens to hundreds of connections from the scraper's own address trickle request bytes, send
// nothing or stall in the TLS handshake; at a connection cap the longest waiting makes room;
// such connections are closed at the request deadline; an oversize head is refused. Last, the
// HTTPS port picks up a rotated certificate and ignores a broken one.
#include "obs/http_server.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <openssl/ssl.h>
#include <openssl/x509.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "gtest/gtest.h"
#include "httplib.h"
#include "obs/http_wire.h"
#include "tests/rpc/test_certs.h"

namespace rmarl::obs {
namespace {

std::map<std::string, HttpHandler> Routes() {
  return {{"/hello", [](const HttpRequestInfo& r) {
             return HttpResponse{200, "text/plain", "hi " + r.peer_common_name};
           }}};
}

// HTTPS options for `server` (a leaf of `ca`), its files in a new folder `name` of the test's
// temporary one; client certificates optional, as on the cluster's HTTPS port (a token may
// stand in).
HttpServerOptions OptionalCertTls(const std::string& name, const rmarl::testing::Pem& ca,
                                  const rmarl::testing::Pem& server) {
  const std::string dir = ::testing::TempDir() + "/" + name;
  std::filesystem::create_directories(dir);
  HttpServerOptions o;
  rmarl::testing::WriteFile(o.tls_cert = dir + "/s.pem", server.cert);
  rmarl::testing::WriteFile(o.tls_key = dir + "/s.key", server.key);
  rmarl::testing::WriteFile(o.tls_ca = dir + "/ca.pem", ca.cert);
  o.require_client_cert = false;
  return o;
}

TEST(HttpServer, ServesRoutesAndAuthorizesFirst) {
  HttpServerOptions o;
  o.authorize = [](const HttpRequestInfo& r) {
    if (r.authorization.empty()) return 401;
    return r.authorization == "Bearer good" ? 200 : 403;
  };
  auto s = HttpServer::Start(o, Routes());
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_FALSE((*s)->tls());
  httplib::Client c("127.0.0.1", (*s)->port());
  auto none = c.Get("/hello");
  ASSERT_TRUE(none);
  EXPECT_EQ(none->status, 401);
  EXPECT_EQ(none->get_header_value("WWW-Authenticate"), "Bearer");
  auto bad = c.Get("/hello", {{"Authorization", "Bearer wrong"}});
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 403);
  auto good = c.Get("/hello", {{"Authorization", "Bearer good"}});
  ASSERT_TRUE(good);
  EXPECT_EQ(good->status, 200);
  EXPECT_EQ(good->body, "hi ");
  EXPECT_EQ(good->get_header_value("Cache-Control"), "no-store");
  auto missing = c.Get("/nope", {{"Authorization", "Bearer good"}});
  ASSERT_TRUE(missing);
  EXPECT_EQ(missing->status, 404);
}

TEST(HttpServer, MutualTlsRequiresAClientCertificateOfTheCa) {
  const std::string dir = ::testing::TempDir() + "/http_server_tls";
  std::filesystem::create_directories(dir);
  const rmarl::testing::Pem ca = rmarl::testing::MakeCa("test-ca");
  const rmarl::testing::Pem server = rmarl::testing::MakeLeaf(ca, "learner");
  const rmarl::testing::Pem client = rmarl::testing::MakeLeaf(ca, "admin");
  const rmarl::testing::Pem other_ca = rmarl::testing::MakeCa("other-ca");
  const rmarl::testing::Pem stranger = rmarl::testing::MakeLeaf(other_ca, "admin");
  auto write = [&](const std::string& name, const std::string& text) {
    rmarl::testing::WriteFile(dir + "/" + name, text);
    return dir + "/" + name;
  };
  HttpServerOptions o;
  o.tls_cert = write("server.pem", server.cert);
  o.tls_key = write("server.key", server.key);
  o.tls_ca = write("ca.pem", ca.cert);
  auto s = HttpServer::Start(o, Routes());
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_TRUE((*s)->tls());
  const std::string client_pem = write("client.pem", client.cert);
  const std::string client_key = write("client.key", client.key);
  {
    httplib::SSLClient c("localhost", (*s)->port(), client_pem, client_key);
    c.set_ca_cert_path(o.tls_ca.c_str());
    auto r = c.Get("/hello");
    ASSERT_TRUE(r) << httplib::to_string(r.error());
    EXPECT_EQ(r->status, 200);
    EXPECT_EQ(r->body, "hi admin");  // The certificate's name reaches the handler.
  }
  {
    httplib::SSLClient c("localhost", (*s)->port());  // No client certificate.
    c.set_ca_cert_path(o.tls_ca.c_str());
    EXPECT_FALSE(c.Get("/hello"));
  }
  {
    httplib::SSLClient c("localhost", (*s)->port(), write("s.pem", stranger.cert),
                         write("s.key", stranger.key));
    c.set_ca_cert_path(o.tls_ca.c_str());
    EXPECT_FALSE(c.Get("/hello"));  // Signed by another CA.
  }
  {
    httplib::Client plain("127.0.0.1", (*s)->port());  // Plaintext against HTTPS.
    auto r = plain.Get("/hello");
    EXPECT_TRUE(!r || r->status >= 400);
  }
}

TEST(HttpServer, OptionalClientCertificateLetsATokenStandIn) {
  const rmarl::testing::Pem ca = rmarl::testing::MakeCa("test-ca");
  const rmarl::testing::Pem stranger =
      rmarl::testing::MakeLeaf(rmarl::testing::MakeCa("x"), "admin");
  HttpServerOptions o =
      OptionalCertTls("http_server_tls_optional", ca, rmarl::testing::MakeLeaf(ca, "learner"));
  const std::string dir = ::testing::TempDir() + "/http_server_tls_optional";
  o.authorize = [](const HttpRequestInfo& r) { return r.authorization == "Bearer t" ? 200 : 401; };
  auto s = HttpServer::Start(o, Routes());
  ASSERT_TRUE(s.ok()) << s.status();
  httplib::SSLClient c("localhost", (*s)->port());
  c.set_ca_cert_path(o.tls_ca.c_str());
  auto no_token = c.Get("/hello");
  ASSERT_TRUE(no_token) << httplib::to_string(no_token.error());
  EXPECT_EQ(no_token->status, 401);
  auto token = c.Get("/hello", {{"Authorization", "Bearer t"}});
  ASSERT_TRUE(token);
  EXPECT_EQ(token->status, 200);
  // A certificate that is presented must still be the CA's.
  rmarl::testing::WriteFile(dir + "/x.pem", stranger.cert);
  rmarl::testing::WriteFile(dir + "/x.key", stranger.key);
  httplib::SSLClient bad("localhost", (*s)->port(), dir + "/x.pem", dir + "/x.key");
  bad.set_ca_cert_path(o.tls_ca.c_str());
  EXPECT_FALSE(bad.Get("/hello", {{"Authorization", "Bearer t"}}));
}

TEST(HttpServer, BadAddressOrCertificateIsAnError) {
  HttpServerOptions o;
  o.listen = "127.0.0.1";
  EXPECT_EQ(HttpServer::Start(o, Routes()).status().message(),
            "http listen address '127.0.0.1': expected HOST:PORT");
  o.listen = "127.0.0.1:0";
  o.tls_cert = "/no/such/cert.pem";
  o.tls_key = "/no/such/key.pem";
  EXPECT_NE(HttpServer::Start(o, Routes()).status().message().find("/no/such/cert.pem"),
            std::string::npos);
}

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

// A TCP connection to 127.0.0.1:port (blocking), or -1.
int ConnectLoopback(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return -1;
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof(a)) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

// Whether the server has closed `fd` (end of stream or reset), waiting up to `wait` for news;
// what it sent is read into *got (when given) or dropped.
bool PeerClosed(int fd, milliseconds wait, std::string* got = nullptr) {
  pollfd p{fd, POLLIN, 0};
  if (::poll(&p, 1, static_cast<int>(wait.count())) <= 0) return false;
  char buf[4096];
  const ssize_t n = ::recv(fd, buf, sizeof(buf), MSG_DONTWAIT);
  if (n > 0 && got != nullptr) got->append(buf, static_cast<size_t>(n));
  return n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR);
}

// The kinds of slow connection an attacker without a credential can hold open.
enum class Slow {
  kTrickleHttp,     // One byte of a request head that never ends, each tick.
  kSilent,          // Connects and sends nothing.
  kTrickleTls,      // A TLS record header announcing a ClientHello, then one byte each tick.
  kHelloThenStall,  // A real ClientHello, then nothing: the server waits mid-handshake.
};

// Slow connections to 127.0.0.1:port, the scraper's own address, kept at their counts from
// construction to destruction: one the server closes is opened again at the next tick, as an
// attacker would.
class SlowClients {
 public:
  SlowClients(int port, const std::vector<std::pair<Slow, int>>& kinds,
              milliseconds tick = milliseconds(1000))
      : port_(port), tick_(tick), tls_(SSL_CTX_new(TLS_client_method())) {
    for (const auto& [kind, n] : kinds) {
      for (int i = 0; i < n; ++i) conns_.push_back(Conn{kind});
    }
    for (Conn& c : conns_) Open(c);
    thread_ = std::thread([this] { Run(); });
  }
  ~SlowClients() {
    {
      std::lock_guard<std::mutex> l(mu_);
      stop_ = true;
    }
    cv_.notify_all();
    thread_.join();
    for (Conn& c : conns_) Close(c);
    SSL_CTX_free(tls_);
  }
  SlowClients(const SlowClients&) = delete;
  SlowClients& operator=(const SlowClients&) = delete;

  // Connections opened again after the server closed them.
  int reopened() const {
    std::lock_guard<std::mutex> l(mu_);
    return reopened_;
  }

 private:
  struct Conn {
    Slow kind;
    int fd = -1;
    size_t sent = 0;
    SSL* ssl = nullptr;
  };

  void Open(Conn& c) {
    c.fd = ConnectLoopback(port_);
    c.sent = 0;
    if (c.fd < 0) return;
    if (c.kind == Slow::kHelloThenStall) {
      // Nonblocking, the first step sends the ClientHello and returns wanting the server's
      // answer, which is never read: the server waits mid-handshake.
      ::fcntl(c.fd, F_SETFL, ::fcntl(c.fd, F_GETFL) | O_NONBLOCK);
      c.ssl = SSL_new(tls_);
      SSL_set_fd(c.ssl, c.fd);
      (void)SSL_connect(c.ssl);
    }
    Send(c);
  }
  void Close(Conn& c) {
    if (c.ssl != nullptr) SSL_free(c.ssl);
    c.ssl = nullptr;
    if (c.fd >= 0) ::close(c.fd);
    c.fd = -1;
  }
  // The next byte of a trickling connection; false when the server has closed it.
  bool Send(Conn& c) {
    static const std::string kHttp = "GET /metrics HTTP/1.1\r\nHost: x\r\nX-Slow: ";
    static const std::string kTls("\x16\x03\x01\x02\x00\x01\x00\x01\xfc\x03\x03", 11);
    char byte;
    if (c.kind == Slow::kTrickleHttp) {
      byte = c.sent < kHttp.size() ? kHttp[c.sent] : 'a';
    } else if (c.kind == Slow::kTrickleTls) {
      byte = c.sent < kTls.size() ? kTls[c.sent] : '\0';
    } else {
      return true;
    }
    if (::send(c.fd, &byte, 1, MSG_NOSIGNAL | MSG_DONTWAIT) != 1) return false;
    ++c.sent;
    return true;
  }
  void Run() {
    std::unique_lock<std::mutex> l(mu_);
    while (!cv_.wait_for(l, tick_, [this] { return stop_; })) {
      l.unlock();
      int reopened = 0;
      for (Conn& c : conns_) {
        if (c.fd >= 0 && !PeerClosed(c.fd, milliseconds(0)) && Send(c)) continue;
        Close(c);
        Open(c);
        ++reopened;
      }
      l.lock();
      reopened_ += reopened;
    }
  }

  const int port_;
  const milliseconds tick_;
  SSL_CTX* const tls_;
  std::vector<Conn> conns_;  // The thread's only, once it runs.
  std::thread thread_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  bool stop_ = false;
  int reopened_ = 0;
};

// A scrape bound: the client's timeouts, so that a scrape that does not answer in time fails.
constexpr int kScrapeBoundS = 10;

std::map<std::string, HttpHandler> MetricsRoute() {
  return {{"/metrics", [](const HttpRequestInfo&) {
             return HttpResponse{200, "text/plain; version=0.0.4", "up 1\n"};
           }}};
}

int TokenOnly(const HttpRequestInfo& r) { return r.authorization == "Bearer good" ? 200 : 401; }

// GET /metrics with the credential, as Prometheus would: the right answer within the bound.
::testing::AssertionResult Scraped(httplib::ClientImpl& c) {
  c.set_connection_timeout(kScrapeBoundS, 0);
  c.set_read_timeout(kScrapeBoundS, 0);
  c.set_write_timeout(kScrapeBoundS, 0);
  const Clock::time_point start = Clock::now();
  auto r = c.Get("/metrics", {{"Authorization", "Bearer good"}});
  const double s = std::chrono::duration<double>(Clock::now() - start).count();
  if (!r) {
    return ::testing::AssertionFailure()
           << "no answer (" << httplib::to_string(r.error()) << ") after " << s << " s";
  }
  if (r->status != 200 || r->body != "up 1\n") {
    return ::testing::AssertionFailure() << "status " << r->status << " body '" << r->body << "'";
  }
  return ::testing::AssertionSuccess();
}

::testing::AssertionResult PlainScraped(int port) {
  httplib::ClientImpl c("127.0.0.1", port);
  return Scraped(c);
}

// Scrapes while the attack goes on: at once, then on until the server has closed at least
// `cycled` of the slow connections (deadline or eviction) and they came back, so that the
// scrapes also meet the attack's second wave. Every scrape must answer within the bound.
void ExpectScrapesThroughAttack(const HttpServer& s, const SlowClients& slow, int cycled,
                                const std::function<::testing::AssertionResult()>& scrape) {
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(scrape()) << "scrape " << i << " at the start";
  const Clock::time_point end = Clock::now() + std::chrono::seconds(30);
  int scrapes = 3;
  auto closed = [&] { return s.stats().timed_out + s.stats().evicted; };
  while (Clock::now() < end && (closed() < static_cast<uint64_t>(cycled) || slow.reopened() == 0)) {
    ASSERT_TRUE(scrape()) << "scrape " << scrapes << " (" << closed() << " slow closed)";
    ++scrapes;
    std::this_thread::sleep_for(milliseconds(200));  // Pacing the scrapes, not a wait.
  }
  EXPECT_GE(closed(), static_cast<uint64_t>(cycled));
  EXPECT_GT(slow.reopened(), 0);
  ASSERT_TRUE(scrape()) << "the last scrape";
}

void ExpectPlainScrapesDuringAttack(int trickling, int silent) {
  HttpServerOptions o;
  o.authorize = TokenOnly;
  auto s = HttpServer::Start(o, MetricsRoute());
  ASSERT_TRUE(s.ok()) << s.status();
  const int port = (*s)->port();
  SlowClients slow(port, {{Slow::kTrickleHttp, trickling}, {Slow::kSilent, silent}});
  ExpectScrapesThroughAttack(**s, slow, (trickling + silent) / 2,
                             [port] { return PlainScraped(port); });
}

TEST(HttpServerSlowClients, ScrapesAnswerWhile64ConnectionsTrickle) {
  ExpectPlainScrapesDuringAttack(64, 16);
}

TEST(HttpServerSlowClients, ScrapesAnswerWhile200ConnectionsTrickle) {
  ExpectPlainScrapesDuringAttack(200, 50);
}

TEST(HttpServerSlowClients, HttpsScrapesAnswerWhileHandshakesStall) {
  const rmarl::testing::Pem ca = rmarl::testing::MakeCa("test-ca");
  HttpServerOptions o =
      OptionalCertTls("http_server_slow_tls", ca, rmarl::testing::MakeLeaf(ca, "learner"));
  o.authorize = TokenOnly;
  auto s = HttpServer::Start(o, MetricsRoute());
  ASSERT_TRUE(s.ok()) << s.status();
  const int port = (*s)->port();
  SlowClients slow(port, {{Slow::kTrickleTls, 48},
                          {Slow::kHelloThenStall, 48},
                          {Slow::kSilent, 16},
                          {Slow::kTrickleHttp, 16}});
  ExpectScrapesThroughAttack(**s, slow, 64, [&] {
    httplib::SSLClient c("localhost", port);
    c.set_ca_cert_path(o.tls_ca.c_str());
    return Scraped(c);
  });
}

TEST(HttpServerSlowClients, ACapMakesRoomByClosingTheLongestWaiting) {
  HttpServerOptions o;
  o.max_connections_per_peer = 8;
  o.authorize = TokenOnly;
  auto s = HttpServer::Start(o, MetricsRoute());
  ASSERT_TRUE(s.ok()) << s.status();
  SlowClients slow((*s)->port(), {{Slow::kSilent, 20}}, std::chrono::hours(1));
  // Accepted after the 20 (in order), the scrape finds the cap reached and takes a slot.
  ASSERT_TRUE(PlainScraped((*s)->port()));
  EXPECT_GE((*s)->stats().evicted, 13u);
  EXPECT_EQ((*s)->stats().refused, 0u);
  EXPECT_LE((*s)->stats().open, 8);
  o.max_connections_per_peer = 256;
  o.max_connections = 8;  // The same with the cap in all.
  auto t = HttpServer::Start(o, MetricsRoute());
  ASSERT_TRUE(t.ok()) << t.status();
  SlowClients slow_too((*t)->port(), {{Slow::kSilent, 20}}, std::chrono::hours(1));
  ASSERT_TRUE(PlainScraped((*t)->port()));
  EXPECT_GE((*t)->stats().evicted, 13u);
}

TEST(HttpServerSlowClients, TricklingAndSilentConnectionsAreClosedAtTheDeadline) {
  HttpServerOptions o;
  o.request_timeout_ms = 1000;
  auto s = HttpServer::Start(o, MetricsRoute());
  ASSERT_TRUE(s.ok()) << s.status();
  const int fd = ConnectLoopback((*s)->port());
  const int silent = ConnectLoopback((*s)->port());
  ASSERT_GE(fd, 0);
  ASSERT_GE(silent, 0);
  // A byte every 100 ms: a per-read timeout would never fire, only a deadline on the head.
  const std::string head = "GET /metrics HTTP/1.1\r\nX-Slow: ";
  bool closed = false;
  const Clock::time_point end = Clock::now() + std::chrono::seconds(10);
  for (size_t i = 0; !closed && Clock::now() < end; ++i) {
    const char byte = i < head.size() ? head[i] : 'a';
    closed = ::send(fd, &byte, 1, MSG_NOSIGNAL) != 1 || PeerClosed(fd, milliseconds(100));
  }
  ::close(fd);
  EXPECT_TRUE(closed) << "the server kept a trickling request head open for 10 s";
  bool silent_closed = false;
  while (!silent_closed && Clock::now() < end)
    silent_closed = PeerClosed(silent, milliseconds(100));
  ::close(silent);
  EXPECT_TRUE(silent_closed);
  EXPECT_EQ((*s)->stats().timed_out, 2u);
}

// Sends `req` on a new connection and reads until the server closes (bounded): what it sent.
std::string Exchange(int port, const std::string& req, bool* closed) {
  const int fd = ConnectLoopback(port);
  if (fd < 0) return "";
  size_t off = 0;
  while (off < req.size()) {
    const ssize_t n = ::send(fd, req.data() + off, req.size() - off, MSG_NOSIGNAL);
    if (n <= 0) break;  // Closed already: refused.
    off += static_cast<size_t>(n);
  }
  std::string got;
  *closed = false;
  const Clock::time_point end = Clock::now() + std::chrono::seconds(10);
  while (!*closed && Clock::now() < end) *closed = PeerClosed(fd, milliseconds(100), &got);
  ::close(fd);
  return got;
}

std::string PaddedRequest(int pad_lines) {
  std::string req = "GET /metrics HTTP/1.1\r\nHost: x\r\n";
  for (int i = 0; i < pad_lines; ++i) {
    req += "X-Pad-" + std::to_string(i) + ": " + std::string(1000, 'a') + "\r\n";
  }
  return req + "\r\n";
}

TEST(HttpServerSlowClients, OversizeHeadIsRefused) {
  HttpServerOptions o;
  auto s = HttpServer::Start(o, MetricsRoute());
  ASSERT_TRUE(s.ok()) << s.status();
  bool closed = false;
  std::string got = Exchange((*s)->port(), PaddedRequest(64), &closed);  // 64 KiB.
  EXPECT_TRUE(closed);
  EXPECT_TRUE(got.empty() || got.rfind("HTTP/1.1 431", 0) == 0) << got.substr(0, 200);
  EXPECT_EQ((*s)->stats().oversize, 1u);
  got = Exchange((*s)->port(), PaddedRequest(15), &closed);  // Under the 16 KiB cap.
  EXPECT_TRUE(closed);
  EXPECT_EQ(got.rfind("HTTP/1.1 200", 0), 0u) << got.substr(0, 200);
}

// A handler sees the server's counters as it starts (what /metrics appends): after one
// connection closed for an oversize head, the scrape's own connection is the second accepted,
// the only one open and the only complete request head.
TEST(HttpServerMetrics, AHandlerSeesTheServersCounters) {
  HttpServerOptions o;
  auto s = HttpServer::Start(
      o, {{"/metrics", [](const HttpRequestInfo& r) {
             return HttpResponse{200, "text/plain; version=0.0.4", HttpServerMetricsText(r.server)};
           }}});
  ASSERT_TRUE(s.ok()) << s.status();
  bool closed = false;
  (void)Exchange((*s)->port(), PaddedRequest(64), &closed);
  ASSERT_TRUE(closed);
  const std::string got = Exchange((*s)->port(), PaddedRequest(0), &closed);
  ASSERT_EQ(got.rfind("HTTP/1.1 200", 0), 0u) << got.substr(0, 200);
  const std::string body = got.substr(got.find("\r\n\r\n") + 4);
  for (const char* line : {"rmarl_http_connections_accepted_total 2\n",
                           "rmarl_http_connections_open 1\n", "rmarl_http_requests_total 1\n",
                           "rmarl_http_connections_closed_total{cause=\"oversize\"} 1\n",
                           "rmarl_http_connections_closed_total{cause=\"head_timeout\"} 0\n",
                           "rmarl_http_tls_reloads_total{result=\"failed\"} 0\n",
                           "# TYPE rmarl_http_connections_closed_total counter\n"}) {
    EXPECT_NE(body.find(line), std::string::npos) << "no line " << line << " in:\n" << body;
  }
  // One HELP and TYPE per family, whatever the number of its samples.
  size_t types = 0;
  for (size_t at = body.find("# TYPE "); at != std::string::npos; at = body.find("# TYPE ", at + 1))
    ++types;
  EXPECT_EQ(types, 5u) << body;
}

TEST(HttpServer, ParsesTheQueryAnswersHeadAndRefusesOtherMethods) {
  const HttpHandler echo = [](const HttpRequestInfo& r) {
    std::string body = r.path;
    for (const auto& [k, v] : r.params) body += " " + k + "=" + v;
    return HttpResponse{200, "text/plain", body};
  };
  auto s = HttpServer::Start(HttpServerOptions{}, {{"/p", echo}});
  ASSERT_TRUE(s.ok()) << s.status();
  bool closed = false;
  const std::string get = Exchange(
      (*s)->port(), "GET /p?a=1&b=x%20y&b=last+one&empty&%2F=%zz HTTP/1.1\r\n\r\n", &closed);
  EXPECT_EQ(get.rfind("HTTP/1.1 200 OK\r\n", 0), 0u) << get;
  EXPECT_NE(get.find("\r\n\r\n/p /=%zz a=1 b=last one empty="), std::string::npos) << get;
  httplib::ClientImpl c("127.0.0.1", (*s)->port());
  auto head = c.Head("/p");
  ASSERT_TRUE(head);
  EXPECT_EQ(head->status, 200);
  EXPECT_EQ(head->body, "");
  EXPECT_EQ(head->get_header_value("Content-Length"), "2");
  auto post = c.Post("/p", "x", "text/plain");
  ASSERT_TRUE(post);
  EXPECT_EQ(post->status, 405);
  EXPECT_EQ(Exchange((*s)->port(), "GET /p HTTP/2.0\r\n\r\n", &closed).rfind("HTTP/1.1 505", 0),
            0u);
  EXPECT_EQ(Exchange((*s)->port(), "GET\r\n\r\n", &closed).rfind("HTTP/1.1 400", 0), 0u);
}

TEST(HttpWire, FindsTheHeadEndWhenReadByteByByte) {
  for (const std::string head : {"GET / HTTP/1.1\r\nA: b\r\n\r\n", "GET / HTTP/1.0\n\n"}) {
    const std::string data = head + "body";
    size_t scanned = 0;
    for (size_t n = 1; n <= data.size(); ++n) {
      const size_t len = RequestHeadLength(absl::string_view(data).substr(0, n), scanned);
      scanned = n;
      EXPECT_EQ(len, n < head.size() ? 0 : head.size()) << head << " after " << n << " bytes";
      if (len != 0) break;
    }
  }
  RequestHead h;
  EXPECT_EQ(ParseRequestHead("GET /a%2Fb?x=%41 HTTP/1.1\r\nauthorization:  Bearer t \r\n"
                             "Authorization: Bearer second\r\n\r\n",
                             &h),
            0);
  EXPECT_EQ(h.path, "/a/b");
  EXPECT_EQ(h.params.at("x"), "A");
  EXPECT_EQ(h.authorization, "Bearer t");  // The first, trimmed.
  EXPECT_EQ(ParseRequestHead("GET http://host:1/m?q=1 HTTP/1.1\r\n\r\n", &h), 0);
  EXPECT_EQ(h.path, "/m");
  EXPECT_EQ(ParseRequestHead("GET / HTTP/1.1\r\n folded\r\n\r\n", &h), 400);
  EXPECT_EQ(ParseRequestHead("GET / HTTP/1.1\r\nNo colon\r\n\r\n", &h), 400);
}

// The CN of the certificate the server presents to a new connection ("" if none).
std::string PresentedCommonName(int port) {
  const int fd = ConnectLoopback(port);
  if (fd < 0) return "";
  timeval tv{5, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
  SSL_CTX* ctx = SSL_CTX_new(TLS_client_method());
  SSL* ssl = SSL_new(ctx);
  SSL_set_fd(ssl, fd);
  std::string cn;
  if (SSL_connect(ssl) == 1) {
    if (X509* cert = SSL_get1_peer_certificate(ssl); cert != nullptr) {
      char buf[256] = {0};
      X509_NAME_get_text_by_NID(X509_get_subject_name(cert), NID_commonName, buf, sizeof(buf) - 1);
      cn = buf;
      X509_free(cert);
    }
  }
  SSL_free(ssl);
  SSL_CTX_free(ctx);
  ::close(fd);
  return cn;
}

TEST(HttpServerTlsReload, NewConnectionsGetTheRotatedCertificateAndABrokenOneIsIgnored) {
  const rmarl::testing::Pem ca = rmarl::testing::MakeCa("test-ca");
  const rmarl::testing::Pem b = rmarl::testing::MakeLeaf(ca, "learner-b");
  HttpServerOptions o =
      OptionalCertTls("http_server_reload", ca, rmarl::testing::MakeLeaf(ca, "learner-a"));
  o.authorize = TokenOnly;
  o.reload_interval_s = 1;
  auto s = HttpServer::Start(o, MetricsRoute());
  ASSERT_TRUE(s.ok()) << s.status();
  const int port = (*s)->port();
  ASSERT_EQ(PresentedCommonName(port), "learner-a");
  auto https_scraped = [&] {
    httplib::SSLClient c("localhost", port);
    c.set_ca_cert_path(o.tls_ca.c_str());
    return Scraped(c);
  };

  // A broken replacement: seen (counted once), and A still serves.
  rmarl::testing::WriteFile(o.tls_cert, "-----BEGIN CERTIFICATE-----\nnot base64\n");
  const Clock::time_point seen = Clock::now() + std::chrono::seconds(15);
  while (Clock::now() < seen && (*s)->stats().tls_reload_failed == 0) {
    std::this_thread::sleep_for(milliseconds(50));  // Pacing a bounded poll of the counter.
  }
  ASSERT_EQ((*s)->stats().tls_reload_failed, 1u);
  EXPECT_EQ(PresentedCommonName(port), "learner-a");
  EXPECT_TRUE(https_scraped());
  EXPECT_EQ((*s)->stats().tls_reloads, 0u);

  // B, key and certificate: new connections get it (the pair may be seen half written first).
  rmarl::testing::WriteFile(o.tls_key, b.key);
  rmarl::testing::WriteFile(o.tls_cert, b.cert);
  std::string cn;
  const Clock::time_point end = Clock::now() + std::chrono::seconds(15);
  while (Clock::now() < end && (cn = PresentedCommonName(port)) != "learner-b") {
    std::this_thread::sleep_for(milliseconds(100));  // Pacing the probes, not a wait for a state.
  }
  EXPECT_EQ(cn, "learner-b");
  EXPECT_GE((*s)->stats().tls_reloads, 1u);
  EXPECT_TRUE(https_scraped());
}

}  // namespace
}  // namespace rmarl::obs
