// Internal to the MultiAgentDdpg files (the core, the rules, the checkpoint): the joint
// critic input and a guard that freezes a network's weights. Not for other callers.
#ifndef RMARL_LEARNER_DDPG_INTERNAL_H_
#define RMARL_LEARNER_DDPG_INTERNAL_H_

#include <torch/torch.h>

#include <vector>

#include "learner/batch.h"

namespace rmarl::learner::ddpg_internal {

inline torch::Tensor Cat(const std::vector<torch::Tensor>& parts) {
  return torch::cat(parts, /*dim=*/1);
}

// concat(o_1..o_N, a_1..a_N): the input of the critics and of the natures.
inline torch::Tensor Joint(const std::vector<torch::Tensor>& obs,
                           const std::vector<torch::Tensor>& actions) {
  std::vector<torch::Tensor> parts = obs;
  parts.insert(parts.end(), actions.begin(), actions.end());
  return Cat(parts);
}

// The same at a batch's own observations and replay actions.
inline torch::Tensor Joint(const Batch& b) {
  std::vector<torch::Tensor> obs, actions;
  for (const AgentBatch& a : b.agents) {
    obs.push_back(a.obs);
    actions.push_back(a.action);
  }
  return Joint(obs, actions);
}

// Turns off weight gradients of a network while another's loss back-propagates through it.
class FrozenWeights {
 public:
  explicit FrozenWeights(torch::nn::Module& net) : params_(net.parameters()) {
    for (auto& p : params_) p.requires_grad_(false);
  }
  ~FrozenWeights() {
    for (auto& p : params_) p.requires_grad_(true);
  }

 private:
  std::vector<torch::Tensor> params_;
};

}  // namespace rmarl::learner::ddpg_internal

#endif  // RMARL_LEARNER_DDPG_INTERNAL_H_
