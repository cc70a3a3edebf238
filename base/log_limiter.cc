#include "base/log_limiter.h"

#include "absl/strings/match.h"

namespace rmarl {

bool LogLimiter::Allow(absl::string_view key, absl::Time now, int64_t* suppressed) {
  absl::MutexLock lock(&mu_);
  if (keys_.size() >= max_keys_ && !keys_.contains(key)) {
    // Full: forget the windows that are over; if none is, everyone new shares one bucket.
    absl::erase_if(keys_, [&](const auto& kv) { return now - kv.second.start >= window_; });
    if (keys_.size() >= max_keys_) key = "(other peers)";
  }
  Window& w = keys_[key];
  if (w.logged == 0 || now - w.start >= window_) {
    w.start = now;
    w.logged = 0;
  }
  if (w.logged >= lines_) {
    ++w.held;
    ++suppressed_total_;
    return false;
  }
  ++w.logged;
  *suppressed = w.held;
  w.held = 0;
  return true;
}

int64_t LogLimiter::suppressed_total() const {
  absl::MutexLock lock(&mu_);
  return suppressed_total_;
}

std::string PeerHost(absl::string_view peer) {
  const size_t colon = peer.rfind(':');
  const size_t bracket = peer.rfind(']');
  const bool v4 = absl::StartsWith(peer, "ipv4:");
  // "ipv4:A.B.C.D:port" and "ipv6:[...]:port" end in a port; unix:path has none.
  if (colon != absl::string_view::npos &&
      ((v4 && colon > 5) || (bracket != absl::string_view::npos && colon == bracket + 1))) {
    return std::string(peer.substr(0, colon));
  }
  return std::string(peer);
}

}  // namespace rmarl
