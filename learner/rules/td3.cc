// TD3's remedies (Fujimoto et al. 2018; MATD3, Ackermann et al. 2019) beyond the twin critics'
// minimum, which the shared critic target takes (multi_agent_ddpg.cc): target-policy
// smoothing and the delayed actor and target updates.
#include <torch/torch.h>

#include "learner/multi_agent_ddpg.h"

namespace rmarl::learner {

bool MultiAgentDdpg::ActorRound() const { return (updates_ + 1) % options_.policy_delay == 0; }

// a'_j <- clip(a'_j + clip(sigma z, -c, c), 0, 1), z ~ N(0, 1) elementwise, for every agent j's
// target action in agent i's critic target, each agent's draws in agent order. A categorical
// agent's noise goes on its Gumbel-softmax vector (what the critic reads), not on its logits:
// TD3 smooths the action the target critic is evaluated at, and on the logits the noise
// would be squeezed by the softmax by an amount that depends on the logits. The result is
// clipped to [0, 1] coordinate by coordinate, the range of every action coordinate the critic
// is trained on (softmax outputs and box actions alike), and not renormalized onto the
// simplex, which would rescale the noise row by row.
void MultiAgentDdpg::SmoothTargetActions(int i, std::vector<torch::Tensor>* next_actions) {
  if (!(options_.target_smoothing_sigma > 0)) return;
  at::Generator& generator = pool_ ? agents_[i].generator : generator_;
  const double sigma = options_.target_smoothing_sigma, clip = options_.target_smoothing_clip;
  for (torch::Tensor& a : *next_actions) {
    const torch::Tensor z = options_.smoothing_noise
                                ? options_.smoothing_noise(a.sizes())
                                : torch::randn(a.sizes(), generator, a.options());
    TORCH_CHECK(z.sizes() == a.sizes() && z.scalar_type() == torch::kFloat32,
                "SmoothTargetActions: noise of shape ", z.sizes(), " for actions of shape ",
                a.sizes());
    a = (a + (z * sigma).clamp(-clip, clip)).clamp(0.0, 1.0).contiguous();
  }
}

}  // namespace rmarl::learner
