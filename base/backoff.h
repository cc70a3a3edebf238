// Exponential backoff with full jitter for reconnect loops (actors, learner, clients).
// Attempt k waits a uniform time in [0, min(max, initial * 2^k)], so that many clients that
// lost the same server do not come back in lock-step. Not thread-safe; one per loop.
#ifndef RMARL_BASE_BACKOFF_H_
#define RMARL_BASE_BACKOFF_H_

#include <algorithm>
#include <cstdint>

#include "absl/random/random.h"
#include "absl/time/time.h"

namespace rmarl {

class Backoff {
 public:
  explicit Backoff(absl::Duration initial = absl::Milliseconds(50),
                   absl::Duration max = absl::Seconds(5))
      : initial_(initial), max_(max) {}

  // The wait before the next attempt; grows until Reset().
  absl::Duration Next() {
    const absl::Duration cap = std::min(max_, initial_ * (int64_t{1} << std::min(attempt_, 20)));
    ++attempt_;
    return absl::Nanoseconds(absl::Uniform<int64_t>(bitgen_, 0, absl::ToInt64Nanoseconds(cap) + 1));
  }
  // After a success.
  void Reset() { attempt_ = 0; }
  int attempts() const { return attempt_; }

 private:
  absl::Duration initial_, max_;
  int attempt_ = 0;
  absl::BitGen bitgen_;
};

}  // namespace rmarl

#endif  // RMARL_BASE_BACKOFF_H_
