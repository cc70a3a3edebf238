// The reward-noise remedies (algorithm.twin_critics, target_smoothing_sigma/clip, policy_delay,
// critic_quantiles, critic_steps_per_update), each against autograd of its loss through
// LibTorch's own layers or a hand computation, with MADDPG's and R-MADDPG's critic targets;
// their schedules, checkpoints and config errors; and the defaults against the unset options.
#include <torch/torch.h>

#include <cmath>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "config/config.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "learner/multi_agent_ddpg.h"
#include "learner/quantile_huber.h"
#include "models/gumbel.h"
#include "models/networks.h"
#include "models/weights.h"
#include "tests/learner/hand_nets.h"
#include "tests/testing/status_matchers.h"

namespace rmarl::learner {
namespace {

using ::rmarl::testing::StatusIs;
using ::testing::AllOf;
using ::testing::HasSubstr;

// QR-DQN's loss written with LibTorch's ops, for autograd: theta, y [rows x n];
// u[r][i][j] = y[r][j] - theta[r][i]; sum over i, mean over j and rows of
// |tau_i - 1{u < 0}| * huber(u) (kappa 1).
torch::Tensor ReferenceQuantileLoss(const torch::Tensor& theta, const torch::Tensor& y) {
  const int64_t n = theta.size(1);
  const torch::Tensor tau = (2 * torch::arange(n, torch::kFloat64) + 1) / (2.0 * n);
  const torch::Tensor u = y.unsqueeze(1) - theta.unsqueeze(2);
  const torch::Tensor weight =
      (tau.to(u.scalar_type()).view({1, n, 1}) - (u < 0).to(u.scalar_type())).abs();
  const torch::Tensor huber = torch::where(u.abs() <= 1, 0.5 * u * u, u.abs() - 0.5);
  return (weight * huber).mean(2).sum(1).mean();
}

TEST(QuantileHuberTest, MidpointsAreTheCentresOfNEqualIntervals) {
  EXPECT_DOUBLE_EQ(QuantileMidpoint(0, 4), 0.125);
  EXPECT_DOUBLE_EQ(QuantileMidpoint(1, 4), 0.375);
  EXPECT_DOUBLE_EQ(QuantileMidpoint(2, 4), 0.625);
  EXPECT_DOUBLE_EQ(QuantileMidpoint(3, 4), 0.875);
  EXPECT_DOUBLE_EQ(QuantileMidpoint(0, 1), 0.5);
}

TEST(QuantileHuberTest, LossAndGradientMatchAHandComputation) {
  // One row, two quantiles (tau 0.25, 0.75): theta = (0.2, 1.0), targets y = (0.5, -1.5).
  //   i = 0: u = 0.3 (weight 0.25, L 0.045), u = -1.7 (weight 0.75, L 1.2): 0.01125 + 0.9
  //   i = 1: u = -0.5 (weight 0.25, L 0.125), u = -2.5 (weight 0.25, L 2.0): 0.03125 + 0.5
  //   loss = (0.91125 + 0.53125) / 2 = 0.72125
  //   grad_0 = -(0.25 * 0.3 + 0.75 * -1) / 2 = 0.3375
  //   grad_1 = -(0.25 * -0.5 + 0.25 * -1) / 2 = 0.1875
  const float theta[] = {0.2f, 1.0f}, y[] = {0.5f, -1.5f};
  float grad[2];
  EXPECT_NEAR(QuantileHuberLoss(theta, y, 1, 2, grad), 0.72125, 1e-6);
  EXPECT_NEAR(grad[0], 0.3375, 1e-6);
  EXPECT_NEAR(grad[1], 0.1875, 1e-6);
}

TEST(QuantileHuberTest, LossAndGradientMatchAutograd) {
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(31);
  const int64_t rows = 7, n = 5;
  // Spread over +-3, so that both branches of the Huber loss and both signs of u occur.
  const torch::Tensor theta = 2 * torch::randn({rows, n}, gen);
  const torch::Tensor y = 2 * torch::randn({rows, n}, gen);
  std::vector<float> grad(rows * n);
  const double loss =
      QuantileHuberLoss(theta.data_ptr<float>(), y.data_ptr<float>(), rows, n, grad.data());
  const torch::Tensor leaf = theta.to(torch::kFloat64).requires_grad_(true);
  const torch::Tensor reference = ReferenceQuantileLoss(leaf, y.to(torch::kFloat64));
  reference.backward();
  const torch::Tensor u = y.unsqueeze(1) - theta.unsqueeze(2);
  ASSERT_TRUE((u.abs() > 1).any().item<bool>() && (u.abs() < 1).any().item<bool>());
  EXPECT_NEAR(loss, reference.item<double>(), 1e-6);
  const auto expected = ToDoubles(leaf.grad());
  for (int64_t k = 0; k < rows * n; ++k) EXPECT_NEAR(grad[k], expected[k], 1e-6) << k;
}

models::Mlp Copy(models::Mlp& from) {
  models::Mlp to(models::MlpOptions(from->options()));
  models::CopyParameters(*from, *to);
  return to;
}

models::NoiseSource Linspace(double lo, double hi, int* calls = nullptr) {
  return [lo, hi, calls](at::IntArrayRef shape) {
    if (calls != nullptr) ++*calls;
    int64_t n = 1;
    for (int64_t d : shape) n *= d;
    return torch::linspace(lo, hi, n).view(shape);
  };
}

// Two agents (obs 3 and 4, 5 actions each), no clipping (flat_grad keeps the raw gradients),
// fixed Gumbel noise, of `rule` (R-MADDPG: MODEL_BOX at rho 1.5).
DdpgOptions TwoAgents(Rule rule) {
  DdpgOptions o;
  o.obs_dims = {3, 4};
  o.hidden = 8;
  o.grad_clip_norm = 1e9;
  o.noise = Linspace(0.02, 0.97);
  o.rules = {rule, rule};
  o.adversary = {true, false};
  o.nature_rho = 1.5;
  return o;
}

Batch Random16(uint64_t seed, bool box0 = false) {
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  Batch b = RandomBatch(gen, {3, 4}, 16);
  b.done = (torch::rand({16}, gen) < 0.3).to(torch::kFloat32);
  if (box0) b.agents[0].action = torch::rand({16, 5}, gen);
  return b;
}

// Copies of agent i's networks taken before a round.
struct Before {
  Before(MultiAgentDdpg& algo, int i) {
    for (int j = 0; j < algo.num_agents(); ++j) target_actor.push_back(Copy(algo.target_actor(j)));
    critic = Copy(algo.critic(i));
    actor = Copy(algo.actor(i));
    target_critic = Copy(algo.target_critic(i));
    if (algo.critic2(i)) {
      critic2 = Copy(algo.critic2(i));
      target_critic2 = Copy(algo.target_critic2(i));
    }
  }
  std::vector<models::Mlp> target_actor;
  models::Mlp critic{nullptr}, actor{nullptr}, target_critic{nullptr};
  models::Mlp critic2{nullptr}, target_critic2{nullptr};
};

// Agent i's action of its logits as the reference computes it (fixed Gumbel noise; a box
// agent's squash).
torch::Tensor RefAct(const DdpgOptions& o, int i, const torch::Tensor& z) {
  if (o.ContinuousOf(i)) return torch::sigmoid(z);
  return models::ReferenceGumbelSoftmax(z, o.noise(z.sizes()));
}

// The next joint input concat(o'_0, o'_1, a'_0, a'_1) of the target actors, each action moved
// by `move` (identity: none).
torch::Tensor NextJoint(const DdpgOptions& o, Before& before, const Batch& b,
                        const std::function<torch::Tensor(const torch::Tensor&)>& move) {
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> parts = {b.agents[0].next_obs, b.agents[1].next_obs};
  for (int j = 0; j < 2; ++j) {
    parts.push_back(
        move(RefAct(o, j, before.target_actor[j]->ReferenceForward(b.agents[j].next_obs))));
  }
  return torch::cat(parts, 1);
}

torch::Tensor Joint(const Batch& b) {
  return torch::cat({b.agents[0].obs, b.agents[1].obs, b.agents[0].action, b.agents[1].action}, 1);
}

// The reward in agent i's critic target: r~, or R-MADDPG's target nature's (read before the
// round: agent i's target nature moves only after its own step).
torch::Tensor TargetReward(MultiAgentDdpg& algo, const DdpgOptions& o, const Batch& b, int i) {
  return o.rules[i] == Rule::kRmaddpg ? algo.NatureReward(i, b, /*target=*/true)
                                      : b.agents[i].reward;
}

// The squared-error loss of `critic` (a copy from before the round) against y, by autograd;
// its gradient must be what `stepped`'s own step took.
double ExpectSquaredErrorStep(models::Mlp& critic, models::Mlp& stepped, const Batch& b,
                              const torch::Tensor& y) {
  critic->ZeroGrad();
  const torch::Tensor loss = (critic->ReferenceForward(Joint(b)).squeeze(-1) - y).pow(2).mean();
  loss.backward();
  EXPECT_TRUE(torch::allclose(stepped->flat_grad(), critic->flat_grad(), 1e-4, 1e-6));
  return loss.item<double>();
}

// Agent 0's actor gradient of -reduce(Q(x, a_0 = policy, a_1)) + 1e-3 mean(z^2) through
// `critic`, by autograd, with its loss in *loss.
torch::Tensor ActorGradient(const DdpgOptions& o, Before& before, models::Mlp& critic,
                            const Batch& b,
                            const std::function<torch::Tensor(const torch::Tensor&)>& reduce,
                            double* loss) {
  before.actor->ZeroGrad();
  const torch::Tensor logits = before.actor->ReferenceForward(b.agents[0].obs);
  const torch::Tensor joint =
      torch::cat({b.agents[0].obs, b.agents[1].obs, RefAct(o, 0, logits), b.agents[1].action}, 1);
  const torch::Tensor l = -reduce(critic->ReferenceForward(joint)) + 1e-3 * logits.pow(2).mean();
  l.backward();
  *loss = l.item<double>();
  return before.actor->flat_grad().clone();
}

torch::Tensor Mean(const torch::Tensor& q) { return q.mean(); }

class RemedyRuleTest : public ::testing::TestWithParam<Rule> {};

// Twin critics: y = r + gamma (1 - d) min(Q1', Q2') at the same (x', a'); both critics step on
// it; the actor climbs Q1 (and not Q2).
TEST_P(RemedyRuleTest, TwinCriticsRegressBothToTheClippedDoubleQTargetAndTheActorClimbsQ1) {
  DdpgOptions o = TwoAgents(GetParam());
  o.twin_critics = true;
  auto algo = *MultiAgentDdpg::Create(o);
  ASSERT_TRUE(algo->critic2(0) && algo->target_critic2(0));
  const Batch b = Random16(41);
  {  // Q2' = 2 median(Q1') - Q1' at this batch's (x', a'): the two cross on half the rows.
    Before first(*algo, 0);
    torch::NoGradGuard no_grad;
    const torch::Tensor q1 = first.target_critic->ReferenceForward(
        NextJoint(o, first, b, [](const torch::Tensor& a) { return a; }));
    models::CopyParameters(*algo->target_critic(0), *algo->target_critic2(0));
    auto p = algo->target_critic2(0)->named_parameters();
    p["out.weight"].mul_(-1.0);
    p["out.bias"].mul_(-1.0).add_(2.0 * q1.median());
  }
  Before before(*algo, 0);
  const torch::Tensor reward = TargetReward(*algo, o, b, 0);
  const UpdateStats stats = algo->Update({b});

  const torch::Tensor next = NextJoint(o, before, b, [](const torch::Tensor& a) { return a; });
  torch::Tensor q1, q2;
  {
    torch::NoGradGuard no_grad;
    q1 = before.target_critic->ReferenceForward(next).squeeze(-1);
    q2 = before.target_critic2->ReferenceForward(next).squeeze(-1);
  }
  // Each target critic is the smaller one on some rows, so the minimum can be told apart.
  ASSERT_TRUE((q1 < q2).any().item<bool>() && (q2 < q1).any().item<bool>());
  const torch::Tensor bootstrap = 0.95 * (1 - b.done);
  const torch::Tensor y = reward + bootstrap * torch::min(q1, q2);
  const double loss1 = ExpectSquaredErrorStep(before.critic, algo->critic(0), b, y);
  ExpectSquaredErrorStep(before.critic2, algo->critic2(0), b, y);
  EXPECT_NEAR(stats.critic_loss[0], loss1, 1e-4);
  for (const torch::Tensor& one : {q1, q2}) {  // Neither target critic alone gives the loss.
    models::Mlp critic = Copy(before.critic);
    torch::NoGradGuard no_grad;
    const double alone =
        (critic->ReferenceForward(Joint(b)).squeeze(-1) - (reward + bootstrap * one))
            .pow(2)
            .mean()
            .item<double>();
    EXPECT_GT(std::abs(alone - stats.critic_loss[0]), 1e-4);
  }

  models::Mlp stepped1 = Copy(algo->critic(0)), stepped2 = Copy(algo->critic2(0));
  double actor_loss = 0, other = 0;
  const torch::Tensor grad = ActorGradient(o, before, stepped1, b, Mean, &actor_loss);
  EXPECT_NEAR(stats.actor_loss[0], actor_loss, 1e-4);
  EXPECT_TRUE(torch::allclose(algo->actor(0)->flat_grad(), grad, 1e-4, 1e-6));
  const torch::Tensor via2 = ActorGradient(o, before, stepped2, b, Mean, &other);
  EXPECT_FALSE(torch::allclose(algo->actor(0)->flat_grad(), via2, 1e-4, 1e-6));
}

// Target smoothing: every target action a'_j becomes clip(a'_j + clip(sigma z, -c, c), 0, 1)
// for a box agent (0) and a categorical one (1) alike; noise drawn once per target action.
TEST_P(RemedyRuleTest, SmoothingNoiseIsClippedAddedToEveryTargetActionAndClippedToTheBox) {
  DdpgOptions o = TwoAgents(GetParam());
  o.continuous = {true, false};
  o.target_smoothing_sigma = 0.4;
  o.target_smoothing_clip = 0.3;
  int calls = 0;
  o.smoothing_noise = Linspace(-2.5, 2.5, &calls);
  if (GetParam() == Rule::kRmaddpg) o.nature_form = NatureForm::kSampleBox;
  auto algo = *MultiAgentDdpg::Create(o);
  const Batch b = Random16(42, /*box0=*/true);
  Before before(*algo, 0);
  const torch::Tensor reward = TargetReward(*algo, o, b, 0);
  const UpdateStats stats = algo->Update({b});
  EXPECT_EQ(calls, 4);  // Two target actions in each agent's critic target.

  const torch::Tensor z = o.smoothing_noise({16, 5});
  // Both clips bind somewhere: the noise's (|0.4 z| reaches 1.0) and the box's.
  ASSERT_TRUE(((0.4 * z).abs() > 0.3).any().item<bool>());
  bool box_binds = false;
  auto smoothed = [&](const torch::Tensor& a) {
    const torch::Tensor moved = a + (0.4 * z).clamp(-0.3, 0.3);
    box_binds = box_binds || (moved < 0).any().item<bool>() || (moved > 1).any().item<bool>();
    return moved.clamp(0.0, 1.0);
  };
  const torch::Tensor next = NextJoint(o, before, b, smoothed);
  ASSERT_TRUE(box_binds);
  auto target = [&](const torch::Tensor& joint) {
    torch::NoGradGuard no_grad;
    return reward + 0.95 * (1 - b.done) * before.target_critic->ReferenceForward(joint).squeeze(-1);
  };
  models::Mlp unstepped = Copy(before.critic);
  const double loss = ExpectSquaredErrorStep(before.critic, algo->critic(0), b, target(next));
  EXPECT_NEAR(stats.critic_loss[0], loss, 1e-4);
  // Without the noise's clip, or without any noise, the loss is another.
  for (const auto& move : std::vector<std::function<torch::Tensor(const torch::Tensor&)>>{
           [&](const torch::Tensor& a) { return (a + 0.4 * z).clamp(0.0, 1.0); },
           [](const torch::Tensor& a) { return a; }}) {
    torch::NoGradGuard no_grad;
    const torch::Tensor y = target(NextJoint(o, before, b, move));
    const double other =
        (unstepped->ReferenceForward(Joint(b)).squeeze(-1) - y).pow(2).mean().item<double>();
    EXPECT_GT(std::abs(other - loss), 1e-4);
  }
  // The actor's step sees no smoothing.
  models::Mlp stepped = Copy(algo->critic(0));
  double actor_loss = 0;
  const torch::Tensor grad = ActorGradient(o, before, stepped, b, Mean, &actor_loss);
  EXPECT_NEAR(stats.actor_loss[0], actor_loss, 1e-4);
  EXPECT_TRUE(torch::allclose(algo->actor(0)->flat_grad(), grad, 1e-4, 1e-6));
}

// A quantile critic of 3 outputs: y_j = r + gamma (1 - d) theta'_j(x', a'), QR-DQN's loss, and
// the actor climbs the mean of the quantiles (not, say, the first one).
TEST_P(RemedyRuleTest, QuantileCriticStepsOnTheQuantileHuberLossAndTheActorClimbsTheMean) {
  DdpgOptions o = TwoAgents(GetParam());
  o.critic_quantiles = 3;
  auto algo = *MultiAgentDdpg::Create(o);
  EXPECT_EQ(algo->critic(0)->options().out, 3);
  EXPECT_EQ(algo->target_critic(0)->options().out, 3);
  Batch b = Random16(43);
  for (AgentBatch& a : b.agents) a.reward = 3 * a.reward;  // Some errors beyond kappa = 1.
  Before before(*algo, 0);
  const torch::Tensor reward = TargetReward(*algo, o, b, 0);
  const UpdateStats stats = algo->Update({b});

  torch::Tensor y;
  {
    torch::NoGradGuard no_grad;
    const torch::Tensor next = NextJoint(o, before, b, [](const torch::Tensor& a) { return a; });
    y = reward.unsqueeze(1) +
        (0.95 * (1 - b.done)).unsqueeze(1) * before.target_critic->ReferenceForward(next);
  }
  ASSERT_EQ(y.sizes(), (std::vector<int64_t>{16, 3}));
  before.critic->ZeroGrad();
  const torch::Tensor loss = ReferenceQuantileLoss(before.critic->ReferenceForward(Joint(b)), y);
  loss.backward();
  EXPECT_NEAR(stats.critic_loss[0], loss.item<double>(), 1e-4);
  EXPECT_TRUE(
      torch::allclose(algo->critic(0)->flat_grad(), before.critic->flat_grad(), 1e-4, 1e-6));

  models::Mlp stepped = Copy(algo->critic(0));
  double actor_loss = 0, first_loss = 0;
  const torch::Tensor grad = ActorGradient(o, before, stepped, b, Mean, &actor_loss);
  EXPECT_NEAR(stats.actor_loss[0], actor_loss, 1e-4);
  EXPECT_TRUE(torch::allclose(algo->actor(0)->flat_grad(), grad, 1e-4, 1e-6));
  const torch::Tensor first = ActorGradient(
      o, before, stepped, b, [](const torch::Tensor& q) { return q.select(1, 0).mean(); },
      &first_loss);
  EXPECT_FALSE(torch::allclose(algo->actor(0)->flat_grad(), first, 1e-4, 1e-6));
}

// K = 2 critic steps: agent 0's critic takes two Adam steps, on batches 0 and 2 of the round's
// four (k * agents + i), each against its own target; then one actor step, on batch 2, through
// the critic after both. Reference: torch::optim::Adam on a copy (FlatAdam is its update).
TEST_P(RemedyRuleTest, KCriticStepsTakeKAdamStepsOnTheirOwnBatchesAndOneActorStep) {
  DdpgOptions o = TwoAgents(GetParam());
  o.critic_steps = 2;
  auto algo = *MultiAgentDdpg::Create(o);
  const std::vector<Batch> batches = {Random16(44), Random16(45), Random16(46), Random16(47)};
  Before before(*algo, 0);
  std::vector<torch::Tensor> y;
  for (int k = 0; k < 2; ++k) {
    const Batch& b = batches[2 * k];
    const torch::Tensor next = NextJoint(o, before, b, [](const torch::Tensor& a) { return a; });
    torch::NoGradGuard no_grad;
    y.push_back(TargetReward(*algo, o, b, 0) +
                0.95 * (1 - b.done) * before.target_critic->ReferenceForward(next).squeeze(-1));
  }
  const UpdateStats stats = algo->Update(batches);
  EXPECT_EQ(algo->critic_steps(0), 2);
  EXPECT_EQ(algo->actor_steps(0), 1);
  EXPECT_EQ(algo->critic_steps(1), 2);
  EXPECT_EQ(algo->actor_steps(1), 1);

  models::Mlp critic = Copy(before.critic);
  torch::optim::Adam adam(critic->parameters(),
                          torch::optim::AdamOptions(1e-2).betas({0.9, 0.999}).eps(1e-8));
  double losses = 0;
  for (int k = 0; k < 2; ++k) {
    critic->ZeroGrad();
    const torch::Tensor loss =
        (critic->ReferenceForward(Joint(batches[2 * k])).squeeze(-1) - y[k]).pow(2).mean();
    loss.backward();
    adam.step();
    losses += loss.item<double>();
  }
  EXPECT_NEAR(stats.critic_loss[0], losses / 2, 1e-4);
  EXPECT_TRUE(torch::allclose(algo->critic(0)->flat(), critic->flat(), 1e-5, 1e-5));
  // Had the second step reused batch 0, the critic would be another.
  models::Mlp same = Copy(before.critic);
  torch::optim::Adam same_adam(same->parameters(),
                               torch::optim::AdamOptions(1e-2).betas({0.9, 0.999}).eps(1e-8));
  for (int k = 0; k < 2; ++k) {
    same->ZeroGrad();
    (same->ReferenceForward(Joint(batches[0])).squeeze(-1) - y[0]).pow(2).mean().backward();
    same_adam.step();
  }
  EXPECT_FALSE(torch::allclose(algo->critic(0)->flat(), same->flat(), 1e-5, 1e-5));

  models::Mlp stepped = Copy(algo->critic(0));
  double actor_loss = 0;
  const torch::Tensor grad = ActorGradient(o, before, stepped, batches[2], Mean, &actor_loss);
  EXPECT_NEAR(stats.actor_loss[0], actor_loss, 1e-4);
  EXPECT_TRUE(torch::allclose(algo->actor(0)->flat_grad(), grad, 1e-4, 1e-6));
}

INSTANTIATE_TEST_SUITE_P(MaddpgAndRmaddpg, RemedyRuleTest,
                         ::testing::Values(Rule::kMaddpg, Rule::kRmaddpg),
                         [](const ::testing::TestParamInfo<Rule>& param) {
                           return param.param == Rule::kMaddpg ? "Maddpg" : "Rmaddpg";
                         });

std::vector<torch::Tensor> Flats(MultiAgentDdpg& m) {
  std::vector<torch::Tensor> out;
  for (int i = 0; i < m.num_agents(); ++i) {
    for (models::Mlp* net : {&m.actor(i), &m.critic(i), &m.target_actor(i), &m.target_critic(i),
                             &m.critic2(i), &m.target_critic2(i), &m.nature(i), &m.target_nature(i),
                             &m.reward_model(i), &m.target_reward_model(i)}) {
      if (*net) out.push_back((*net)->flat().clone());
    }
  }
  return out;
}

DdpgOptions Tag(Rule rule) {
  DdpgOptions o = TagOptions(rule, /*seed=*/13);
  o.nature_rho = 2.0;
  return o;
}

// `rounds` rounds of `o` on seeded random batches (one per agent and critic step); `setup`
// runs on the algorithm first.
std::vector<torch::Tensor> RunRounds(const DdpgOptions& o, int rounds,
                                     const std::function<void(MultiAgentDdpg&)>& setup = nullptr) {
  auto algo = *MultiAgentDdpg::Create(o);
  if (setup) setup(*algo);
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(9);
  for (int u = 0; u < rounds; ++u) {
    std::vector<Batch> batches;
    for (int k = 0; k < algo->num_agents() * o.critic_steps; ++k) {
      batches.push_back(RandomBatch(gen, o.obs_dims, 32));
    }
    algo->Update(batches);
  }
  return Flats(*algo);
}

// The second critic started as a copy of the first (and its target of the first's target):
// the minimum is then Q1' itself and both critics take the same steps, so every other network
// is that of the run without twin critics, bit for bit, for each rule.
TEST(TwinCriticsTest, ASecondCriticEqualToTheFirstChangesNothingElseForEveryRule) {
  for (Rule rule : {Rule::kMaddpg, Rule::kM3ddpg, Rule::kRmaddpg}) {
    SCOPED_TRACE(static_cast<int>(rule));
    DdpgOptions plain = Tag(rule);
    plain.m3ddpg_adv_eps = 0.05;
    DdpgOptions twin = plain;
    twin.twin_critics = true;
    std::vector<torch::Tensor> with = RunRounds(twin, 3, [](MultiAgentDdpg& m) {
      for (int i = 0; i < m.num_agents(); ++i) {
        models::CopyParameters(*m.critic(i), *m.critic2(i));
        models::CopyParameters(*m.target_critic(i), *m.target_critic2(i));
      }
    });
    const std::vector<torch::Tensor> without = RunRounds(plain, 3);
    std::vector<torch::Tensor> rest;  // Without each agent's critic2 and target_critic2.
    const size_t per_agent = with.size() / 4;
    for (size_t k = 0; k < with.size(); ++k) {
      if (k % per_agent != 4 && k % per_agent != 5) rest.push_back(with[k]);
    }
    EXPECT_TRUE(Same(rest, without));
  }
}

// policy_delay 3: the critics step every round; the actors step and every target network
// moves on rounds 3 and 6 only; between them the reported actor loss is the last one.
TEST(PolicyDelayTest, ActorsAndTargetsMoveOnlyOnRoundsDTwoD) {
  DdpgOptions o = Tag(Rule::kRmaddpg);
  o.policy_delay = 3;
  o.twin_critics = true;
  auto algo = *MultiAgentDdpg::Create(o);
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(10);
  double last_actor_loss = 0;
  for (int round = 1; round <= 6; ++round) {
    SCOPED_TRACE(round);
    const torch::Tensor actor = algo->actor(3)->flat().clone();
    std::vector<torch::Tensor> targets;
    for (models::Mlp* net :
         {&algo->target_actor(3), &algo->target_critic(3), &algo->target_critic2(3),
          &algo->target_nature(3), &algo->target_reward_model(3)}) {
      targets.push_back((*net)->flat().clone());
    }
    const torch::Tensor critic = algo->critic(3)->flat().clone();
    const UpdateStats stats = algo->Update({RandomBatch(gen, o.obs_dims, 32)});
    const bool actor_round = round % 3 == 0;
    EXPECT_EQ(algo->critic_steps(3), round);
    EXPECT_EQ(algo->actor_steps(3), round / 3);
    EXPECT_FALSE(torch::equal(algo->critic(3)->flat(), critic));
    EXPECT_EQ(torch::equal(algo->actor(3)->flat(), actor), !actor_round);
    size_t k = 0;
    for (models::Mlp* net :
         {&algo->target_actor(3), &algo->target_critic(3), &algo->target_critic2(3),
          &algo->target_nature(3), &algo->target_reward_model(3)}) {
      EXPECT_EQ(torch::equal((*net)->flat(), targets[k++]), !actor_round) << k;
    }
    if (actor_round) {
      EXPECT_NE(stats.actor_loss[3], last_actor_loss);
      last_actor_loss = stats.actor_loss[3];
    } else {
      EXPECT_EQ(stats.actor_loss[3], last_actor_loss);
    }
  }
}

// Every remedy on at once (twin critics, smoothing from the seeded generator, delay 2, two
// critic steps; and the quantile critic instead of the twins): parallel rounds give the same
// result on 1, 2 and 4 threads, and a resume from a checkpoint taken between actor rounds
// continues bit for bit (the second critic, its optimizer and the round count included).
TEST(RemediesTest, ParallelRoundsAndResumesAreExactWithEveryRemedy) {
  for (bool quantiles : {false, true}) {
    SCOPED_TRACE(quantiles ? "quantile critic" : "twin critics");
    DdpgOptions o = Tag(Rule::kRmaddpg);
    o.twin_critics = !quantiles;
    o.critic_quantiles = quantiles ? 4 : 0;
    o.target_smoothing_sigma = 0.2;
    o.policy_delay = 2;
    o.critic_steps = 2;
    o.parallel_agents = true;
    std::vector<torch::Tensor> first;
    for (int threads : {1, 2, 4}) {
      o.threads = threads;
      const std::vector<torch::Tensor> run = RunRounds(o, 3);
      if (first.empty()) first = run;
      EXPECT_TRUE(Same(run, first)) << threads << " threads";
    }
    o.parallel_agents = false;
    const std::string path = ::testing::TempDir() + "rmarl_remedies.ckpt";
    at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(12);
    std::vector<std::vector<Batch>> rounds(4);
    for (auto& round : rounds) {
      for (int k = 0; k < 8; ++k) round.push_back(RandomBatch(gen, o.obs_dims, 32));
    }
    auto straight = *MultiAgentDdpg::Create(o);
    straight->Update(rounds[0]);
    ASSERT_TRUE(straight->Save(path).ok());
    for (int u = 1; u < 4; ++u) straight->Update(rounds[u]);
    DdpgOptions other = o;
    other.seed = 77;
    auto resumed = *MultiAgentDdpg::Create(other);
    ASSERT_TRUE(resumed->Load(path).ok());
    for (int u = 1; u < 4; ++u) resumed->Update(rounds[u]);
    EXPECT_TRUE(Same(Flats(*straight), Flats(*resumed)));
    EXPECT_EQ(resumed->actor_steps(0), 2);
    EXPECT_EQ(resumed->critic_steps(0), 8);
  }
}

TEST(RemediesTest, CheckpointsHoldTheSecondCriticAndThePolicyExportDoesNot) {
  const std::string twin_path = ::testing::TempDir() + "rmarl_twin.ckpt";
  const std::string plain_path = ::testing::TempDir() + "rmarl_plain.ckpt";
  DdpgOptions o = Tag(Rule::kMaddpg);
  auto plain = *MultiAgentDdpg::Create(o);
  ASSERT_TRUE(plain->Save(plain_path).ok());
  o.twin_critics = true;
  auto twin = *MultiAgentDdpg::Create(o);
  ASSERT_TRUE(twin->Save(twin_path).ok());
  EXPECT_THAT(twin->Load(plain_path),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("agent0.critic2")));
  models::NamedTensors twin_export, plain_export;
  twin->ExportPolicies(&twin_export);
  plain->ExportPolicies(&plain_export);
  ASSERT_EQ(twin_export.size(), plain_export.size());
  for (int k = 0; k < twin_export.size(); ++k) {
    EXPECT_EQ(twin_export[k].name(), plain_export[k].name());
  }
  o.twin_critics = false;
  o.critic_quantiles = 5;
  auto quantile = *MultiAgentDdpg::Create(o);
  EXPECT_THAT(quantile->Load(plain_path),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("agent0.critic.out.weight has shape [1, 64], this run needs "
                                 "[5, 64]")));
}

v1::ExperimentConfig Spread(const std::string& algorithm, std::vector<std::string> overrides) {
  overrides.insert(overrides.end(),
                   {"algorithm.agents=" + algorithm, "algorithm.adversaries=" + algorithm});
  return *ParseExperimentConfig("", overrides);
}

// The options at their default values, written out, against a config without them: the same
// options and the same networks after three rounds, bit for bit, for every rule.
TEST(RemediesTest, DefaultsWrittenOutAreBitForBitTheUnsetOptions) {
  const std::vector<std::string> defaults = {
      "algorithm.twin_critics=false",        "algorithm.target_smoothing_sigma=0",
      "algorithm.target_smoothing_clip=0.5", "algorithm.policy_delay=1",
      "algorithm.critic_quantiles=0",        "algorithm.critic_steps_per_update=1"};
  for (const std::string algorithm : {"MADDPG", "M3DDPG", "RMADDPG"}) {
    SCOPED_TRACE(algorithm);
    const v1::ExperimentConfig unset = Spread(algorithm, {});
    const v1::ExperimentConfig set = Spread(algorithm, defaults);
    EXPECT_FALSE(unset.algorithm().has_policy_delay());
    EXPECT_TRUE(set.algorithm().has_policy_delay());
    const std::vector<int64_t> dims = {18, 18, 18};
    const std::vector<bool> adversary = {false, false, false};
    const DdpgOptions a = DdpgOptions::FromConfig(unset, dims, adversary);
    const DdpgOptions b = DdpgOptions::FromConfig(set, dims, adversary);
    EXPECT_FALSE(a.twin_critics);
    EXPECT_EQ(a.target_smoothing_sigma, 0.0);
    EXPECT_EQ(a.target_smoothing_clip, 0.5);
    EXPECT_EQ(a.policy_delay, 1);
    EXPECT_EQ(a.critic_quantiles, 0);
    EXPECT_EQ(a.critic_steps, 1);
    EXPECT_TRUE(Same(RunRounds(a, 3), RunRounds(b, 3)));
    EXPECT_EQ(RoundBatches(set), 3);
    EXPECT_DOUBLE_EQ(EffectiveRateLimiter(set).samples_per_insert(), 3 * 1024 / 100.0);
  }
}

TEST(RemediesTest, CriticStepsScaleTheRoundAndTheReferenceSchedule) {
  const v1::ExperimentConfig c = Spread("MADDPG", {"algorithm.critic_steps_per_update=2"});
  EXPECT_EQ(RoundBatches(c), 6);
  EXPECT_DOUBLE_EQ(EffectiveRateLimiter(c).samples_per_insert(), 6 * 1024 / 100.0);
  EXPECT_EQ(DdpgOptions::FromConfig(c, {18, 18, 18}, {false, false, false}).critic_steps, 2);
}

TEST(RemediesTest, BadValuesAreConfigErrorsNamingTheField) {
  struct Case {
    std::vector<std::string> overrides;
    std::vector<std::string> named;
  };
  const std::vector<Case> cases = {
      {{"algorithm.critic_quantiles=-1"}, {"algorithm.critic_quantiles", "-1"}},
      {{"algorithm.critic_quantiles=5000"}, {"algorithm.critic_quantiles"}},
      {{"algorithm.policy_delay=0"}, {"algorithm.policy_delay", "got 0"}},
      {{"algorithm.target_smoothing_sigma=-0.1"}, {"algorithm.target_smoothing_sigma", "-0.1"}},
      {{"algorithm.target_smoothing_sigma=nan"}, {"algorithm.target_smoothing_sigma"}},
      {{"algorithm.target_smoothing_clip=0"}, {"algorithm.target_smoothing_clip", "> 0"}},
      {{"algorithm.target_smoothing_clip=-1"}, {"algorithm.target_smoothing_clip"}},
      {{"algorithm.critic_steps_per_update=0"}, {"algorithm.critic_steps_per_update", "got 0"}},
      {{"algorithm.critic_steps_per_update=6"},  // 6 x 3 agents x 1024 rows > 16,384.
       {"algorithm.critic_steps_per_update", "limits.max_sample_rows"}},
      {{"algorithm.twin_critics=true", "algorithm.critic_quantiles=8"},
       {"algorithm.twin_critics", "algorithm.critic_quantiles"}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.overrides[0]);
    const absl::StatusOr<v1::ExperimentConfig> config = ParseExperimentConfig("", c.overrides);
    ASSERT_FALSE(config.ok());
    EXPECT_EQ(config.status().code(), absl::StatusCode::kInvalidArgument);
    for (const std::string& s : c.named) EXPECT_THAT(config.status().message(), HasSubstr(s));
  }
  EXPECT_TRUE(ParseExperimentConfig(
                  "", {"algorithm.twin_critics=true", "algorithm.target_smoothing_sigma=0.2",
                       "algorithm.policy_delay=2", "algorithm.critic_steps_per_update=5"})
                  .ok());
  EXPECT_TRUE(ParseExperimentConfig("", {"algorithm.critic_quantiles=32"}).ok());
}

TEST(RemediesTest, BadOptionsAreRefusedNamingTheConfigField) {
  auto refused = [](const std::function<void(DdpgOptions*)>& set) {
    DdpgOptions o = Tag(Rule::kMaddpg);
    set(&o);
    return MultiAgentDdpg::Create(o).status();
  };
  EXPECT_THAT(
      refused([](DdpgOptions* o) { o->critic_quantiles = -1; }),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("algorithm.critic_quantiles")));
  EXPECT_THAT(refused([](DdpgOptions* o) { o->policy_delay = 0; }),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("algorithm.policy_delay")));
  EXPECT_THAT(
      refused([](DdpgOptions* o) { o->target_smoothing_sigma = -1; }),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("algorithm.target_smoothing_sigma")));
  EXPECT_THAT(
      refused([](DdpgOptions* o) { o->target_smoothing_clip = 0; }),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("algorithm.target_smoothing_clip")));
  EXPECT_THAT(
      refused([](DdpgOptions* o) { o->critic_steps = 0; }),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("algorithm.critic_steps_per_update")));
  EXPECT_THAT(
      refused([](DdpgOptions* o) {
        o->twin_critics = true;
        o->critic_quantiles = 2;
      }),
      StatusIs(absl::StatusCode::kInvalidArgument, AllOf(HasSubstr("algorithm.twin_critics"),
                                                         HasSubstr("algorithm.critic_quantiles"))));
}

}  // namespace
}  // namespace rmarl::learner
