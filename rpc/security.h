// Transport security and per-role authorization for every server and client.
//
// Roles: actor (Insert, WatchWeights, ReportEpisodes; the replay schema), learner (Sample,
// UpdatePriorities, Info), monitor (read only: GetStatus, Info, /metrics, /api/status and the
// dashboard) and admin (everything). A caller proves its role by
//   - a bearer token "role.name.secret" (the `authorization: Bearer ...` header), checked
//     against the server's tokens file, which holds only SHA-256 digests; and/or
//   - under mutual TLS, its client certificate's common name: "role" or "role-name",
//     signed by the cluster CA.
// When both are present they must name the same role, and a certificate's own name
// ("role-name") wins over any token's: a token naming someone else is refused, and a shared
// token cannot unbind it. An actor with its own name may only use the actor id
// StableActorId(name), so one actor cannot write as another. With neither tokens nor mutual
// TLS configured, every caller is admin: the plaintext loopback default, refused off loopback
// unless security.allow_unauthenticated says so.
#ifndef RMARL_RPC_SECURITY_H_
#define RMARL_RPC_SECURITY_H_

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "base/log_limiter.h"
#include "grpcpp/security/credentials.h"
#include "grpcpp/security/server_credentials.h"
#include "grpcpp/server_context.h"
#include "grpcpp/support/client_interceptor.h"
#include "rmarl/v1/config.pb.h"

namespace rmarl {

enum class Role : uint8_t { kActor = 1, kLearner = 2, kAdmin = 4, kMonitor = 8 };
using RoleSet = uint8_t;  // Or of Roles; admin is always allowed.
template <typename... R>
constexpr RoleSet Roles(R... roles) {
  return static_cast<RoleSet>((0 | ... | static_cast<RoleSet>(roles)));
}

absl::string_view RoleName(Role role);
// "actor", "learner", "admin", "monitor"; anything else is an error.
absl::StatusOr<Role> ParseRole(absl::string_view name);

// A parsed bearer token: "<role>.<name>.<secret>", name [A-Za-z0-9_-]{1,64}, secret at
// least 32 hex digits. The name says who holds it (shown in logs and status); the token
// itself is never logged. A token named as its role ("actor.actor.<secret>") is shared by
// every holder of the role (replicas that cannot get one each): it proves the role only, and
// binds no actor id, so any holder may write as any actor. scripts/make-certs.sh issues one
// only when asked (--shared_actor_token); a server accepts it only if its tokens file lists it.
struct Token {
  Role role;
  std::string name;
  std::string text;  // The whole token.
  bool shared() const;
};
absl::StatusOr<Token> ParseToken(absl::string_view text);
// Lowercase hex SHA-256 of `bytes`: the tokens file's form of a token (64 characters); empty
// if the digest could not be computed (OpenSSL failed).
std::string Sha256Hex(absl::string_view bytes);
// Whether two such digests are the same token's: both the full 64 characters and equal,
// compared in constant time. Never true for an empty or short digest.
bool SameTokenDigest(absl::string_view a, absl::string_view b);

// What a client sends: TLS when tls_ca is set (the server verified against it, cert+key as
// the client certificate when given), and a bearer token on every call when it has one.
struct ClientSecurity {
  std::string tls_cert, tls_key, tls_ca;
  std::optional<Token> token;
  int reload_interval_s = 10;
  bool tls() const { return !tls_ca.empty(); }
};

// Reads and checks the files of `config` (the token file's content, that the PEM files
// exist and hold PEM). Errors name the field: "security.token_file: ...".
absl::StatusOr<ClientSecurity> ClientSecurityFrom(const v1::SecurityConfig& config);

// Channel credentials (TLS with a file watcher, so rotated files are picked up, or plaintext).
std::shared_ptr<grpc::ChannelCredentials> ChannelCredentialsFor(const ClientSecurity& security);
// The interceptor that sends the token ("authorization: Bearer ..."), none without one. An
// interceptor, not call credentials, so that tokens work on plaintext loopback too.
std::vector<std::unique_ptr<grpc::experimental::ClientInterceptorFactoryInterface>>
TokenInterceptors(const ClientSecurity& security);

// `status` of a failed call, with a hint when it looks like a transport security mismatch
// (UNAVAILABLE after a closed socket or a failed handshake): what this client spoke, and
// what to check. Other statuses are returned as they are.
absl::Status WithTransportHint(absl::Status status, const ClientSecurity& security);

// True for 127.0.0.0/8, ::1, localhost and unix: addresses ("host:port" or "[v6]:port").
bool IsLoopbackAddress(absl::string_view address);

// Whether a server with `config` authenticates its callers (a tokens file, or mutual TLS:
// tls_cert and tls_ca). Without, every caller is admin.
bool AuthenticatesCallers(const v1::SecurityConfig& config);
// FAILED_PRECONDITION, naming `flag` and the address, when a server would listen off
// loopback without authenticating its callers and security.allow_unauthenticated is not set;
// with it, a warning that names the risk is logged once per call.
absl::Status CheckServerAuthentication(const v1::SecurityConfig& config,
                                       absl::string_view listen, absl::string_view flag);
// FAILED_PRECONDITION when a client would send its bearer token in the clear: a token, no
// TLS (security.tls_ca), and an address that is not loopback. MakeChannel refuses such a
// channel (its calls fail with this error, the token unsent); binaries check it at start.
absl::Status CheckTokenTransport(absl::string_view address, const ClientSecurity& security);

// Server credentials for listening on `listen`: TLS when tls_cert is set (mutual when tls_ca
// is set too), re-read every reload_interval_s. Refuses plaintext off loopback unless
// allow_insecure_remote, and without authentication (CheckServerAuthentication), and checks
// that the files exist and hold PEM.
absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> ServerCredentialsFor(
    const v1::SecurityConfig& config, absl::string_view listen);

// One line for the startup log: "mutual TLS, tokens (reloaded every 10 s)", "plaintext, open".
std::string SecuritySummary(const v1::SecurityConfig& config);

// The caller of one RPC.
struct Caller {
  Role role = Role::kAdmin;
  std::string name;  // Token or certificate name; "" in open mode.
  // Whether the name belongs to one holder (so its actor id is bound to it): a token or a
  // certificate "role-name"; not a shared credential that names only the role.
  bool bound = false;
};

// The key of `caller`'s per-caller stream caps: its name when bound to one holder, else its
// name at the peer's host (a shared credential, one key per machine); empty (no cap) for
// admin and in open mode, where every caller is admin.
std::string StreamKey(const Caller& caller, absl::string_view peer);

// Checks every call against the roles its method allows. Thread-safe.
class Authorizer {
 public:
  // Loads security.tokens_file (lines "role name sha256", '#' comments). Mutual TLS is on
  // when tls_cert and tls_ca are both set.
  static absl::StatusOr<std::unique_ptr<Authorizer>> Create(const v1::SecurityConfig& config);
  // Open mode: every caller is admin.
  Authorizer() = default;

  // The caller, or UNAUTHENTICATED (no or unknown credential) / PERMISSION_DENIED (a role
  // that `allowed` does not include, or token and certificate disagree). Failures are counted
  // and logged with the method, peer and credential name, never the token; the log lines are
  // limited per peer host (5 a minute, then a count of those held back).
  absl::StatusOr<Caller> Check(const grpc::ServerContext& context, RoleSet allowed,
                               absl::string_view method) const;
  // Same, for handlers that may be called directly (no context): open mode lets a null
  // context through, otherwise it is UNAUTHENTICATED.
  absl::StatusOr<Caller> Check(const grpc::ServerContext* context, RoleSet allowed,
                               absl::string_view method) const;
  // Same, from the raw header and certificate name (for direct handler calls and tests).
  absl::StatusOr<Caller> CheckCredentials(absl::string_view authorization,
                                          absl::string_view cert_common_name, RoleSet allowed,
                                          absl::string_view method,
                                          absl::string_view peer = "") const;
  // For a transport that may carry no client certificate (the HTTP port: plaintext on
  // loopback, or HTTPS where the certificate is optional): a presented certificate is
  // checked as above; without one the bearer token alone decides (UNAUTHENTICATED when no
  // tokens are configured but mutual TLS is).
  absl::StatusOr<Caller> CheckOptionalCertificate(absl::string_view authorization,
                                                  absl::string_view cert_common_name,
                                                  RoleSet allowed, absl::string_view method,
                                                  absl::string_view peer = "") const;
  // PERMISSION_DENIED when `caller` is an actor bound to a name whose id is not `actor_id`.
  absl::Status CheckActorId(const Caller& caller, uint64_t actor_id,
                            absl::string_view peer = "") const;

  bool open() const { return tokens_.empty() && !mutual_tls_; }
  int64_t unauthenticated() const { return unauthenticated_.load(std::memory_order_relaxed); }
  int64_t permission_denied() const { return permission_denied_.load(std::memory_order_relaxed); }
  // Refusal log lines held back by the per-peer limit.
  int64_t refusal_logs_suppressed() const { return log_limiter_.suppressed_total(); }

 private:
  struct Entry {
    Role role;
    std::string name;
    std::string digest;  // Lowercase hex SHA-256 of the token.
  };
  absl::Status Deny(absl::StatusCode code, std::string message, absl::string_view method,
                    absl::string_view peer) const;
  absl::StatusOr<Caller> Decide(absl::string_view authorization, absl::string_view cert_common_name,
                                bool use_certificate, RoleSet allowed, absl::string_view method,
                                absl::string_view peer) const;

  std::vector<Entry> tokens_;
  bool mutual_tls_ = false;
  mutable std::atomic<int64_t> unauthenticated_{0};
  mutable std::atomic<int64_t> permission_denied_{0};
  mutable LogLimiter log_limiter_;
};

// The actor id an actor named `name` must use (base/stable_hash.h's StableActorId).
uint64_t ActorIdForName(absl::string_view name);

}  // namespace rmarl

#endif  // RMARL_RPC_SECURITY_H_
