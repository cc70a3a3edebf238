// Maddpg: MADDPG exactly as openai/maddpg updates it (shared/algorithms.md §1.4–§2).
//
// Per update round, for each agent i in index order: critic target with the target actors'
// Gumbel-softmax next actions and the target critic; one Adam step on the critic (gradients
// clipped per tensor); the actor loss -mean Q_i(x, a_1..ã_i..a_N) + actor_reg * mean(z_i^2)
// with ã_i a fresh Gumbel sample of the agent's own logits and the other actions from the
// replay batch, against the critic just updated; one Adam step on the actor; then soft
// updates of the target actor and target critic. Agent j > i therefore sees agent i's target
// actor already moved in this round, as in the reference. Not thread-safe.
#ifndef RMARL_LEARNER_MADDPG_H_
#define RMARL_LEARNER_MADDPG_H_

#include <ATen/core/Generator.h>
#include <torch/nn.h>
#include <torch/optim.h>

#include <memory>
#include <vector>

#include "absl/status/statusor.h"
#include "core/models/gumbel.h"
#include "core/models/networks.h"
#include "learner/algorithm.h"
#include "rmarl/v1/config.pb.h"

namespace rmarl::learner {

struct MaddpgOptions {
  std::vector<int64_t> obs_dims;  // Per agent, in agent order.
  int64_t action_dim = 5;
  double lr_actor = 1e-2;
  double lr_critic = 1e-2;
  double gamma = 0.95;
  double tau = 0.01;
  int64_t hidden = 64;
  double grad_clip_norm = 0.5;
  bool per_tensor_clip = true;  // false: one global norm per network.
  double actor_reg = 1e-3;
  bool target_init_copy = false;            // openai-tf: targets are initialized independently.
  bool train_with_softmax_actions = false;  // robust-marl-pytorch: deterministic softmax.
  models::Init init = models::Init::kGlorotUniform;
  uint64_t seed = 1;
  models::NoiseSource noise;  // Overrides the seeded Gumbel noise (tests); not checkpointed.

  // The options a config implies for agents with these observation dims.
  static MaddpgOptions FromConfig(const v1::AlgorithmConfig& config, std::vector<int64_t> obs_dims,
                                  uint64_t seed);
  absl::Status Validate() const;
};

class Maddpg final : public Algorithm {
 public:
  static absl::StatusOr<std::unique_ptr<Maddpg>> Create(MaddpgOptions options);

  UpdateStats Update(absl::Span<const Batch> batches) override;
  void ExportPolicies(models::NamedTensors* out) const override;
  absl::Status Save(const std::string& path) const override;
  absl::Status Load(const std::string& path) override;
  int64_t updates() const override { return updates_; }

  int num_agents() const { return static_cast<int>(agents_.size()); }
  models::Mlp& actor(int i) { return agents_[i].actor; }
  models::Mlp& critic(int i) { return agents_[i].critic; }
  models::Mlp& target_actor(int i) { return agents_[i].target_actor; }
  models::Mlp& target_critic(int i) { return agents_[i].target_critic; }

 private:
  struct Agent {
    models::Mlp actor{nullptr}, critic{nullptr}, target_actor{nullptr}, target_critic{nullptr};
    std::unique_ptr<torch::optim::Adam> actor_opt, critic_opt;
  };

  explicit Maddpg(MaddpgOptions options);
  static std::vector<Agent> BuildAgents(const MaddpgOptions& options);
  torch::Tensor Act(models::Mlp& net, const torch::Tensor& obs, torch::Tensor* logits = nullptr);
  void UpdateAgent(int i, const Batch& batch, UpdateStats* stats);
  void Clip(torch::nn::Module& net) const;

  MaddpgOptions options_;
  std::vector<Agent> agents_;
  at::Generator generator_;
  models::NoiseSource noise_;
  int64_t updates_ = 0;
};

}  // namespace rmarl::learner

#endif  // RMARL_LEARNER_MADDPG_H_
