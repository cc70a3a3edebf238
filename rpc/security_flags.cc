#include "rpc/security_flags.h"

#include <string>

#include "absl/flags/flag.h"

ABSL_FLAG(std::string, tls_cert, "", "PEM certificate this process presents (config security.tls_cert)");
ABSL_FLAG(std::string, tls_key, "", "PEM private key of --tls_cert (config security.tls_key)");
ABSL_FLAG(std::string, tls_ca, "",
          "PEM CA: clients verify servers with it; a server given it requires client "
          "certificates it signed (config security.tls_ca)");
ABSL_FLAG(std::string, token_file, "",
          "File holding this process's bearer token, role.name.secret (config "
          "security.token_file)");
ABSL_FLAG(std::string, tokens_file, "",
          "Server: accepted tokens, 'role name sha256' per line (config security.tokens_file)");
ABSL_FLAG(bool, allow_insecure_remote, false,
          "Server: listen off loopback without TLS anyway (config "
          "security.allow_insecure_remote)");

ABSL_FLAG(bool, allow_unauthenticated, false,
          "Server: listen off loopback with no authentication (no --tokens_file and no mutual "
          "TLS): every caller that reaches the port is admin (config "
          "security.allow_unauthenticated)");

namespace rmarl {

void ApplySecurityFlags(v1::SecurityConfig* s) {
  if (!absl::GetFlag(FLAGS_tls_cert).empty()) s->set_tls_cert(absl::GetFlag(FLAGS_tls_cert));
  if (!absl::GetFlag(FLAGS_tls_key).empty()) s->set_tls_key(absl::GetFlag(FLAGS_tls_key));
  if (!absl::GetFlag(FLAGS_tls_ca).empty()) s->set_tls_ca(absl::GetFlag(FLAGS_tls_ca));
  if (!absl::GetFlag(FLAGS_token_file).empty()) {
    s->set_token_file(absl::GetFlag(FLAGS_token_file));
  }
  if (!absl::GetFlag(FLAGS_tokens_file).empty()) {
    s->set_tokens_file(absl::GetFlag(FLAGS_tokens_file));
  }
  if (absl::GetFlag(FLAGS_allow_insecure_remote)) s->set_allow_insecure_remote(true);
  if (absl::GetFlag(FLAGS_allow_unauthenticated)) s->set_allow_unauthenticated(true);
}

}  // namespace rmarl
