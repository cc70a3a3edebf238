#include "replay/rate_limiter.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"

namespace rmarl::replay {

absl::Status RateLimiterOptions::Validate() const {
  if (!(samples_per_insert > 0) || !std::isfinite(samples_per_insert)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "rate_limiter.samples_per_insert: must be finite and > 0, got ", samples_per_insert));
  }
  if (min_size_to_sample < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("rate_limiter.min_size_to_sample: must be >= 1, got ", min_size_to_sample));
  }
  if (!(error_buffer >= 0) || !std::isfinite(error_buffer)) {
    return absl::InvalidArgumentError(
        absl::StrCat("rate_limiter.error_buffer: must be finite and >= 0, got ", error_buffer));
  }
  return absl::OkStatus();
}

RateLimiter::RateLimiter(const RateLimiterOptions& options) : options_(options) {
  const double offset = options.samples_per_insert * options.min_size_to_sample;
  min_diff_ = offset - options.error_buffer;
  max_diff_ = offset + options.error_buffer;
}

bool RateLimiter::CanInsert(int64_t n, int64_t table_size) const {
  if (table_size + n <= options_.min_size_to_sample) return true;
  const double after = static_cast<double>(inserts_ + n) * options_.samples_per_insert - samples_;
  return after <= max_diff_;
}

bool RateLimiter::CanSample(int64_t n, int64_t table_size) const {
  if (table_size < std::max(options_.min_size_to_sample, n)) return false;
  const double after = static_cast<double>(inserts_) * options_.samples_per_insert -
                       static_cast<double>(samples_ + n);
  return after >= min_diff_;
}

}  // namespace rmarl::replay
