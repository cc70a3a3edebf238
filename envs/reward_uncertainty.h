// RewardUncertainty: the paper's model error on rewards, r~ = R + lambda * z with z a standard
// normal truncated to the open interval (-kappa, kappa), drawn independently per agent and
// step. lambda = 0 is exactly the identity (no draws). Immutable; Apply takes the caller's Rng,
// so it is deterministic given that Rng's seed and thread-compatible.
#ifndef RMARL_ENVS_REWARD_UNCERTAINTY_H_
#define RMARL_ENVS_REWARD_UNCERTAINTY_H_

#include "absl/status/status.h"
#include "base/rng.h"

namespace rmarl::envs {

struct RewardUncertaintyOptions {
  double lambda = 0.0;  // Uncertainty level, >= 0.
  double kappa = 2.0;   // Truncation in standard deviations, > 0.
  // Shared-reward scenarios only: false (the default) noises the team sum once per agent;
  // true noises each agent's individual reward and shares the noisy sum, so every agent sees
  // the same r~ with N times the noise variance.
  bool noise_before_shared_sum = false;

  // InvalidArgument naming the field if lambda is negative or not finite, or kappa <= 0/NaN.
  absl::Status Validate() const;
};

class RewardUncertainty {
 public:
  // options must be valid (Validate() OK); Env checks it before constructing one.
  explicit RewardUncertainty(const RewardUncertaintyOptions& options) : options_(options) {}

  const RewardUncertaintyOptions& options() const { return options_; }

  // z ~ N(0, 1) conditioned on |z| < kappa (rejection sampling; P(accept) = 0.954 at kappa 2).
  double SampleTruncatedNormal(Rng& rng) const;

  // noisy[i] = reward[i] + lambda * z_i for i < n (in place allowed).
  void Apply(const double* reward, double* noisy, int n, Rng& rng) const;

 private:
  RewardUncertaintyOptions options_;
};

}  // namespace rmarl::envs

#endif  // RMARL_ENVS_REWARD_UNCERTAINTY_H_
