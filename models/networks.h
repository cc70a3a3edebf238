// The networks of MADDPG, M3DDPG and R-MADDPG, defined once for actor and learner.
//
// Every network is a 2-hidden-layer ReLU MLP (64 units in openai/maddpg's mlp_model and in the
// R-MADDPG lineage's NatureActor): the actor maps
// obs_i to 5 logits; the critic and the nature map concat(all obs, all actions) to a scalar
// (a quantile critic, algorithm.critic_quantiles, to N values: MlpOptions::out).
// Initialization follows the preset: Glorot-uniform weights and zero biases (TensorFlow's
// fully_connected defaults, openai-tf) or PyTorch's Linear defaults (robust-marl-pytorch).
// Modules are not thread-safe; one thread trains them, copies serve other threads.
//
// An Mlp keeps all its parameters as views into one contiguous float buffer, and their
// gradients as views into another, so that the optimizer step, gradient clipping and the
// target networks' Polyak update are single passes over a few thousand floats instead of a
// LibTorch op per tensor (see NOTES.md, learner speed). Parameters must therefore only be
// changed in place (copy_, ImportWeights); never assign or set_ them.
#ifndef RMARL_MODELS_NETWORKS_H_
#define RMARL_MODELS_NETWORKS_H_

#include <torch/nn.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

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
  // Float32 [batch, in] -> [batch, out]; one fused autograd node (see networks.cc).
  torch::Tensor forward(const torch::Tensor& x);
  // The same through LibTorch's Linear and ReLU modules, op by op (tests compare the two).
  torch::Tensor ReferenceForward(const torch::Tensor& x);
  const MlpOptions& options() const { return options_; }

  // Every parameter, in parameters() order, back to back; and the gradients likewise.
  const torch::Tensor& flat() const { return flat_; }
  const torch::Tensor& flat_grad() const { return flat_grad_; }
  // End offsets (in floats) of each parameter inside flat().
  const std::vector<int64_t>& ends() const { return ends_; }
  // Zeroes the gradients; the next backward accumulates into the flat buffer.
  void ZeroGrad() { flat_grad_.zero_(); }

 private:
  void Flatten();

  MlpOptions options_;
  torch::Tensor flat_, flat_grad_;
  std::vector<int64_t> ends_;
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

// The same, in one pass over the flat buffers.
void SoftUpdate(const MlpImpl& online, MlpImpl& target, double tau);

// Rescales each parameter's gradient whose own L2 norm exceeds max_norm to norm max_norm
// (TensorFlow's clip_by_norm per variable, as openai/maddpg does).
void ClipGradPerTensor(torch::nn::Module& module, double max_norm);
void ClipGradPerTensor(MlpImpl& net, double max_norm);

// PyTorch's clip_grad_norm_ over all of the module's parameters together.
void ClipGradGlobalNorm(torch::nn::Module& module, double max_norm);
void ClipGradGlobalNorm(MlpImpl& net, double max_norm);

// Adam (Kingma & Ba; the update of torch.optim.Adam without weight decay or amsgrad) over an
// Mlp's flat buffers: one fused pass per step. State: the step count and both moments.
class FlatAdam {
 public:
  FlatAdam(Mlp net, double lr, double beta1 = 0.9, double beta2 = 0.999, double eps = 1e-8);
  void Step();
  int64_t steps() const { return step_; }
  // The state for checkpoints: moments m and v, and the step count, as tensors.
  std::vector<std::pair<std::string, torch::Tensor>> State() const;
  // Restores State(); false if a tensor is missing or of another size (nothing is changed).
  bool SetState(const std::vector<std::pair<std::string, torch::Tensor>>& state);

 private:
  Mlp net_;
  double lr_, beta1_, beta2_, eps_;
  torch::Tensor m_, v_;
  int64_t step_ = 0;
};

}  // namespace rmarl::models

#endif  // RMARL_MODELS_NETWORKS_H_
