#include "envs/reward_uncertainty.h"

#include <cmath>

#include "absl/strings/str_cat.h"

namespace rmarl::envs {

absl::Status RewardUncertaintyOptions::Validate() const {
  if (!(lambda >= 0.0) || !std::isfinite(lambda)) {
    return absl::InvalidArgumentError(
        absl::StrCat("reward_uncertainty.lambda: must be finite and >= 0, got ", lambda));
  }
  if (!(kappa > 0.0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("reward_uncertainty.kappa: must be > 0, got ", kappa));
  }
  return absl::OkStatus();
}

double RewardUncertainty::SampleTruncatedNormal(Rng& rng) const {
  for (;;) {
    const double z = rng.Normal();
    if (std::abs(z) < options_.kappa) return z;
  }
}

void RewardUncertainty::Apply(const double* reward, double* noisy, int n, Rng& rng) const {
  if (options_.lambda == 0.0) {
    for (int i = 0; i < n; ++i) noisy[i] = reward[i];
    return;
  }
  for (int i = 0; i < n; ++i) noisy[i] = reward[i] + options_.lambda * SampleTruncatedNormal(rng);
}

}  // namespace rmarl::envs
