// A per-key rate limit for log lines that others can trigger (refused calls, bad chunks): at
// most `lines` lines per key per `window`; what is held back is counted, and the next line
// let through for that key says how many were. Keys are bounded (`max_keys`; past it, one
// shared bucket), so a flood of new peers cannot grow memory. Thread-safe.
#ifndef RMARL_BASE_LOG_LIMITER_H_
#define RMARL_BASE_LOG_LIMITER_H_

#include <cstdint>
#include <string>

#include "absl/base/thread_annotations.h"
#include "absl/container/flat_hash_map.h"
#include "absl/strings/string_view.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"

namespace rmarl {

class LogLimiter {
 public:
  explicit LogLimiter(int lines = 5, absl::Duration window = absl::Minutes(1),
                      size_t max_keys = 4096)
      : lines_(lines), window_(window), max_keys_(max_keys) {}

  // Whether a line for `key` may be logged at `now`; when it may, *suppressed is the number
  // held back for this key since its last logged line (else it is left alone).
  bool Allow(absl::string_view key, absl::Time now, int64_t* suppressed);
  // Lines held back in total.
  int64_t suppressed_total() const;

 private:
  struct Window {
    absl::Time start;
    int logged = 0;
    int64_t held = 0;
  };
  const int lines_;
  const absl::Duration window_;
  const size_t max_keys_;
  mutable absl::Mutex mu_;
  absl::flat_hash_map<std::string, Window> keys_ ABSL_GUARDED_BY(mu_);
  int64_t suppressed_total_ ABSL_GUARDED_BY(mu_) = 0;
};

// The peer of a gRPC call ("ipv4:10.0.0.7:51234", "ipv6:[::1]:4242") without its port, so
// that new connections of one host share one key.
std::string PeerHost(absl::string_view peer);

}  // namespace rmarl

#endif  // RMARL_BASE_LOG_LIMITER_H_
