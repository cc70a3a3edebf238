#include "obs/http_server.h"

#include <openssl/ssl.h>
#include <openssl/x509.h>

#include <chrono>
#include <utility>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "httplib.h"

namespace rmarl::obs {
namespace {

std::string PeerCommonName(const httplib::Request& req) {
  if (req.ssl == nullptr) return "";
  X509* cert = SSL_get_peer_certificate(req.ssl);
  if (cert == nullptr) return "";
  char cn[256] = {0};
  X509_NAME_get_text_by_NID(X509_get_subject_name(cert), NID_commonName, cn, sizeof(cn) - 1);
  X509_free(cert);
  return cn;
}

}  // namespace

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
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  std::unique_ptr<HttpServer> s(new HttpServer());
  const bool tls = !options.tls_cert.empty() || !options.tls_key.empty();
  if (tls) {
    if (options.tls_cert.empty() || options.tls_key.empty())
      return absl::InvalidArgumentError("http: TLS needs both a certificate and its key");
    const std::string cert = options.tls_cert, key = options.tls_key, ca = options.tls_ca;
    const bool require = options.require_client_cert;
    auto ssl = std::make_unique<httplib::SSLServer>([cert, key, ca, require](SSL_CTX& ctx) {
      SSL_CTX_set_min_proto_version(&ctx, TLS1_2_VERSION);
      if (SSL_CTX_use_certificate_chain_file(&ctx, cert.c_str()) != 1 ||
          SSL_CTX_use_PrivateKey_file(&ctx, key.c_str(), SSL_FILETYPE_PEM) != 1 ||
          SSL_CTX_check_private_key(&ctx) != 1)
        return false;
      if (!ca.empty()) {
        if (SSL_CTX_load_verify_locations(&ctx, ca.c_str(), nullptr) != 1) return false;
        SSL_CTX_set_verify(&ctx, SSL_VERIFY_PEER | (require ? SSL_VERIFY_FAIL_IF_NO_PEER_CERT : 0),
                           nullptr);
      }
      return true;
    });
    if (!ssl->is_valid()) {
      return absl::InvalidArgumentError(absl::StrCat("http: cannot load TLS certificate ",
                                                     options.tls_cert, ", key ", options.tls_key,
                                                     options.tls_ca.empty() ? "" : " or CA ",
                                                     options.tls_ca));
    }
    s->server_ = std::move(ssl);
  } else {
    s->server_ = std::make_unique<httplib::Server>();
  }
  s->tls_ = tls;
  auto authorize = options.authorize;
  for (auto& [path, handler] : routes) {
    s->server_->Get(path, [authorize, h = handler](const httplib::Request& req,
                                                   httplib::Response& res) {
      HttpRequestInfo info{req.path, req.get_header_value("Authorization"), PeerCommonName(req),
                           {}};
      for (const auto& [key, value] : req.params) info.params[key] = value;
      if (authorize) {
        const int code = authorize(info);
        if (code != 200) {
          res.status = code;
          if (code == 401) res.set_header("WWW-Authenticate", "Bearer");
          res.set_content(code == 401 ? "unauthenticated\n" : "permission denied\n", "text/plain");
          return;
        }
      }
      HttpResponse r = h(info);
      res.status = r.status;
      res.set_header("Cache-Control", "no-store");
      res.set_content(std::move(r.body), r.content_type.c_str());
    });
  }
  s->port_ = port == 0 ? s->server_->bind_to_any_port(host) : (s->server_->bind_to_port(host, port) ? port : -1);
  if (s->port_ <= 0)
    return absl::UnavailableError(absl::StrCat("http: cannot listen on ", options.listen));
  httplib::Server* raw = s->server_.get();
  s->thread_ = std::thread([raw] { raw->listen_after_bind(); });
  return s;
}

HttpServer::~HttpServer() {
  // stop() is a no-op until the listen loop runs: wait for it (bounded) so join returns.
  for (int i = 0; server_ != nullptr && !server_->is_running() && i < 500; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (server_ != nullptr) server_->stop();
  if (thread_.joinable()) thread_.join();
}

}  // namespace rmarl::obs
