#include "rpc/security.h"

#include <openssl/crypto.h>
#include <openssl/evp.h>

#include <algorithm>
#include <fstream>
#include <sstream>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "base/client_text.h"
#include "base/logging.h"
#include "base/stable_hash.h"
#include "grpc/grpc_security_constants.h"
#include "grpcpp/security/tls_certificate_provider.h"
#include "grpcpp/security/tls_credentials_options.h"

namespace rmarl {
namespace {

absl::StatusOr<std::string> ReadSmallFile(const std::string& path, absl::string_view field) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::InvalidArgumentError(absl::StrCat(field, ": cannot read '", path, "'"));
  std::ostringstream text;
  text << in.rdbuf();
  std::string bytes = text.str();
  if (bytes.size() > (1 << 20)) {
    return absl::InvalidArgumentError(absl::StrCat(field, ": '", path, "' is over 1 MiB"));
  }
  return bytes;
}

// That `path` holds a PEM block of `kind` ("CERTIFICATE", "PRIVATE KEY").
absl::Status CheckPem(const std::string& path, absl::string_view field, absl::string_view kind) {
  absl::StatusOr<std::string> text = ReadSmallFile(path, field);
  if (!text.ok()) return text.status();
  if (!absl::StrContains(*text, "-----BEGIN ") || !absl::StrContains(*text, kind)) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ": '", path, "' holds no PEM ", kind));
  }
  return absl::OkStatus();
}

bool IsNameChar(char c) { return absl::ascii_isalnum(c) || c == '-' || c == '_'; }

int ReloadInterval(const v1::SecurityConfig& c) {
  return c.reload_interval_s() > 0 ? c.reload_interval_s() : 10;
}

// Adds the bearer token to every call's initial metadata.
class TokenInterceptor final : public grpc::experimental::Interceptor {
 public:
  explicit TokenInterceptor(const std::string* header) : header_(header) {}
  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(
            grpc::experimental::InterceptionHookPoints::PRE_SEND_INITIAL_METADATA)) {
      methods->GetSendInitialMetadata()->insert({"authorization", *header_});
    }
    methods->Proceed();
  }

 private:
  const std::string* header_;
};

class TokenInterceptorFactory final
    : public grpc::experimental::ClientInterceptorFactoryInterface {
 public:
  explicit TokenInterceptorFactory(std::string header) : header_(std::move(header)) {}
  grpc::experimental::Interceptor* CreateClientInterceptor(
      grpc::experimental::ClientRpcInfo*) override {
    return new TokenInterceptor(&header_);
  }

 private:
  const std::string header_;
};

}  // namespace

absl::string_view RoleName(Role role) {
  switch (role) {
    case Role::kActor:
      return "actor";
    case Role::kLearner:
      return "learner";
    case Role::kAdmin:
      return "admin";
    case Role::kMonitor:
      return "monitor";
  }
  return "?";
}

bool Token::shared() const { return name == RoleName(role); }

absl::StatusOr<Role> ParseRole(absl::string_view name) {
  if (name == "actor") return Role::kActor;
  if (name == "learner") return Role::kLearner;
  if (name == "admin") return Role::kAdmin;
  if (name == "monitor") return Role::kMonitor;
  return absl::InvalidArgumentError(absl::StrCat("unknown role '", ClientText(name),
                                                 "' (actor, learner, admin or monitor)"));
}

absl::StatusOr<Token> ParseToken(absl::string_view text) {
  std::vector<absl::string_view> parts = absl::StrSplit(text, '.');
  if (parts.size() != 3) {
    return absl::InvalidArgumentError("not an rmarl token (role.name.secret)");
  }
  absl::StatusOr<Role> role = ParseRole(parts[0]);
  if (!role.ok()) return absl::InvalidArgumentError(absl::StrCat("token: ", role.status().message()));
  const absl::string_view name = parts[1];
  if (name.empty() || name.size() > 64 ||
      !std::all_of(name.begin(), name.end(), IsNameChar)) {
    return absl::InvalidArgumentError("token: the name must be 1-64 of [A-Za-z0-9_-]");
  }
  const absl::string_view secret = parts[2];
  if (secret.size() < 32 || secret.size() > 256 ||
      !std::all_of(secret.begin(), secret.end(), [](char c) { return absl::ascii_isxdigit(c); })) {
    return absl::InvalidArgumentError("token: the secret must be 32-256 hex digits");
  }
  return Token{*role, std::string(name), std::string(text)};
}

bool SameTokenDigest(absl::string_view a, absl::string_view b) {
  constexpr size_t kHexDigest = 64;
  return a.size() == kHexDigest && b.size() == kHexDigest &&
         CRYPTO_memcmp(a.data(), b.data(), kHexDigest) == 0;
}

std::string Sha256Hex(absl::string_view bytes) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  if (EVP_Digest(bytes.data(), bytes.size(), digest, &length, EVP_sha256(), nullptr) != 1 ||
      length != 32) {
    return "";  // Matches nothing (SameTokenDigest).
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string hex;
  hex.reserve(2 * length);
  for (unsigned int i = 0; i < length; ++i) {
    hex.push_back(kHex[digest[i] >> 4]);
    hex.push_back(kHex[digest[i] & 15]);
  }
  return hex;
}

uint64_t ActorIdForName(absl::string_view name) {
  return StableActorId(std::string_view(name.data(), name.size()));
}

absl::StatusOr<ClientSecurity> ClientSecurityFrom(const v1::SecurityConfig& c) {
  ClientSecurity s;
  s.tls_cert = c.tls_cert();
  s.tls_key = c.tls_key();
  s.tls_ca = c.tls_ca();
  s.reload_interval_s = ReloadInterval(c);
  if (s.tls_cert.empty() != s.tls_key.empty()) {
    return absl::InvalidArgumentError(
        "security.tls_cert and security.tls_key: give both or neither");
  }
  if (!s.tls_cert.empty() && s.tls_ca.empty()) {
    return absl::InvalidArgumentError(
        "security.tls_ca: needed with security.tls_cert (a TLS client verifies the server "
        "against the CA)");
  }
  if (!s.tls_ca.empty()) {
    if (absl::Status st = CheckPem(s.tls_ca, "security.tls_ca", "CERTIFICATE"); !st.ok()) return st;
  }
  if (!s.tls_cert.empty()) {
    if (absl::Status st = CheckPem(s.tls_cert, "security.tls_cert", "CERTIFICATE"); !st.ok()) {
      return st;
    }
    if (absl::Status st = CheckPem(s.tls_key, "security.tls_key", "PRIVATE KEY"); !st.ok()) {
      return st;
    }
  }
  if (!c.token_file().empty()) {
    absl::StatusOr<std::string> text = ReadSmallFile(c.token_file(), "security.token_file");
    if (!text.ok()) return text.status();
    absl::StatusOr<Token> token = ParseToken(absl::StripAsciiWhitespace(*text));
    if (!token.ok()) {
      return absl::InvalidArgumentError(absl::StrCat("security.token_file: '", c.token_file(),
                                                     "': ", token.status().message()));
    }
    s.token = *std::move(token);
  }
  return s;
}

std::shared_ptr<grpc::ChannelCredentials> ChannelCredentialsFor(const ClientSecurity& s) {
  if (!s.tls()) return grpc::InsecureChannelCredentials();
  const unsigned interval = static_cast<unsigned>(s.reload_interval_s);
  std::shared_ptr<grpc::experimental::CertificateProviderInterface> provider =
      s.tls_cert.empty()
          ? std::make_shared<grpc::experimental::FileWatcherCertificateProvider>(s.tls_ca,
                                                                                 interval)
          : std::make_shared<grpc::experimental::FileWatcherCertificateProvider>(
                s.tls_key, s.tls_cert, s.tls_ca, interval);
  grpc::experimental::TlsChannelCredentialsOptions options;
  options.set_certificate_provider(provider);
  options.watch_root_certs();
  if (!s.tls_cert.empty()) options.watch_identity_key_cert_pairs();
  options.set_verify_server_certs(true);
  return grpc::experimental::TlsCredentials(options);
}

std::vector<std::unique_ptr<grpc::experimental::ClientInterceptorFactoryInterface>>
TokenInterceptors(const ClientSecurity& s) {
  std::vector<std::unique_ptr<grpc::experimental::ClientInterceptorFactoryInterface>> v;
  if (s.token) v.push_back(std::make_unique<TokenInterceptorFactory>("Bearer " + s.token->text));
  return v;
}

absl::Status WithTransportHint(absl::Status status, const ClientSecurity& s) {
  if (!absl::IsUnavailable(status)) return status;
  const absl::string_view m = status.message();
  std::string hint;
  if (absl::StrContains(m, "wrong version number")) {
    hint = "this client uses TLS (--tls_ca) but the server answers in plaintext";
  } else if (absl::StrContains(m, "andshake") || absl::StrContains(m, "SSL")) {
    hint = "the TLS handshake failed: check that --tls_ca signed the server's certificate, "
           "that it covers this address and has not expired, and that the server accepts "
           "this client's certificate (--tls_cert)";
  } else if (absl::StrContains(m, "Socket closed") || absl::StrContains(m, "Connection reset")) {
    hint = s.tls() ? "the server closed the connection during the TLS handshake: it refused "
                     "this client's certificate (another CA, expired, or none given)"
                   : "the server closed the connection: if it uses TLS, give --tls_ca (and "
                     "--tls_cert/--tls_key where it requires client certificates)";
  }
  if (hint.empty()) return status;
  return absl::Status(status.code(), absl::StrCat(m, " (", hint, ")"));
}

bool IsLoopbackAddress(absl::string_view address) {
  if (absl::StartsWith(address, "unix:") || absl::StartsWith(address, "unix-abstract:")) {
    return true;
  }
  absl::string_view host = address;
  if (absl::StartsWith(host, "[")) {
    const size_t end = host.find(']');
    if (end == absl::string_view::npos) return false;
    host = host.substr(1, end - 1);
  } else if (const size_t colon = host.rfind(':'); colon != absl::string_view::npos) {
    host = host.substr(0, colon);
  }
  if (host == "localhost" || host == "::1") return true;
  // 127.0.0.0/8: four decimal octets, the first 127.
  std::vector<absl::string_view> octets = absl::StrSplit(host, '.');
  if (octets.size() != 4 || octets[0] != "127") return false;
  for (absl::string_view o : octets) {
    int v = 0;
    if (o.empty() || o.size() > 3 || !absl::SimpleAtoi(o, &v) || v < 0 || v > 255) return false;
  }
  return true;
}

bool AuthenticatesCallers(const v1::SecurityConfig& c) {
  return !c.tokens_file().empty() || (!c.tls_cert().empty() && !c.tls_ca().empty());
}

absl::Status CheckServerAuthentication(const v1::SecurityConfig& c, absl::string_view listen,
                                       absl::string_view flag) {
  if (IsLoopbackAddress(listen) || AuthenticatesCallers(c)) return absl::OkStatus();
  if (!c.allow_unauthenticated()) {
    return absl::FailedPreconditionError(absl::StrCat(
        flag, ": '", listen, "' is not loopback and no caller is authenticated (no "
        "--tokens_file and no mutual TLS: --tls_ca with --tls_cert): every caller that can reach "
        "it would be admin, able to insert data, drain the sampler, checkpoint and read the run. "
        "Give --tokens_file and/or --tls_ca (scripts/make-certs.sh writes them), or "
        "--allow_unauthenticated if that is what you want"));
  }
  GetLogger("auth")->warn(
      "{} {}: listening off loopback WITHOUT authentication (--allow_unauthenticated): anyone "
      "who can reach this port is admin and can insert data, drain the sampler, checkpoint and "
      "read the run",
      std::string(flag), std::string(listen));
  return absl::OkStatus();
}

absl::Status CheckTokenTransport(absl::string_view address, const ClientSecurity& security) {
  if (!security.token || security.tls() || IsLoopbackAddress(address)) return absl::OkStatus();
  return absl::FailedPreconditionError(absl::StrCat(
      "security: the bearer token would go in the clear to '", address,
      "', which is not loopback: give --tls_ca (the cluster CA) so that the channel uses TLS, "
      "or connect over loopback"));
}

absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> ServerCredentialsFor(
    const v1::SecurityConfig& c, absl::string_view listen) {
  if (absl::Status st = CheckServerAuthentication(c, listen, "--listen"); !st.ok()) return st;
  if (c.tls_cert().empty() != c.tls_key().empty()) {
    return absl::InvalidArgumentError(
        "security.tls_cert and security.tls_key: give both or neither");
  }
  if (c.tls_cert().empty()) {
    if (!c.tls_ca().empty()) {
      return absl::InvalidArgumentError(
          "security.tls_ca: a server needs security.tls_cert and tls_key to use TLS");
    }
    if (!IsLoopbackAddress(listen) && !c.allow_insecure_remote()) {
      return absl::FailedPreconditionError(absl::StrCat(
          "--listen: '", listen,
          "' is not loopback and TLS is off: anyone who can reach it could insert data, "
          "drain the sampler or read the run's status. Give --tls_cert/--tls_key/--tls_ca "
          "(scripts/make-certs.sh writes them), or --allow_insecure_remote on a network you "
          "trust"));
    }
    return grpc::InsecureServerCredentials();
  }
  if (absl::Status st = CheckPem(c.tls_cert(), "security.tls_cert", "CERTIFICATE"); !st.ok()) {
    return st;
  }
  if (absl::Status st = CheckPem(c.tls_key(), "security.tls_key", "PRIVATE KEY"); !st.ok()) {
    return st;
  }
  const unsigned interval = static_cast<unsigned>(ReloadInterval(c));
  std::shared_ptr<grpc::experimental::CertificateProviderInterface> provider;
  if (c.tls_ca().empty()) {
    provider = std::make_shared<grpc::experimental::FileWatcherCertificateProvider>(
        c.tls_key(), c.tls_cert(), interval);
  } else {
    if (absl::Status st = CheckPem(c.tls_ca(), "security.tls_ca", "CERTIFICATE"); !st.ok()) {
      return st;
    }
    provider = std::make_shared<grpc::experimental::FileWatcherCertificateProvider>(
        c.tls_key(), c.tls_cert(), c.tls_ca(), interval);
  }
  grpc::experimental::TlsServerCredentialsOptions options(provider);
  options.watch_identity_key_cert_pairs();
  if (!c.tls_ca().empty()) {
    options.watch_root_certs();
    options.set_cert_request_type(GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY);
  } else {
    options.set_cert_request_type(GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE);
  }
  return grpc::experimental::TlsServerCredentials(options);
}

std::string SecuritySummary(const v1::SecurityConfig& c) {
  const std::string transport =
      c.tls_cert().empty() ? "plaintext"
                           : absl::StrCat(c.tls_ca().empty() ? "TLS" : "mutual TLS",
                                          " (certificates re-read every ", ReloadInterval(c), " s)");
  const bool open = c.tokens_file().empty() && (c.tls_cert().empty() || c.tls_ca().empty());
  return absl::StrCat(transport, open ? ", open to every caller"
                                      : (c.tokens_file().empty() ? ", roles by certificate"
                                                                 : ", roles by token"));
}

absl::StatusOr<std::unique_ptr<Authorizer>> Authorizer::Create(const v1::SecurityConfig& c) {
  auto a = std::make_unique<Authorizer>();
  a->mutual_tls_ = !c.tls_cert().empty() && !c.tls_ca().empty();
  if (c.tokens_file().empty()) return a;
  const std::string field = "security.tokens_file";
  absl::StatusOr<std::string> text = ReadSmallFile(c.tokens_file(), field);
  if (!text.ok()) return text.status();
  int line_no = 0;
  for (absl::string_view line : absl::StrSplit(*text, '\n')) {
    ++line_no;
    line = absl::StripAsciiWhitespace(line);
    if (line.empty() || line[0] == '#') continue;
    std::vector<absl::string_view> f = absl::StrSplit(line, ' ', absl::SkipEmpty());
    auto bad = [&](absl::string_view why) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, ": '", c.tokens_file(), "' line ", line_no, ": ", why));
    };
    if (f.size() != 3) return bad("want \"role name sha256\"");
    absl::StatusOr<Role> role = ParseRole(f[0]);
    if (!role.ok()) return bad(role.status().message());
    if (f[1].empty() || f[1].size() > 64 || !std::all_of(f[1].begin(), f[1].end(), IsNameChar)) {
      return bad("the name must be 1-64 of [A-Za-z0-9_-]");
    }
    if (f[2].size() != 64 ||
        !std::all_of(f[2].begin(), f[2].end(), [](char ch) { return absl::ascii_isxdigit(ch); })) {
      return bad("the digest must be 64 hex digits (sha256sum of the token)");
    }
    for (const Entry& e : a->tokens_) {
      if (e.name == f[1]) return bad(absl::StrCat("name '", f[1], "' appears twice"));
    }
    a->tokens_.push_back({*role, std::string(f[1]), absl::AsciiStrToLower(f[2])});
  }
  if (a->tokens_.empty()) return absl::InvalidArgumentError(absl::StrCat(
      field, ": '", c.tokens_file(), "' lists no token"));
  return a;
}

absl::Status Authorizer::Deny(absl::StatusCode code, std::string message,
                              absl::string_view method, absl::string_view peer) const {
  (code == absl::StatusCode::kUnauthenticated ? unauthenticated_ : permission_denied_)
      .fetch_add(1, std::memory_order_relaxed);
  // One caller can fail as fast as it can send: its lines are limited per host, so a flood
  // of refusals neither fills the disk nor hides other peers' lines.
  const std::string host = PeerHost(peer);
  int64_t held = 0;
  if (log_limiter_.Allow(host, absl::Now(), &held)) {
    const std::string from = peer.empty() ? "" : absl::StrCat(" from ", ClientText(peer));
    if (held > 0) {
      GetLogger("auth")->warn("{}{} refused: {} ({} more refusals from {} not logged)",
                              ClientText(method), from, message, held, ClientText(host));
    } else {
      GetLogger("auth")->warn("{}{} refused: {}", ClientText(method), from, message);
    }
  }
  return absl::Status(code, std::move(message));
}

absl::StatusOr<Caller> Authorizer::Check(const grpc::ServerContext* context, RoleSet allowed,
                                         absl::string_view method) const {
  if (open()) return Caller{};
  if (context == nullptr) return absl::UnauthenticatedError(absl::StrCat(method, ": no caller"));
  return Check(*context, allowed, method);
}

absl::StatusOr<Caller> Authorizer::Check(const grpc::ServerContext& context, RoleSet allowed,
                                         absl::string_view method) const {
  if (open()) return Caller{};
  absl::string_view authorization;
  const auto& metadata = context.client_metadata();
  if (auto it = metadata.find("authorization"); it != metadata.end()) {
    authorization = absl::string_view(it->second.data(), it->second.size());
  }
  std::string common_name;
  if (std::shared_ptr<const grpc::AuthContext> auth = context.auth_context(); auth != nullptr) {
    std::vector<grpc::string_ref> cn = auth->FindPropertyValues(GRPC_X509_CN_PROPERTY_NAME);
    if (!cn.empty()) common_name.assign(cn.front().data(), cn.front().size());
  }
  return CheckCredentials(authorization, common_name, allowed, method, context.peer());
}

absl::StatusOr<Caller> Authorizer::CheckCredentials(absl::string_view authorization,
                                                    absl::string_view cert_common_name,
                                                    RoleSet allowed, absl::string_view method,
                                                    absl::string_view peer) const {
  return Decide(authorization, cert_common_name, mutual_tls_, allowed, method, peer);
}

absl::StatusOr<Caller> Authorizer::CheckOptionalCertificate(absl::string_view authorization,
                                                            absl::string_view cert_common_name,
                                                            RoleSet allowed,
                                                            absl::string_view method,
                                                            absl::string_view peer) const {
  const bool cert = mutual_tls_ && !cert_common_name.empty();
  if (!open() && !cert && tokens_.empty()) {
    return Deny(absl::StatusCode::kUnauthenticated,
                "no client certificate, and this server has no tokens to check instead", method,
                peer);
  }
  return Decide(authorization, cert_common_name, cert, allowed, method, peer);
}

absl::StatusOr<Caller> Authorizer::Decide(absl::string_view authorization,
                                          absl::string_view cert_common_name,
                                          bool use_certificate, RoleSet allowed,
                                          absl::string_view method,
                                          absl::string_view peer) const {
  if (open()) return Caller{};
  std::optional<Caller> by_cert;
  if (use_certificate) {
    // The handshake verified the certificate against the CA; its name says the role.
    const absl::string_view role_part = cert_common_name.substr(0, cert_common_name.find('-'));
    absl::StatusOr<Role> role = ParseRole(role_part);
    if (!role.ok()) {
      return Deny(absl::StatusCode::kUnauthenticated,
                  absl::StrCat("client certificate '", ClientText(cert_common_name),
                               "' names no role (CN actor, learner, admin or monitor, or role-name)"),
                  method, peer);
    }
    by_cert = Caller{*role, std::string(cert_common_name), role_part != cert_common_name};
  }
  std::optional<Caller> by_token;
  if (!tokens_.empty()) {
    if (!absl::ConsumePrefix(&authorization, "Bearer ") || authorization.empty()) {
      return Deny(absl::StatusCode::kUnauthenticated,
                  "no bearer token (the server requires one: --token_file)", method, peer);
    }
    // Every entry is compared, in constant time, so the time says nothing about which matched.
    const std::string digest = Sha256Hex(authorization);
    const Entry* match = nullptr;
    for (const Entry& e : tokens_) {
      if (SameTokenDigest(e.digest, digest)) match = &e;
    }
    if (match == nullptr) {
      return Deny(absl::StatusCode::kUnauthenticated, "the bearer token is not one of this "
                  "server's (security.tokens_file)", method, peer);
    }
    absl::StatusOr<Token> token = ParseToken(authorization);
    if (!token.ok() || token->role != match->role || token->name != match->name) {
      return Deny(absl::StatusCode::kUnauthenticated,
                  absl::StrCat("the token of '", match->name, "' does not name its role"),
                  method, peer);
    }
    by_token = Caller{match->role, match->name, !token->shared()};
  }
  if (by_cert && by_token && by_cert->role != by_token->role) {
    return Deny(absl::StatusCode::kPermissionDenied,
                absl::StrCat("the certificate says ", RoleName(by_cert->role), " but the token '",
                             by_token->name, "' says ", RoleName(by_token->role)),
                method, peer);
  }
  // A certificate of one holder ("actor-3") names the caller: a token of another holder is
  // refused, and a shared token does not unbind it.
  if (by_cert && by_cert->bound && by_token && by_token->bound &&
      by_token->name != by_cert->name) {
    return Deny(absl::StatusCode::kPermissionDenied,
                absl::StrCat("the certificate is '", ClientText(by_cert->name),
                             "' but the token is '", by_token->name, "'"),
                method, peer);
  }
  Caller caller = (by_cert && (by_cert->bound || !by_token)) ? *by_cert : *by_token;
  if (caller.role != Role::kAdmin && (allowed & Roles(caller.role)) == 0) {
    return Deny(absl::StatusCode::kPermissionDenied,
                absl::StrCat("'", ClientText(caller.name), "' is ", RoleName(caller.role),
                             ", which may not call this method"),
                method, peer);
  }
  return caller;
}

std::string StreamKey(const Caller& caller, absl::string_view peer) {
  if (caller.role == Role::kAdmin) return "";
  if (caller.bound) return caller.name;
  return absl::StrCat(caller.name, "@", ClientText(PeerHost(peer)));
}

absl::Status Authorizer::CheckActorId(const Caller& caller, uint64_t actor_id,
                                      absl::string_view peer) const {
  if (caller.role != Role::kActor || !caller.bound) return absl::OkStatus();
  const uint64_t own = ActorIdForName(caller.name);
  if (actor_id == own) return absl::OkStatus();
  return Deny(absl::StatusCode::kPermissionDenied,
              absl::StrCat("actor_id ", actor_id, " is not the id of '", ClientText(caller.name),
                           "' (", own, "): an actor may write only under its own id"),
              "actor id check", peer);
}

}  // namespace rmarl
