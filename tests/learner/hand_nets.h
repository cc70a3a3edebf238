// Hand computation helpers for the algorithm tests: networks copied out of modules and
// evaluated in plain double arithmetic, a tiny fixed batch, and its options.
#ifndef RMARL_TESTS_LEARNER_HAND_NETS_H_
#define RMARL_TESTS_LEARNER_HAND_NETS_H_

#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <string>
#include <vector>

#include "models/networks.h"
#include "learner/batch.h"
#include "learner/multi_agent_ddpg.h"

namespace rmarl::learner {

// A dense layer copied out of a module, evaluated in double.
struct Layer {
  std::vector<double> w, b;
  int64_t in = 0, out = 0;
  std::vector<double> operator()(const std::vector<double>& x, bool relu) const {
    std::vector<double> y(out);
    for (int64_t o = 0; o < out; ++o) {
      double s = b[o];
      for (int64_t k = 0; k < in; ++k) s += w[o * in + k] * x[k];
      y[o] = relu ? std::max(0.0, s) : s;
    }
    return y;
  }
};

inline std::vector<double> ToDoubles(const torch::Tensor& t) {
  const torch::Tensor c = t.detach().to(torch::kFloat64).contiguous();
  return std::vector<double>(c.data_ptr<double>(), c.data_ptr<double>() + c.numel());
}

// The MLP of a module, in double.
struct Net {
  explicit Net(models::Mlp& m) {
    auto p = m->named_parameters();
    for (const char* name : {"fc1", "fc2", "out"}) {
      const torch::Tensor& w = p[std::string(name) + ".weight"];
      layers.push_back(
          {ToDoubles(w), ToDoubles(p[std::string(name) + ".bias"]), w.size(1), w.size(0)});
    }
  }
  std::vector<double> operator()(const std::vector<double>& x) const {
    return layers[2](layers[1](layers[0](x, true), true), false);
  }
  // d out[0] / d x for a scalar-output net (back-propagation by hand).
  std::vector<double> Gradient(const std::vector<double>& x) const {
    const auto h1 = layers[0](x, true), h2 = layers[1](h1, true);
    std::vector<double> g2(layers[1].out), g1(layers[0].out, 0.0), gx(layers[0].in, 0.0);
    for (int64_t o = 0; o < layers[1].out; ++o) g2[o] = h2[o] > 0 ? layers[2].w[o] : 0.0;
    for (int64_t o = 0; o < layers[1].out; ++o) {
      for (int64_t k = 0; k < layers[1].in; ++k) g1[k] += g2[o] * layers[1].w[o * layers[1].in + k];
    }
    for (int64_t k = 0; k < layers[0].out; ++k) g1[k] = h1[k] > 0 ? g1[k] : 0.0;
    for (int64_t o = 0; o < layers[0].out; ++o) {
      for (int64_t k = 0; k < layers[0].in; ++k) gx[k] += g1[o] * layers[0].w[o * layers[0].in + k];
    }
    return gx;
  }
  std::vector<Layer> layers;
};

inline std::vector<double> Softmax(const std::vector<double>& z) {
  double m = *std::max_element(z.begin(), z.end()), sum = 0;
  std::vector<double> e(z.size());
  for (size_t k = 0; k < z.size(); ++k) sum += (e[k] = std::exp(z[k] - m));
  for (double& v : e) v /= sum;
  return e;
}

inline std::vector<double> Row(const torch::Tensor& t, int64_t b) { return ToDoubles(t[b]); }

inline std::vector<double> Concat(std::initializer_list<std::vector<double>> parts) {
  std::vector<double> out;
  for (const auto& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

// Deterministic, distinct weights for every parameter of a module.
inline void FillWeights(models::Mlp& m, double phase) {
  torch::NoGradGuard no_grad;
  int k = 0;
  for (auto& p : m->parameters()) {
    torch::Tensor flat = p.view({-1});
    for (int64_t j = 0; j < flat.numel(); ++j) flat[j] = 0.4 * std::sin(phase + 0.7 * (k++));
  }
}

inline constexpr int64_t kB = 4, kObs = 2, kAct = 5;

inline Batch TinyBatch() {
  Batch b;
  for (int i = 0; i < 2; ++i) {
    AgentBatch a;
    a.obs = torch::linspace(-1.0 + i, 1.0 + i, kB * kObs).view({kB, kObs});
    a.next_obs = torch::linspace(0.5 - i, -0.5 - i, kB * kObs).view({kB, kObs});
    a.action = torch::softmax(torch::linspace(-2.0, 2.0 + i, kB * kAct).view({kB, kAct}), -1);
    a.reward = torch::tensor({-1.0, 0.5, 2.0, -0.25}) * (i + 1);
    b.agents.push_back(a);
  }
  b.done = torch::tensor({0.0, 0.0, 1.0, 0.0});
  return b;
}

inline DdpgOptions TinyOptions() {
  DdpgOptions o;
  o.obs_dims = {kObs, kObs};
  o.hidden = 3;
  // u = exp(-1): -log(-log u) = 0, so every Gumbel-softmax sample is softmax(logits).
  o.noise = [](at::IntArrayRef shape) { return torch::full(shape, std::exp(-1.0)); };
  return o;
}

inline DdpgOptions TinyRuleOptions(Rule rule) {
  DdpgOptions o = TinyOptions();
  o.rules = {rule, rule};
  o.adversary = {true, false};  // Opponents: M3DDPG perturbs each other with adv_eps.
  o.m3ddpg_adv_eps = 0.05;
  o.m3ddpg_adv_eps_s = 0.001;
  o.nature_rho = 1.5;
  return o;
}

inline void FillAll(MultiAgentDdpg& algo) {
  for (int i = 0; i < 2; ++i) {
    FillWeights(algo.actor(i), 0.1 + i);
    FillWeights(algo.critic(i), 1.3 + i);
    FillWeights(algo.target_actor(i), 2.9 + i);
    FillWeights(algo.target_critic(i), 4.1 + i);
  }
}

// simple_tag's shape: three adversaries (observations 16 wide) and a good agent (14), all
// of `rule`.
inline DdpgOptions TagOptions(Rule rule, uint64_t seed = 11) {
  DdpgOptions o;
  o.obs_dims = {16, 16, 16, 14};
  o.adversary = {true, true, true, false};
  o.rules.assign(4, rule);
  o.seed = seed;
  return o;
}

// A batch of n random rows for agents with these observation sizes (5 actions, no done).
// Agent i's actions are action_dims[i] wide (5 each when empty).
inline Batch RandomBatch(at::Generator& gen, const std::vector<int64_t>& dims, int64_t n,
                         const std::vector<int64_t>& action_dims = {}) {
  Batch b;
  for (size_t i = 0; i < dims.size(); ++i) {
    const int64_t d = dims[i], a = action_dims.empty() ? 5 : action_dims[i];
    b.agents.push_back({torch::randn({n, d}, gen), torch::softmax(torch::randn({n, a}, gen), -1),
                        torch::randn({n}, gen), torch::randn({n, d}, gen)});
  }
  b.done = torch::zeros({n});
  return b;
}

// Whether two lists of tensors are equal element by element, bit for bit.
inline bool Same(const std::vector<torch::Tensor>& a, const std::vector<torch::Tensor>& b) {
  if (a.size() != b.size()) return false;
  for (size_t k = 0; k < a.size(); ++k) {
    if (!torch::equal(a[k], b[k])) return false;
  }
  return true;
}

// concat(o_0, o_1, a_0, a_1) of row s of the tiny batch.
inline std::vector<double> JointInput(const Batch& b, int64_t s) {
  return Concat({Row(b.agents[0].obs, s), Row(b.agents[1].obs, s), Row(b.agents[0].action, s),
                 Row(b.agents[1].action, s)});
}

// The critic loss of agent 0 for the given per-row rewards in place of r, by hand.
inline double HandCriticLoss(MultiAgentDdpg& algo, const Batch& b,
                             const std::vector<double>& reward) {
  const Net critic0(algo.critic(0)), t_actor0(algo.target_actor(0)),
      t_actor1(algo.target_actor(1)), t_critic0(algo.target_critic(0));
  const auto d = ToDoubles(b.done);
  double loss = 0;
  for (int64_t s = 0; s < kB; ++s) {
    const auto no0 = Row(b.agents[0].next_obs, s), no1 = Row(b.agents[1].next_obs, s);
    const double tq =
        t_critic0(Concat({no0, no1, Softmax(t_actor0(no0)), Softmax(t_actor1(no1))}))[0];
    const double y = reward[s] + 0.95 * (1 - d[s]) * tq;
    const double q = critic0(JointInput(b, s))[0];
    loss += (q - y) * (q - y) / kB;
  }
  return loss;
}

}  // namespace rmarl::learner

#endif  // RMARL_TESTS_LEARNER_HAND_NETS_H_
