#include "core/models/networks.h"

#include <cmath>

namespace rmarl::models {

MlpImpl::MlpImpl(const MlpOptions& options) : options_(options) {
  fc1_ = register_module("fc1", torch::nn::Linear(options.in, options.hidden));
  fc2_ = register_module("fc2", torch::nn::Linear(options.hidden, options.hidden));
  out_ = register_module("out", torch::nn::Linear(options.hidden, options.out));
  if (options.init == Init::kGlorotUniform) {
    torch::NoGradGuard no_grad;
    for (torch::nn::Linear* layer : {&fc1_, &fc2_, &out_}) {
      torch::nn::init::xavier_uniform_((*layer)->weight);
      torch::nn::init::zeros_((*layer)->bias);
    }
  }
}

torch::Tensor MlpImpl::forward(const torch::Tensor& x) {
  return out_(torch::relu(fc2_(torch::relu(fc1_(x)))));
}

Mlp MakeActor(int64_t obs_dim, int64_t hidden, Init init, int64_t action_dim) {
  return Mlp(MlpOptions{obs_dim, hidden, action_dim, init});
}

Mlp MakeCentralized(int64_t joint_dim, int64_t hidden, Init init) {
  return Mlp(MlpOptions{joint_dim, hidden, 1, init});
}

void CopyParameters(const torch::nn::Module& from, torch::nn::Module& to) {
  torch::NoGradGuard no_grad;
  const auto source = from.named_parameters();
  for (auto& p : to.named_parameters()) p.value().copy_(source[p.key()]);
}

void SoftUpdate(const torch::nn::Module& online, torch::nn::Module& target, double tau) {
  torch::NoGradGuard no_grad;
  const auto source = online.named_parameters();
  for (auto& p : target.named_parameters()) {
    p.value().mul_(1.0 - tau).add_(source[p.key()], tau);
  }
}

void ClipGradPerTensor(torch::nn::Module& module, double max_norm) {
  torch::NoGradGuard no_grad;
  for (auto& p : module.parameters()) {
    torch::Tensor g = p.mutable_grad();
    if (!g.defined()) continue;
    const double norm = g.norm().item<double>();
    if (norm > max_norm) g.mul_(max_norm / norm);
  }
}

void ClipGradGlobalNorm(torch::nn::Module& module, double max_norm) {
  torch::nn::utils::clip_grad_norm_(module.parameters(), max_norm);
}

}  // namespace rmarl::models
