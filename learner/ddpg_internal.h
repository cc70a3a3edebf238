// Internal to the MultiAgentDdpg files (the core, the rules, the checkpoint): the joint
// critic input, and an agent's buffers for its autograd-free steps. Not for other callers.
#ifndef RMARL_LEARNER_DDPG_INTERNAL_H_
#define RMARL_LEARNER_DDPG_INTERNAL_H_

#include <torch/torch.h>

#include <cstring>
#include <vector>

#include "learner/batch.h"
#include "models/dense.h"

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

// concat(parts, dim 1) of [rows x d_k] float32 tensors into a reused row-major buffer; returns
// its row stride (sum of the d_k).
inline int64_t JointInto(const std::vector<torch::Tensor>& parts, int64_t rows,
                         std::vector<float>* out) {
  std::vector<const float*> src;
  std::vector<int64_t> widths;
  int64_t width = 0;
  for (const torch::Tensor& t : parts) {
    TORCH_CHECK(t.dim() == 2 && t.size(0) == rows && t.is_contiguous(),
                "JointInto: a part is not a contiguous [", rows, ", d] matrix");
    src.push_back(t.data_ptr<float>());
    widths.push_back(t.size(1));
    width += t.size(1);
  }
  out->resize(rows * width);
  float* dst = out->data();
  for (int64_t r = 0; r < rows; ++r) {
    for (size_t k = 0; k < src.size(); ++k) {
      std::memcpy(dst, src[k] + r * widths[k], widths[k] * sizeof(float));
      dst += widths[k];
    }
  }
  return width;
}

// One agent's reused buffers for its autograd-free critic and actor steps (the tapes of its
// passes, the joint inputs, the losses' gradients). Each agent's tasks of a round touch only
// their own agent's.
struct AgentWork {
  models::MlpTape target, critic, actor;
  std::vector<float> next_joint, joint, q, q2, grad_q, grad_action, grad_logits;
};

}  // namespace rmarl::learner::ddpg_internal

#endif  // RMARL_LEARNER_DDPG_INTERNAL_H_
