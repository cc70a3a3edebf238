// RateLimiter: Reverb's SampleToInsertRatio, counting transitions.
//
// With spi = samples_per_insert and offset = spi * min_size_to_sample, the limiter keeps
// diff = inserts * spi - samples within [offset - error_buffer, offset + error_buffer]:
//   - an insert of n is allowed while the table would hold at most min_size_to_sample rows
//     (warm-up), or if (inserts + n) * spi - samples <= max_diff;
//   - a sample of n is allowed once the table holds at least max(min_size_to_sample, n) rows
//     and inserts * spi - (samples + n) >= min_diff.
// (The second size condition is rmarl's: a batch never draws from fewer rows than its size.)
// The limiter owns no lock: it is a member of Table guarded by the table's mutex, so the
// limiter and the table change state together. Counters survive checkpoints (Restore).
#ifndef RMARL_REPLAY_RATE_LIMITER_H_
#define RMARL_REPLAY_RATE_LIMITER_H_

#include <cstdint>

#include "absl/status/status.h"

namespace rmarl::replay {

struct RateLimiterOptions {
  double samples_per_insert = 1024.0 / 100.0;
  int64_t min_size_to_sample = 25'600;
  double error_buffer = 25'600;

  // InvalidArgument naming the field for non-positive ratio, min size < 1, negative buffer.
  absl::Status Validate() const;
};

class RateLimiter {
 public:
  explicit RateLimiter(const RateLimiterOptions& options);

  bool CanInsert(int64_t n, int64_t table_size) const;
  bool CanSample(int64_t n, int64_t table_size) const;
  void Inserted(int64_t n) { inserts_ += n; }
  void Sampled(int64_t n) { samples_ += n; }
  void Restore(uint64_t inserts, uint64_t samples) {
    inserts_ = inserts;
    samples_ = samples;
  }

  const RateLimiterOptions& options() const { return options_; }
  uint64_t inserts() const { return inserts_; }
  uint64_t samples() const { return samples_; }
  double min_diff() const { return min_diff_; }
  double max_diff() const { return max_diff_; }
  double diff() const {
    return static_cast<double>(inserts_) * options_.samples_per_insert - samples_;
  }

 private:
  RateLimiterOptions options_;
  double min_diff_;
  double max_diff_;
  uint64_t inserts_ = 0;
  uint64_t samples_ = 0;
};

}  // namespace rmarl::replay

#endif  // RMARL_REPLAY_RATE_LIMITER_H_
