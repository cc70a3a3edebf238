// The networks of MADDPG, M3DDPG and R-MADDPG, defined once for actor and learner.
//
// Every network is a 2-hidden-layer ReLU MLP (shared/algorithms.md §1.3, §4.2): the actor maps
// obs_i to 5 logits; the critic and the nature map concat(all obs, all actions) to a scalar.
// Initialization follows the preset: Glorot-uniform weights and zero biases (TensorFlow's
// fully_connected defaults, openai-tf) or PyTorch's Linear defaults (robust-marl-pytorch).
// Modules are not thread-safe; one thread trains them, copies serve other threads.
#ifndef RMARL_CORE_MODELS_NETWORKS_H_
#define RMARL_CORE_MODELS_NETWORKS_H_

#include <torch/nn.h>

#include <cstdint>

namespace rmarl::models {

enum class Init { kGlorotUniform, kTorchDefault };

struct MlpOptions {
  int64_t in = 0;
  int64_t hidden = 64;
  int64_t out = 1;
  Init init = Init::kGlorotUniform;
};

class MlpImpl : public torch::nn::Module {
 public:
  explicit MlpImpl(const MlpOptions& options);
  torch::Tensor forward(const torch::Tensor& x);
  const MlpOptions& options() const { return options_; }

 private:
  MlpOptions options_;
  torch::nn::Linear fc1_{nullptr}, fc2_{nullptr}, out_{nullptr};
};
TORCH_MODULE(Mlp);

// obs_dim -> 5 logits.
Mlp MakeActor(int64_t obs_dim, int64_t hidden, Init init, int64_t action_dim = 5);
// sum(obs) + sum(actions) -> 1 (critic, nature heads).
Mlp MakeCentralized(int64_t joint_dim, int64_t hidden, Init init);

// Copies every parameter of `from` into `to` (same architecture).
void CopyParameters(const torch::nn::Module& from, torch::nn::Module& to);

// target <- (1 - tau) * target + tau * online, parameter by parameter (paired by name).
void SoftUpdate(const torch::nn::Module& online, torch::nn::Module& target, double tau);

// Rescales each parameter's gradient whose own L2 norm exceeds max_norm to norm max_norm
// (TensorFlow's clip_by_norm per variable, as openai/maddpg does).
void ClipGradPerTensor(torch::nn::Module& module, double max_norm);

// PyTorch's clip_grad_norm_ over all of the module's parameters together.
void ClipGradGlobalNorm(torch::nn::Module& module, double max_norm);

}  // namespace rmarl::models

#endif  // RMARL_CORE_MODELS_NETWORKS_H_
