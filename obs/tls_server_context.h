// The HTTPS port's OpenSSL context, built from PEM files and rebuilt when they change, as the
// gRPC ports' FileWatcherCertificateProvider does, so that a rotated certificate needs no
// restart. Reload() re-reads the files: content that changed and loads replaces the context
// for new connections (open ones keep theirs: each SSL holds a reference to its SSL_CTX);
// content that does not load leaves the old context serving. TLS 1.2 at least; with a CA, a
// client certificate must be signed by it, and must be presented when require_client_cert.
// Thread-safe.
#ifndef RMARL_OBS_TLS_SERVER_CONTEXT_H_
#define RMARL_OBS_TLS_SERVER_CONTEXT_H_

#include <openssl/types.h>

#include <memory>
#include <string>
#include <utility>

#include "absl/base/thread_annotations.h"
#include "absl/status/statusor.h"
#include "absl/synchronization/mutex.h"

namespace rmarl::obs {

struct TlsFiles {
  std::string cert, key, ca;  // Paths; ca may be empty (no client certificates).
  bool require_client_cert = true;
};

class TlsServerContext {
 public:
  // Errors name the file that is missing or does not load.
  static absl::StatusOr<std::unique_ptr<TlsServerContext>> Load(TlsFiles files);
  TlsServerContext(const TlsServerContext&) = delete;
  TlsServerContext& operator=(const TlsServerContext&) = delete;

  // The context for a new connection.
  std::shared_ptr<SSL_CTX> Get() const;

  enum class Reloaded { kUnchanged, kReloaded, kFailed };
  // kFailed (with *error) the first time a content fails to load; the same content read
  // again is kUnchanged, so that a broken file is reported once per change.
  Reloaded Reload(std::string* error);

 private:
  explicit TlsServerContext(TlsFiles files) : files_(std::move(files)) {}

  const TlsFiles files_;
  absl::Mutex reload_mu_;                                // One Reload at a time.
  std::string seen_digest_ ABSL_GUARDED_BY(reload_mu_);  // Of the files last read.
  mutable absl::Mutex mu_;
  std::shared_ptr<SSL_CTX> ctx_ ABSL_GUARDED_BY(mu_);
};

}  // namespace rmarl::obs

#endif  // RMARL_OBS_TLS_SERVER_CONTEXT_H_
