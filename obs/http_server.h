// HttpServer: a small HTTP/1.1 server for /metrics, the dashboard and its JSON, on its own port
// beside a gRPC server. Routes are exact paths (GET and HEAD; other methods 405, other paths
// 404) answered by handlers on the server's worker threads. With tls_cert and tls_key it serves
// HTTPS (re-reading the files every reload_interval_s, so a rotated certificate needs no
// restart), and with tls_ca as well it checks client certificates against that CA (the
// cluster's mutual TLS). Every request first goes through `authorize` (bearer token,
// certificate name): it answers 401 or 403 without calling the handler. Thread-safe.
//
// Slow clients hold no worker: one I/O thread (poll over nonblocking sockets) accepts, does the
// TLS handshakes, reads request heads against a deadline and a size cap and writes responses;
// the workers see complete requests only. Connections are capped in all and per peer address;
// at a cap a newcomer closes the connection that has waited longest without a complete request,
// so a flood of idle connections, even from the scraper's own address, cannot keep a scrape
// out. One request per connection (Connection: close).
#ifndef RMARL_OBS_HTTP_SERVER_H_
#define RMARL_OBS_HTTP_SERVER_H_

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>

#include "absl/status/statusor.h"

namespace rmarl::obs {

// Counts since Start, for tests and metrics.
struct HttpServerStats {
  uint64_t accepted = 0;
  uint64_t requests = 0;         // Complete request heads (answered, whatever the status).
  uint64_t timed_out = 0;        // Closed at request_timeout_ms without a complete head.
  uint64_t write_timed_out = 0;  // Closed at write_timeout_ms with a response unsent.
  uint64_t evicted = 0;          // Closed to make room for a new connection at a cap.
  uint64_t refused = 0;          // New connections closed at a cap with nothing to evict.
  uint64_t oversize = 0;         // Heads over max_header_bytes.
  uint64_t tls_handshake_failed = 0;
  uint64_t tls_reloads = 0;        // Changed certificate files now in use.
  uint64_t tls_reload_failed = 0;  // Changed files that did not load (the old ones serve).
  int64_t open = 0;                // Connections open now.
};

struct HttpRequestInfo {
  std::string path;
  std::string authorization;     // The Authorization header ("" if none).
  std::string peer_common_name;  // The client certificate's CN under mutual TLS, else "".
  std::map<std::string, std::string> params;  // The query string's parameters (the last of each).
  std::string peer;  // The client's address (no port): what refusal logs are limited by.
  HttpServerStats server;  // The serving server's counters as the handler starts (/metrics).
};

struct HttpResponse {
  int status = 200;
  std::string content_type = "text/plain; charset=utf-8";
  std::string body;
};

using HttpHandler = std::function<HttpResponse(const HttpRequestInfo&)>;

struct HttpServerOptions {
  std::string listen = "127.0.0.1:0";  // HOST:PORT; port 0: any free port (see port()).
  std::string tls_cert, tls_key, tls_ca;
  // With tls_ca: a client certificate, when presented, must be signed by it; when this is
  // set, one must be presented (else a token alone may authorize the request).
  bool require_client_cert = true;
  // 200 lets the request through; 401 or 403 is answered as is. Empty: everyone may read.
  std::function<int(const HttpRequestInfo&)> authorize;

  // Anyone who can connect can hold a connection without a credential (it is authorized only
  // once its request is complete), so what a connection may hold is bounded here.
  // The TLS handshake and the whole request head must arrive within this of the accept: a
  // deadline, not a timeout per read that each trickled byte would reset.
  int request_timeout_ms = 5000;
  size_t max_header_bytes = 16 * 1024;  // A longer head is answered 431.
  int write_timeout_ms = 30000;         // For a whole response, to a client that reads slowly.
  // Open connections, in all and from one address. Idle ones cost a socket and a few KiB, so
  // the caps are high; reaching one closes the connection that has waited longest without a
  // complete request rather than refusing the new one.
  int max_connections = 512;
  int max_connections_per_peer = 256;
  int workers = 4;  // Threads that run authorize and the handlers.
  // HTTPS: the files are re-read this often; new connections get changed files that load,
  // changed files that do not are logged once and the old certificate kept. <= 0: never.
  int reload_interval_s = 10;
};

// The counters of `s` in Prometheus text (rmarl_http_*: connections accepted, open and closed
// by cause, requests, certificate reloads), to append to a /metrics body.
std::string HttpServerMetricsText(const HttpServerStats& s);

class HttpServer {
 public:
  static absl::StatusOr<std::unique_ptr<HttpServer>> Start(
      HttpServerOptions options, std::map<std::string, HttpHandler> routes);
  ~HttpServer();  // Stops and joins (a handler that runs is let finish).
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  int port() const { return port_; }
  bool tls() const { return tls_; }
  HttpServerStats stats() const;

 private:
  class Impl;
  HttpServer() = default;
  std::unique_ptr<Impl> impl_;
  int port_ = 0;
  bool tls_ = false;
};

}  // namespace rmarl::obs

#endif  // RMARL_OBS_HTTP_SERVER_H_
