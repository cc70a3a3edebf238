// M3DDPG's rule (Li et al. 2019): the other agents' actions moved a small step along the
// gradient that lowers agent i's Q, in its critic target and (unless the reference's quirks
// are kept) in its actor loss.
#include <torch/autograd.h>
#include <torch/torch.h>

#include "learner/ddpg_internal.h"
#include "learner/multi_agent_ddpg.h"

namespace rmarl::learner {

using ddpg_internal::Joint;
using ddpg_internal::Cat;

double MultiAgentDdpg::Rate(int i, int j, bool critic_target) const {
  if (i == j) return 0.0;
  if (options_.m3ddpg_reference_quirks && critic_target) return options_.m3ddpg_adv_eps;
  const bool opponent =
      !options_.adversary.empty() && options_.adversary[i] != options_.adversary[j];
  return opponent ? options_.m3ddpg_adv_eps : options_.m3ddpg_adv_eps_s;
}

std::vector<torch::Tensor> MultiAgentDdpg::Perturb(int i, models::Mlp& q,
                                                   const std::vector<torch::Tensor>& obs,
                                                   std::vector<torch::Tensor> actions,
                                                   bool critic_target) {
  const int n = num_agents();
  std::vector<torch::Tensor> leaves, wrt;
  for (int j = 0; j < n; ++j) {
    leaves.push_back(actions[j].detach().requires_grad_(j != i));
    if (j != i) wrt.push_back(leaves.back());
  }
  if (wrt.empty()) return actions;
  const torch::Tensor lowered = -q->forward(Joint(obs, leaves)).mean();
  const std::vector<torch::Tensor> grads = torch::autograd::grad({lowered}, wrt);
  for (int j = 0, k = 0; j < n; ++j) {
    if (j == i) continue;
    const torch::Tensor& g = grads[k++];
    const torch::Tensor unit = g / torch::sqrt(torch::clamp_min(g.pow(2).sum(1, true), 1e-12));
    actions[j] = actions[j] + Rate(i, j, critic_target) * unit.detach();
  }
  return actions;
}

std::vector<torch::Tensor> MultiAgentDdpg::CriticTargetActions(
    int i, const std::vector<torch::Tensor>& next_obs, std::vector<torch::Tensor> next_actions) {
  if (agents_[i].rule != Rule::kM3ddpg) return next_actions;
  return Perturb(i, agents_[i].target_critic, next_obs, std::move(next_actions),
                 /*critic_target=*/true);
}

std::vector<torch::Tensor> MultiAgentDdpg::ActorLossActions(int i,
                                                            const std::vector<torch::Tensor>& obs,
                                                            std::vector<torch::Tensor> actions) {
  if (agents_[i].rule != Rule::kM3ddpg || options_.m3ddpg_reference_quirks) return actions;
  return Perturb(i, agents_[i].critic, obs, std::move(actions), /*critic_target=*/false);
}

}  // namespace rmarl::learner
