#include "rpc/http_security.h"

#include <utility>

#include "absl/strings/str_cat.h"

namespace rmarl {

absl::StatusOr<obs::HttpServerOptions> HttpServerOptionsFor(const v1::SecurityConfig& security,
                                                            const std::string& listen,
                                                            const std::string& flag,
                                                            const Authorizer* auth,
                                                            std::set<std::string> public_paths) {
  obs::HttpServerOptions o;
  o.listen = listen;
  o.reload_interval_s = security.reload_interval_s() > 0 ? security.reload_interval_s() : 10;
  if (absl::Status st = CheckServerAuthentication(security, listen, flag); !st.ok()) return st;
  if (!IsLoopbackAddress(listen)) {
    if (security.tls_cert().empty() && !security.allow_insecure_remote()) {
      return absl::FailedPreconditionError(absl::StrCat(
          flag, " ", listen, ": not a loopback address and no TLS (security.tls_cert): "
          "/metrics and the dashboard would be open to the network. Give a certificate, or "
          "--allow_insecure_remote"));
    }
    o.tls_cert = security.tls_cert();
    o.tls_key = security.tls_key();
    o.tls_ca = security.tls_ca();
    o.require_client_cert = false;  // A bearer token may stand in (browsers, Prometheus).
  }
  o.authorize = [auth, paths = std::move(public_paths)](const obs::HttpRequestInfo& r) {
    if (paths.count(r.path) > 0) return 200;
    // Everything this port serves is read only: the monitor role (Prometheus, browsers)
    // suffices, and admin may too.
    const absl::StatusOr<Caller> c = auth->CheckOptionalCertificate(
        r.authorization, r.peer_common_name, Roles(Role::kMonitor), absl::StrCat("GET ", r.path),
        absl::StrCat("http:", r.peer));
    if (c.ok()) return 200;
    return absl::IsPermissionDenied(c.status()) ? 403 : 401;
  };
  return o;
}

}  // namespace rmarl
