#include "models/networks.h"

#include <torch/autograd.h>

#include <cmath>

#include "models/dense.h"

namespace rmarl::models {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::tensor_list;

void ReluInPlace(torch::Tensor& h) { models::ReluInPlace(h.data_ptr<float>(), h.numel()); }

void MaskInPlace(torch::Tensor& g, const torch::Tensor& h) {
  models::MaskInPlace(g.data_ptr<float>(), h.data_ptr<float>(), g.numel());
}

// The whole 2-hidden-layer ReLU MLP as one autograd node: three GEMMs forward, the hidden
// activations saved, and a hand-written backward (GEMMs and masks). Same maths as
// Linear-ReLU-Linear-ReLU-Linear through autograd, a fraction of the per-op overhead: the
// learner's networks are small enough (1024 x 69 x 64) that overhead, not FLOPs, dominated.
class MlpFunction : public torch::autograd::Function<MlpFunction> {
 public:
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& x,
                               const torch::Tensor& w1, const torch::Tensor& b1,
                               const torch::Tensor& w2, const torch::Tensor& b2,
                               const torch::Tensor& w3, const torch::Tensor& b3) {
    torch::Tensor h1 = torch::addmm(b1, x, w1.t());
    ReluInPlace(h1);
    torch::Tensor h2 = torch::addmm(b2, h1, w2.t());
    ReluInPlace(h2);
    ctx->save_for_backward({x, h1, h2, w1, w2, w3});
    return torch::addmm(b3, h2, w3.t());
  }

  static tensor_list backward(AutogradContext* ctx, tensor_list grad_out) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor &x = saved[0], &h1 = saved[1], &h2 = saved[2];
    const torch::Tensor &w1 = saved[3], &w2 = saved[4], &w3 = saved[5];
    const torch::Tensor gy = grad_out[0].contiguous();
    const bool weights =
        ctx->needs_input_grad(1) || ctx->needs_input_grad(3) || ctx->needs_input_grad(5);
    tensor_list grads(7);
    if (weights) {
      grads[5] = torch::mm(gy.t(), h2);
      grads[6] = gy.sum(0);
    }
    torch::Tensor g2 = torch::mm(gy, w3);
    MaskInPlace(g2, h2);
    if (weights) {
      grads[3] = torch::mm(g2.t(), h1);
      grads[4] = g2.sum(0);
    }
    torch::Tensor g1 = torch::mm(g2, w2);
    MaskInPlace(g1, h1);
    if (weights) {
      grads[1] = torch::mm(g1.t(), x);
      grads[2] = g1.sum(0);
    }
    if (ctx->needs_input_grad(0)) grads[0] = torch::mm(g1, w1);
    return grads;
  }
};

}  // namespace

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
  Flatten();
}

void MlpImpl::Flatten() {
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> params = parameters();
  int64_t total = 0;
  for (const torch::Tensor& p : params) total += p.numel();
  flat_ = torch::empty({total}, torch::kFloat32);
  flat_grad_ = torch::zeros({total}, torch::kFloat32);
  int64_t offset = 0;
  for (torch::Tensor& p : params) {
    torch::Tensor slot = flat_.narrow(0, offset, p.numel()).view(p.sizes());
    slot.copy_(p);
    p.set_data(slot);
    p.mutable_grad() = flat_grad_.narrow(0, offset, p.numel()).view(p.sizes());
    offset += p.numel();
    ends_.push_back(offset);
  }
}

torch::Tensor MlpImpl::forward(const torch::Tensor& x) {
  const torch::Tensor in = x.contiguous();
  if (!torch::GradMode::is_enabled()) {
    torch::Tensor h1 = torch::addmm(fc1_->bias, in, fc1_->weight.t());
    ReluInPlace(h1);
    torch::Tensor h2 = torch::addmm(fc2_->bias, h1, fc2_->weight.t());
    ReluInPlace(h2);
    return torch::addmm(out_->bias, h2, out_->weight.t());
  }
  return MlpFunction::apply(in, fc1_->weight, fc1_->bias, fc2_->weight, fc2_->bias, out_->weight,
                            out_->bias);
}

torch::Tensor MlpImpl::ReferenceForward(const torch::Tensor& x) {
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

void SoftUpdate(const MlpImpl& online, MlpImpl& target, double tau) {
  const int64_t n = online.flat().numel();
  TORCH_CHECK(target.flat().numel() == n, "SoftUpdate: networks of different sizes");
  const float* src = online.flat().data_ptr<float>();
  float* dst = target.flat().data_ptr<float>();
  const float keep = static_cast<float>(1.0 - tau), take = static_cast<float>(tau);
  for (int64_t k = 0; k < n; ++k) dst[k] = dst[k] * keep + src[k] * take;
}

void ClipGradPerTensor(MlpImpl& net, double max_norm) {
  float* g = net.flat_grad().data_ptr<float>();
  int64_t begin = 0;
  for (int64_t end : net.ends()) {
    double sq = 0;
    for (int64_t k = begin; k < end; ++k) sq += static_cast<double>(g[k]) * g[k];
    const double norm = std::sqrt(sq);
    if (norm > max_norm) {
      const float scale = static_cast<float>(max_norm / norm);
      for (int64_t k = begin; k < end; ++k) g[k] *= scale;
    }
    begin = end;
  }
}

void ClipGradGlobalNorm(MlpImpl& net, double max_norm) {
  float* g = net.flat_grad().data_ptr<float>();
  const int64_t n = net.flat_grad().numel();
  double sq = 0;
  for (int64_t k = 0; k < n; ++k) sq += static_cast<double>(g[k]) * g[k];
  // clip_grad_norm_'s coefficient, max_norm / (norm + 1e-6), applied when below 1.
  const double coef = max_norm / (std::sqrt(sq) + 1e-6);
  if (coef < 1) {
    const float scale = static_cast<float>(coef);
    for (int64_t k = 0; k < n; ++k) g[k] *= scale;
  }
}

FlatAdam::FlatAdam(Mlp net, double lr, double beta1, double beta2, double eps)
    : net_(std::move(net)),
      lr_(lr),
      beta1_(beta1),
      beta2_(beta2),
      eps_(eps),
      m_(torch::zeros_like(net_->flat())),
      v_(torch::zeros_like(net_->flat())) {}

void FlatAdam::Step() {
  ++step_;
  const double bias1 = 1 - std::pow(beta1_, static_cast<double>(step_));
  const double bias2 = 1 - std::pow(beta2_, static_cast<double>(step_));
  const float b1 = static_cast<float>(beta1_), c1 = static_cast<float>(1 - beta1_);
  const float b2 = static_cast<float>(beta2_), c2 = static_cast<float>(1 - beta2_);
  const float inv_sqrt_bias2 = static_cast<float>(1 / std::sqrt(bias2));
  const float eps = static_cast<float>(eps_), step_size = static_cast<float>(lr_ / bias1);
  float* p = net_->flat().data_ptr<float>();
  const float* g = net_->flat_grad().data_ptr<float>();
  float* m = m_.data_ptr<float>();
  float* v = v_.data_ptr<float>();
  const int64_t n = m_.numel();
  for (int64_t k = 0; k < n; ++k) {
    m[k] = m[k] * b1 + g[k] * c1;
    v[k] = v[k] * b2 + g[k] * g[k] * c2;
    p[k] -= step_size * m[k] / (std::sqrt(v[k]) * inv_sqrt_bias2 + eps);
  }
}

std::vector<std::pair<std::string, torch::Tensor>> FlatAdam::State() const {
  return {{"m", m_}, {"v", v_}, {"step", torch::tensor({step_}, torch::kInt64)}};
}

bool FlatAdam::SetState(const std::vector<std::pair<std::string, torch::Tensor>>& state) {
  torch::Tensor m, v, step;
  for (const auto& [name, t] : state) {
    if (name == "m") m = t;
    if (name == "v") v = t;
    if (name == "step") step = t;
  }
  if (!m.defined() || !v.defined() || !step.defined() || step.numel() != 1 ||
      step.scalar_type() != torch::kInt64 || m.scalar_type() != torch::kFloat32 ||
      v.scalar_type() != torch::kFloat32 || m.numel() != m_.numel() || v.numel() != v_.numel()) {
    return false;
  }
  m_.copy_(m.reshape({-1}));
  v_.copy_(v.reshape({-1}));
  step_ = step.item<int64_t>();
  return true;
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
