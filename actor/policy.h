// Policy: the actor's LibTorch side, inference only. One actor network per agent (the same
// Mlp the learner trains, core/models), a batched forward for K envs per agent per step and
// exploration: Gumbel-softmax samples for categorical actions (MADDPG's soft categorical
// actions, one softmax per action part: the env gets the sampled vector), clipped Gaussian
// noise around the squashed output for continuous ones. Weights load whole or not at all. Not thread-safe: the actor's loop owns it.
// The header keeps torch out (pimpl): actor code that includes it builds without LibTorch.
#ifndef RMARL_ACTOR_POLICY_H_
#define RMARL_ACTOR_POLICY_H_

#include <cstdint>
#include <memory>
#include <vector>

#include "absl/status/status.h"
#include "absl/types/span.h"
#include "rmarl/v1/learner.pb.h"

namespace rmarl::actor {

struct PolicyOptions {
  std::vector<int64_t> obs_dims;  // Per agent.
  // Per agent, its action's categorical parts' widths; empty: one part of 5 for every agent.
  std::vector<std::vector<int64_t>> action_parts;
  // Per agent, whether its action is a CONTINUOUS box (sigmoid squash, Gaussian exploration
  // clipped to [0, 1]; models/action_head.h); empty: every agent categorical.
  std::vector<bool> continuous;
  int64_t hidden = 64;
  bool glorot_init = true;  // openai-tf; false: PyTorch's Linear defaults.
  uint64_t seed = 1;        // Initial weights (before the learner's) and exploration noise.
  // Explore: Gumbel-softmax samples and noisy boxes; false: the softmax of the logits and the
  // plain squash (deterministic).
  bool explore = true;
  double noise_scale = 0.1;  // Box exploration's sigma (set_noise_scale changes it).
};

// Sigma of the box exploration after `env_steps` env steps (ExplorationConfig's schedule).
double ExplorationSigma(const v1::ExplorationConfig& exploration, int64_t env_steps);

class Policy {
 public:
  explicit Policy(const PolicyOptions& options);
  ~Policy();

  // Loads "agent<i>.policy.*" for every agent; InvalidArgument naming the tensor if any is
  // missing or of another shape (the policy is unchanged then).
  absl::Status Load(const v1::Weights& weights);
  uint64_t version() const { return version_; }

  // actions[i] (k x action_dim_i, row-major) from obs[i] (k x obs_dims[i]).
  void Act(const std::vector<absl::Span<const float>>& obs, int64_t k,
           std::vector<std::vector<float>>* actions);

  // The box exploration's sigma from now on (the actor follows the config's schedule).
  void set_noise_scale(double sigma);
  double noise_scale() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  uint64_t version_ = 0;
};

}  // namespace rmarl::actor

#endif  // RMARL_ACTOR_POLICY_H_
