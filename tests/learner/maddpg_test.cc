// MADDPG against a hand computation in plain double arithmetic on a tiny case (2 agents,
// batch 4, fixed weights, fixed Gumbel noise), plus the building blocks and checkpoints.
#include "learner/maddpg.h"

#include <torch/torch.h>

#include <cmath>
#include <filesystem>

#include "core/models/gumbel.h"
#include "core/models/networks.h"
#include "core/models/weights.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/testing/status_matchers.h"

namespace rmarl::learner {
namespace {

using ::rmarl::testing::StatusIs;
using ::testing::HasSubstr;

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

std::vector<double> ToDoubles(const torch::Tensor& t) {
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
  std::vector<Layer> layers;
};

std::vector<double> Softmax(const std::vector<double>& z) {
  double m = *std::max_element(z.begin(), z.end()), sum = 0;
  std::vector<double> e(z.size());
  for (size_t k = 0; k < z.size(); ++k) sum += (e[k] = std::exp(z[k] - m));
  for (double& v : e) v /= sum;
  return e;
}

std::vector<double> Row(const torch::Tensor& t, int64_t b) { return ToDoubles(t[b]); }

std::vector<double> Concat(std::initializer_list<std::vector<double>> parts) {
  std::vector<double> out;
  for (const auto& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

// Deterministic, distinct weights for every parameter of a module.
void FillWeights(models::Mlp& m, double phase) {
  torch::NoGradGuard no_grad;
  int k = 0;
  for (auto& p : m->parameters()) {
    torch::Tensor flat = p.view({-1});
    for (int64_t j = 0; j < flat.numel(); ++j) flat[j] = 0.4 * std::sin(phase + 0.7 * (k++));
  }
}

constexpr int64_t kB = 4, kObs = 2, kAct = 5;

Batch TinyBatch() {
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

MaddpgOptions TinyOptions() {
  MaddpgOptions o;
  o.obs_dims = {kObs, kObs};
  o.hidden = 3;
  // u = exp(-1): -log(-log u) = 0, so every Gumbel-softmax sample is softmax(logits).
  o.noise = [](at::IntArrayRef shape) { return torch::full(shape, std::exp(-1.0)); };
  return o;
}

TEST(MaddpgTest, LossesMatchAHandComputationOnATinyCase) {
  auto algo = *Maddpg::Create(TinyOptions());
  for (int i = 0; i < 2; ++i) {
    FillWeights(algo->actor(i), 0.1 + i);
    FillWeights(algo->critic(i), 1.3 + i);
    FillWeights(algo->target_actor(i), 2.9 + i);
    FillWeights(algo->target_critic(i), 4.1 + i);
  }
  const Batch b = TinyBatch();
  const Net actor0(algo->actor(0)), critic0(algo->critic(0)), critic1(algo->critic(1));
  const Net t_actor0_before(algo->target_actor(0)), t_actor1(algo->target_actor(1));
  const Net t_critic0(algo->target_critic(0)), t_critic1(algo->target_critic(1));
  const std::vector<double> t_actor0_params =
      ToDoubles(torch::cat({algo->target_actor(0)->parameters()[0].view({-1})}));

  const UpdateStats stats = algo->Update({b});

  // Agent 0's critic: y = r + gamma (1 - d) Q'(x', softmax(mu'_0(o'_0)), softmax(mu'_1(o'_1))).
  const auto d = ToDoubles(b.done);
  auto critic_loss = [&](int i, const Net& critic, const Net& ta0, const Net& ta1, const Net& tc) {
    const auto r = ToDoubles(b.agents[i].reward);
    double loss = 0;
    for (int64_t s = 0; s < kB; ++s) {
      const auto no0 = Row(b.agents[0].next_obs, s), no1 = Row(b.agents[1].next_obs, s);
      const double tq = tc(Concat({no0, no1, Softmax(ta0(no0)), Softmax(ta1(no1))}))[0];
      const double y = r[s] + 0.95 * (1 - d[s]) * tq;
      const double q = critic(Concat({Row(b.agents[0].obs, s), Row(b.agents[1].obs, s),
                                      Row(b.agents[0].action, s), Row(b.agents[1].action, s)}))[0];
      loss += (q - y) * (q - y) / kB;
    }
    return loss;
  };
  EXPECT_NEAR(stats.critic_loss[0], critic_loss(0, critic0, t_actor0_before, t_actor1, t_critic0),
              1e-5);
  // Agent 1 already sees agent 0's soft-updated target actor.
  const Net t_actor0_after(algo->target_actor(0));
  EXPECT_NEAR(stats.critic_loss[1], critic_loss(1, critic1, t_actor0_after, t_actor1, t_critic1),
              1e-5);
  EXPECT_GT(std::abs(critic_loss(1, critic1, t_actor0_before, t_actor1, t_critic1) -
                     critic_loss(1, critic1, t_actor0_after, t_actor1, t_critic1)),
            1e-9);

  // Agent 0's actor: -mean Q_0(x, softmax(mu_0(o_0)), a_1) + 1e-3 mean(z^2), with the critic
  // as updated a moment before.
  const Net critic0_after(algo->critic(0));
  double actor_loss = 0, reg = 0;
  for (int64_t s = 0; s < kB; ++s) {
    const auto o0 = Row(b.agents[0].obs, s);
    const auto z = actor0(o0);
    for (double v : z) reg += v * v / (kB * kAct);
    actor_loss -= critic0_after(Concat(
                      {o0, Row(b.agents[1].obs, s), Softmax(z), Row(b.agents[1].action, s)}))[0] /
                  kB;
  }
  EXPECT_NEAR(stats.actor_loss[0], actor_loss + 1e-3 * reg, 1e-5);

  // Polyak: target <- 0.99 target + 0.01 online (after the online step).
  const auto online = ToDoubles(algo->actor(0)->parameters()[0].view({-1}));
  const auto target = ToDoubles(algo->target_actor(0)->parameters()[0].view({-1}));
  for (size_t k = 0; k < target.size(); ++k) {
    EXPECT_NEAR(target[k], 0.99 * t_actor0_params[k] + 0.01 * online[k], 1e-6) << k;
  }
  EXPECT_EQ(algo->updates(), 1);
}

TEST(ModelsTest, PerTensorClippingRescalesOnlyTensorsAboveTheNorm) {
  torch::nn::Linear layer(2, 2);
  layer->weight.mutable_grad() = torch::full({2, 2}, 1.0);  // Norm 2.
  layer->bias.mutable_grad() = torch::tensor({0.3, 0.0});   // Norm 0.3.
  models::ClipGradPerTensor(*layer, 0.5);
  EXPECT_NEAR(layer->weight.grad().norm().item<double>(), 0.5, 1e-6);
  EXPECT_NEAR(layer->weight.grad()[0][0].item<double>(), 0.25, 1e-7);
  EXPECT_NEAR(layer->bias.grad()[0].item<double>(), 0.3, 1e-7);
}

TEST(ModelsTest, GumbelSoftmaxSamplesLieOnTheSimplex) {
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(3);
  const torch::Tensor logits = torch::randn({1000, 5}, gen) * 3;
  const torch::Tensor s = models::GumbelSoftmax(logits, models::UniformNoise(gen));
  EXPECT_GE(s.min().item<float>(), 0.0f);
  EXPECT_LT((s.sum(-1) - 1).abs().max().item<float>(), 1e-6f);
  // Noise matters: samples differ from the plain softmax.
  EXPECT_GT((s - torch::softmax(logits, -1)).abs().max().item<float>(), 0.1f);
  // u = 1/e removes the noise exactly.
  const torch::Tensor fixed = models::GumbelSoftmax(logits, torch::full({1000, 5}, std::exp(-1.0)));
  EXPECT_LT((fixed - torch::softmax(logits, -1)).abs().max().item<float>(), 1e-6f);
}

TEST(ModelsTest, WeightsRoundTripExactlyAndBadTensorsAreRejectedWhole) {
  models::Mlp a = models::MakeActor(18, 64, models::Init::kGlorotUniform);
  models::Mlp b = models::MakeActor(18, 64, models::Init::kGlorotUniform);
  models::NamedTensors tensors;
  models::ExportWeights(*a, "agent0.policy", &tensors);
  EXPECT_EQ(tensors.size(), 6);
  EXPECT_EQ(tensors[0].name(), "agent0.policy.fc1.weight");
  ASSERT_TRUE(models::ImportWeights(tensors, "agent0.policy", *b).ok());
  const torch::Tensor x = torch::randn({7, 18});
  EXPECT_TRUE(torch::equal(a->forward(x), b->forward(x)));

  models::Mlp c = models::MakeActor(18, 64, models::Init::kGlorotUniform);
  const torch::Tensor before = c->forward(x);
  models::NamedTensors missing = tensors;
  missing.RemoveLast();
  EXPECT_THAT(
      models::ImportWeights(missing, "agent0.policy", *c),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("agent0.policy.out.bias is missing")));
  models::NamedTensors wrong = tensors;
  wrong[0].set_shape(1, 17);
  EXPECT_THAT(models::ImportWeights(wrong, "agent0.policy", *c),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("agent0.policy.fc1.weight has shape [64, 17]")));
  models::NamedTensors nan = tensors;
  const float bad = std::nanf("");
  std::memcpy(nan[3].mutable_data()->data(), &bad, 4);
  EXPECT_THAT(models::ImportWeights(nan, "agent0.policy", *c),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("fc2.bias value 0")));
  EXPECT_TRUE(torch::equal(c->forward(x), before));  // Nothing was half-loaded.
}

Batch RandomBatch(at::Generator& gen, const std::vector<int64_t>& dims, int64_t n) {
  Batch b;
  for (int64_t d : dims) {
    b.agents.push_back({torch::randn({n, d}, gen), torch::softmax(torch::randn({n, 5}, gen), -1),
                        torch::randn({n}, gen), torch::randn({n, d}, gen)});
  }
  b.done = torch::zeros({n});
  return b;
}

std::vector<torch::Tensor> AllParams(Maddpg& m) {
  std::vector<torch::Tensor> out;
  for (int i = 0; i < m.num_agents(); ++i) {
    for (models::Mlp* net : {&m.actor(i), &m.critic(i), &m.target_actor(i), &m.target_critic(i)}) {
      for (auto& p : (*net)->parameters()) out.push_back(p.detach().clone());
    }
  }
  return out;
}

bool Same(const std::vector<torch::Tensor>& a, const std::vector<torch::Tensor>& b) {
  if (a.size() != b.size()) return false;
  for (size_t k = 0; k < a.size(); ++k) {
    if (!torch::equal(a[k], b[k])) return false;
  }
  return true;
}

MaddpgOptions SpreadOptions(uint64_t seed) {
  MaddpgOptions o;
  o.obs_dims = {18, 18, 18};
  o.seed = seed;
  return o;
}

TEST(MaddpgTest, SameSeedGivesIdenticalWeightsAfterUpdates) {
  auto a = *Maddpg::Create(SpreadOptions(7)), b = *Maddpg::Create(SpreadOptions(7));
  auto c = *Maddpg::Create(SpreadOptions(8));
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(1);
  for (int u = 0; u < 3; ++u) {
    const Batch batch = RandomBatch(gen, {18, 18, 18}, 64);
    a->Update({batch});
    b->Update({batch});
    c->Update({batch});
  }
  EXPECT_TRUE(Same(AllParams(*a), AllParams(*b)));
  EXPECT_FALSE(Same(AllParams(*a), AllParams(*c)));
}

TEST(MaddpgTest, ResumingFromACheckpointContinuesBitForBit) {
  const std::string path = ::testing::TempDir() + "rmarl_maddpg.ckpt";
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(2);
  std::vector<Batch> batches;
  for (int u = 0; u < 4; ++u) batches.push_back(RandomBatch(gen, {18, 18, 18}, 32));
  auto straight = *Maddpg::Create(SpreadOptions(5));
  for (int u = 0; u < 2; ++u) straight->Update({batches[u]});
  ASSERT_TRUE(straight->Save(path).ok());
  for (int u = 2; u < 4; ++u) straight->Update({batches[u]});

  auto resumed = *Maddpg::Create(SpreadOptions(99));  // Other seed: everything comes from the file.
  ASSERT_TRUE(resumed->Load(path).ok());
  EXPECT_EQ(resumed->updates(), 2);
  for (int u = 2; u < 4; ++u) resumed->Update({batches[u]});
  EXPECT_TRUE(Same(AllParams(*straight), AllParams(*resumed)));
}

TEST(MaddpgTest, CheckpointOfAnotherShapeIsRejectedAndStateIsKept) {
  const std::string path = ::testing::TempDir() + "rmarl_maddpg_tag.ckpt";
  MaddpgOptions tag;
  tag.obs_dims = {16, 16, 16, 14};
  ASSERT_TRUE((*Maddpg::Create(tag))->Save(path).ok());
  auto spread = *Maddpg::Create(SpreadOptions(1));
  const auto before = AllParams(*spread);
  EXPECT_THAT(spread->Load(path),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("4 agents")));
  MaddpgOptions three_tag;
  three_tag.obs_dims = {16, 16, 16};
  const std::string path3 = ::testing::TempDir() + "rmarl_maddpg_tag3.ckpt";
  ASSERT_TRUE((*Maddpg::Create(three_tag))->Save(path3).ok());
  EXPECT_THAT(
      spread->Load(path3),
      StatusIs(absl::StatusCode::kInvalidArgument,
               HasSubstr("agent0.actor.fc1.weight has shape [64, 16], this run needs [64, 18]")));
  EXPECT_THAT(spread->Load("/nonexistent/ckpt"), StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_TRUE(Same(AllParams(*spread), before));
}

TEST(MaddpgTest, OptionsNameTheBadField) {
  MaddpgOptions o = SpreadOptions(1);
  o.lr_actor = -1;
  EXPECT_THAT(Maddpg::Create(o),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("algorithm.lr_actor")));
  o = SpreadOptions(1);
  o.obs_dims.clear();
  EXPECT_THAT(Maddpg::Create(o), StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("agents")));
}

}  // namespace
}  // namespace rmarl::learner
