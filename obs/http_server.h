// HttpServer: a small HTTP(S) server (Debian's cpp-httplib) for /metrics, the dashboard and
// its JSON, on its own port beside a gRPC server. Routes are exact paths answered by
// handlers on the server's worker threads. With tls_cert and tls_key it serves HTTPS, and
// with tls_ca as well it requires client certificates signed by that CA (the cluster's
// mutual TLS). Every request first goes through `authorize` (bearer token, certificate
// name): it answers 401 or 403 without calling the handler. Thread-safe.
#ifndef RMARL_OBS_HTTP_SERVER_H_
#define RMARL_OBS_HTTP_SERVER_H_

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <thread>

#include "absl/status/statusor.h"

namespace httplib {
class Server;
}

namespace rmarl::obs {

struct HttpRequestInfo {
  std::string path;
  std::string authorization;  // The Authorization header ("" if none).
  std::string peer_common_name;  // The client certificate's CN under mutual TLS, else "".
  std::map<std::string, std::string> params;  // The query string's parameters (the last of each).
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
};

class HttpServer {
 public:
  static absl::StatusOr<std::unique_ptr<HttpServer>> Start(
      HttpServerOptions options, std::map<std::string, HttpHandler> routes);
  ~HttpServer();  // Stops and joins.
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  int port() const { return port_; }
  bool tls() const { return tls_; }

 private:
  HttpServer() = default;
  std::unique_ptr<httplib::Server> server_;
  std::thread thread_;
  int port_ = 0;
  bool tls_ = false;
};

}  // namespace rmarl::obs

#endif  // RMARL_OBS_HTTP_SERVER_H_
