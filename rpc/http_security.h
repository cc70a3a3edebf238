// The HTTP port's security, from the same SecurityConfig and Authorizer as the RPC ports:
// plaintext on loopback; elsewhere HTTPS with security.tls_cert/tls_key (client certificates
// checked against tls_ca when presented) unless allow_insecure_remote; never off loopback
// without authentication unless allow_unauthenticated. Every request but `public_paths` needs
// a caller of role monitor or admin (bearer token or certificate name), else 401 or 403.
#ifndef RMARL_RPC_HTTP_SECURITY_H_
#define RMARL_RPC_HTTP_SECURITY_H_

#include <set>
#include <string>

#include "absl/status/statusor.h"
#include "obs/http_server.h"
#include "rmarl/v1/config.pb.h"
#include "rpc/security.h"

namespace rmarl {

// `flag` names the listen address in errors (e.g. "--http_listen"). `auth` must outlive the
// server.
absl::StatusOr<obs::HttpServerOptions> HttpServerOptionsFor(const v1::SecurityConfig& security,
                                                            const std::string& listen,
                                                            const std::string& flag,
                                                            const Authorizer* auth,
                                                            std::set<std::string> public_paths = {});

}  // namespace rmarl

#endif  // RMARL_RPC_HTTP_SECURITY_H_
