// The nature study's variants (results/2026-12-14-nature-study), each against a hand
// computation on the tiny batch of hand_nets.h: what the critic target receives, and what the
// nature's parts are trained on.
#include <torch/torch.h>

#include <cmath>

#include "config/config.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "learner/multi_agent_ddpg.h"
#include "tests/learner/hand_nets.h"

namespace rmarl::learner {
namespace {

double OutBias(models::Mlp& m) { return m->named_parameters()["out.bias"].item<double>(); }

TEST(NatureVariantsTest, BoxWithRhoZeroHandsTheCriticTheTargetRewardModel) {
  DdpgOptions o = TinyRuleOptions(Rule::kRmaddpg);
  o.nature_rho = 0.0;
  auto algo = *MultiAgentDdpg::Create(o);
  FillAll(*algo);
  FillWeights(algo->target_reward_model(0), 8.2);
  FillWeights(algo->target_nature(0), 9.4);  // Must not matter: rho = 0.
  const Batch b = TinyBatch();
  const Net model(algo->target_reward_model(0));
  std::vector<double> expected;
  for (int64_t s = 0; s < kB; ++s) expected.push_back(model(JointInput(b, s))[0]);
  const auto r_nat = ToDoubles(algo->NatureReward(0, b, /*target=*/true));
  for (int64_t s = 0; s < kB; ++s) EXPECT_NEAR(r_nat[s], expected[s], 1e-5) << s;
  const double loss = HandCriticLoss(*algo, b, expected);
  EXPECT_NEAR(algo->Update({b}).critic_loss[0], loss, 1e-5);
}

TEST(NatureVariantsTest, PenalizedTargetAndLossByHand) {
  DdpgOptions o = TinyRuleOptions(Rule::kRmaddpg);
  o.nature_form = NatureForm::kPenalized;
  auto algo = *MultiAgentDdpg::Create(o);
  FillAll(*algo);
  FillWeights(algo->nature(0), 7.3);
  FillWeights(algo->target_nature(0), 5.5);
  EXPECT_FALSE(algo->reward_model(0)) << "PENALIZED has no reward model";
  const Batch b = TinyBatch();
  const Net nature(algo->nature(0)), target(algo->target_nature(0));
  const auto r = ToDoubles(b.agents[0].reward);
  std::vector<double> y_reward;
  double nature_loss = 0;
  for (int64_t s = 0; s < kB; ++s) {
    const auto x = JointInput(b, s);
    y_reward.push_back(target(x)[0]);  // The critic's reward is N'(x, a) itself.
    const double n = nature(x)[0];
    // mean N + mean (N - r~)^2 / (2 rho), rho = 1.5.
    nature_loss += (n + (n - r[s]) * (n - r[s]) / (2 * 1.5)) / kB;
  }
  const double critic_loss = HandCriticLoss(*algo, b, y_reward);
  const UpdateStats stats = algo->Update({b});
  EXPECT_NEAR(stats.critic_loss[0], critic_loss, 1e-5);
  EXPECT_NEAR(stats.nature_loss[0], nature_loss, 1e-5);
}

TEST(NatureVariantsTest, PenalizedNatureSettlesAtTheSetsLowerEdge) {
  // The minimiser of N + (N - r)^2 / (2 rho) is r - rho: inside [r - rho, r + rho].
  DdpgOptions o = TinyRuleOptions(Rule::kRmaddpg);
  o.nature_form = NatureForm::kPenalized;
  o.nature_rho = 1.5;
  auto algo = *MultiAgentDdpg::Create(o);
  Batch b = TinyBatch();
  for (AgentBatch& a : b.agents) a.reward = torch::full({kB}, 1.0);
  for (int k = 0; k < 1500; ++k) algo->Update({b});
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> x;
  for (const AgentBatch& a : b.agents) x.push_back(a.obs);
  for (const AgentBatch& a : b.agents) x.push_back(a.action);
  const torch::Tensor n = algo->nature(0)->forward(torch::cat(x, 1)).squeeze(-1);
  for (int64_t s = 0; s < kB; ++s) EXPECT_NEAR(n[s].item<double>(), 1.0 - 1.5, 0.05) << s;
}

TEST(NatureVariantsTest, FixedTrainingCopiesTargetsAndUsesItsOwnRates) {
  DdpgOptions o = TinyRuleOptions(Rule::kRmaddpg);
  o.nature_target_init_copy = true;
  o.lr_reward_model = 0.02;
  o.lr_nature = 0.001;
  auto algo = *MultiAgentDdpg::Create(o);
  for (int i = 0; i < 2; ++i) {
    for (auto [online, target] : {std::pair{algo->reward_model(i), algo->target_reward_model(i)},
                                  std::pair{algo->nature(i), algo->target_nature(i)}}) {
      const auto a = online->parameters(), t = target->parameters();
      for (size_t k = 0; k < a.size(); ++k) EXPECT_TRUE(torch::equal(a[k], t[k])) << i << k;
    }
    // The preset's own targets stay independent.
    EXPECT_FALSE(
        torch::equal(algo->actor(i)->parameters()[0], algo->target_actor(i)->parameters()[0]));
  }
  FillWeights(algo->reward_model(0), 6.1);
  const Batch b = TinyBatch();
  const Net model(algo->reward_model(0));
  const auto r = ToDoubles(b.agents[0].reward);
  double residual = 0;  // d/d out.bias of mean (Rhat - r~)^2 is 2 * mean(Rhat - r~).
  for (int64_t s = 0; s < kB; ++s) residual += (model(JointInput(b, s))[0] - r[s]) / kB;
  const double model_bias = OutBias(algo->reward_model(0));
  const double nature_bias = OutBias(algo->nature(0));
  algo->Update({b});
  // Adam's first step moves every parameter with a gradient by lr * g / (|g| + eps) ~ lr.
  EXPECT_NEAR(OutBias(algo->reward_model(0)) - model_bias, residual > 0 ? -0.02 : 0.02, 1e-6);
  // The adversarial head descends on rho * tanh(M): its output bias goes down by lr_nature.
  EXPECT_NEAR(OutBias(algo->nature(0)) - nature_bias, -0.001, 1e-6);
}

TEST(NatureVariantsTest, TeamRewardModelIsSharedAndFitToTheTeamMean) {
  DdpgOptions o = TinyRuleOptions(Rule::kRmaddpg);
  o.adversary = {false, false};
  o.shared_reward = true;
  o.reward_model_per_team = true;
  o.lr_reward_model = 0.02;
  auto algo = *MultiAgentDdpg::Create(o);
  EXPECT_EQ(algo->reward_group(0), (std::vector<int>{0, 1}));
  EXPECT_EQ(algo->reward_group(1), (std::vector<int>{0, 1}));
  EXPECT_EQ(algo->reward_model(0).get(), algo->reward_model(1).get());
  Batch b = TinyBatch();
  const Net model(algo->reward_model(0));
  double m = 0;
  for (int64_t s = 0; s < kB; ++s) m += model(JointInput(b, s))[0] / kB;
  // Agent 0's own reward lies above the model (its fit would raise the output), the team mean
  // below it (its fit lowers the output).
  b.agents[0].reward = torch::full({kB}, m + 1.0);
  b.agents[1].reward = torch::full({kB}, m - 3.0);
  const double bias = OutBias(algo->reward_model(0));
  const double target_bias = OutBias(algo->target_reward_model(0));
  algo->Update({b});
  // One Adam step (the owner's) per round, towards the mean: down by lr.
  const double moved = OutBias(algo->reward_model(0));
  EXPECT_NEAR(moved - bias, -0.02, 1e-6);
  EXPECT_NEAR(OutBias(algo->target_reward_model(0)), 0.99 * target_bias + 0.01 * moved, 1e-7);
  // Exactly the step of a per-agent model fit to the pre-averaged reward (the same
  // initialization: agent 0's model is drawn first either way).
  DdpgOptions alone = o;
  alone.reward_model_per_team = false;
  auto reference = *MultiAgentDdpg::Create(alone);
  Batch averaged = TinyBatch();
  averaged.agents[0].reward = torch::full({kB}, m - 1.0);  // The mean of m + 1 and m - 3.
  averaged.agents[1].reward = b.agents[1].reward;
  reference->Update({averaged});
  const auto team_params = algo->reward_model(0)->parameters();
  const auto ref_params = reference->reward_model(0)->parameters();
  for (size_t k = 0; k < team_params.size(); ++k) {
    EXPECT_TRUE(torch::allclose(team_params[k], ref_params[k], 1e-6, 1e-7)) << k;
  }
  // Without a shared reward every agent keeps its own model.
  o.shared_reward = false;
  auto separate = *MultiAgentDdpg::Create(o);
  EXPECT_EQ(separate->reward_group(1), (std::vector<int>{1}));
  EXPECT_NE(separate->reward_model(0).get(), separate->reward_model(1).get());
}

TEST(NatureVariantsTest, NextStateRewardModelReadsTheNextObservations) {
  DdpgOptions o = TinyRuleOptions(Rule::kRmaddpg);
  o.reward_model_next_state = true;
  auto algo = *MultiAgentDdpg::Create(o);
  FillWeights(algo->reward_model(0), 6.1);
  FillWeights(algo->nature(0), 7.3);
  const Batch b = TinyBatch();
  const Net model(algo->reward_model(0)), nature(algo->nature(0));
  ASSERT_EQ(model.layers[0].in, 2 * kObs);
  const auto r_nat = ToDoubles(algo->NatureReward(0, b, /*target=*/false));
  for (int64_t s = 0; s < kB; ++s) {
    const auto next = Concat({Row(b.agents[0].next_obs, s), Row(b.agents[1].next_obs, s)});
    EXPECT_NEAR(r_nat[s], model(next)[0] + 1.5 * std::tanh(nature(JointInput(b, s))[0]), 1e-5);
  }
}

TEST(NatureVariantsTest, BallRewardIsTheClosedFormWorstCaseAgainstTheTargetPolicies) {
  DdpgOptions o = TinyRuleOptions(Rule::kRmaddpg);
  o.nature_form = NatureForm::kModelBall;
  auto algo = *MultiAgentDdpg::Create(o);
  EXPECT_FALSE(algo->nature(0)) << "the ball's worst case needs no adversarial network";
  FillAll(*algo);
  FillWeights(algo->target_reward_model(0), 8.2);
  const Batch b = TinyBatch();
  const Net model(algo->target_reward_model(0)), t_actor0(algo->target_actor(0)),
      t_actor1(algo->target_actor(1));
  std::vector<double> expected;
  for (int64_t s = 0; s < kB; ++s) {
    // r*(a) = Rhat(s, a) - rho * pi(a|s) / |pi(.|s)|_2, pi = the product of the agents' policies.
    double weight = 1;
    for (int j = 0; j < 2; ++j) {
      const auto p = Softmax((j == 0 ? t_actor0 : t_actor1)(Row(b.agents[j].obs, s)));
      const auto a = Row(b.agents[j].action, s);
      double dot = 0, norm2 = 0;
      for (int k = 0; k < kAct; ++k) {
        dot += a[k] * p[k];
        norm2 += p[k] * p[k];
      }
      weight *= dot / std::sqrt(norm2);
    }
    EXPECT_GT(weight, 0);
    EXPECT_LE(weight, 1);
    expected.push_back(model(JointInput(b, s))[0] - 1.5 * weight);
  }
  const auto r_nat = ToDoubles(algo->NatureReward(0, b, /*target=*/true));
  for (int64_t s = 0; s < kB; ++s) EXPECT_NEAR(r_nat[s], expected[s], 1e-5) << s;
  const double loss = HandCriticLoss(*algo, b, expected);
  EXPECT_NEAR(algo->Update({b}).critic_loss[0], loss, 1e-5);
}

TEST(NatureVariantsTest, TheLearnerAcceptsEveryConfigTheLoaderAccepts) {
  // PENALIZED at lambda 0 is an error only when some team uses R-MADDPG.
  for (const char* algo : {"MADDPG", "M3DDPG"}) {
    absl::StatusOr<v1::ExperimentConfig> c = ParseExperimentConfig(
        "", {"env.reward_uncertainty.lambda=0", "algorithm.nature_form=PENALIZED",
             std::string("algorithm.agents=") + algo, std::string("algorithm.adversaries=") + algo,
             "env.scenario=simple_push"});
    ASSERT_TRUE(c.ok()) << c.status();
    EXPECT_TRUE(MultiAgentDdpg::Create(DdpgOptions::FromConfig(*c, {8, 19}, {true, false})).ok())
        << algo;
  }
  absl::StatusOr<v1::ExperimentConfig> bad = ParseExperimentConfig(
      "", {"env.reward_uncertainty.lambda=0", "algorithm.nature_form=PENALIZED"});
  EXPECT_FALSE(bad.ok());
}

TEST(NatureVariantsTest, ConfigMapsEveryVariantField) {
  v1::ExperimentConfig c = *ParseExperimentConfig(
      "", {"env.scenario=simple_spread", "env.reward_uncertainty.lambda=2",
           "algorithm.nature_form=MODEL_BALL", "algorithm.nature_rho=0.5",
           "algorithm.lr_reward_model=0.03", "algorithm.nature_target_init_copy=true",
           "algorithm.reward_model_scope=PER_TEAM", "algorithm.reward_model_input=NEXT_STATE"});
  DdpgOptions o = DdpgOptions::FromConfig(c, {18, 18, 18}, {false, false, false});
  EXPECT_EQ(o.nature_form, NatureForm::kModelBall);
  EXPECT_DOUBLE_EQ(o.nature_rho, 0.5);  // Set explicitly: not kappa * lambda = 4.
  EXPECT_DOUBLE_EQ(o.lr_reward_model, 0.03);
  EXPECT_TRUE(o.nature_target_init_copy);
  EXPECT_TRUE(o.reward_model_per_team);
  EXPECT_TRUE(o.reward_model_next_state);
  EXPECT_TRUE(o.shared_reward);
  c.mutable_algorithm()->clear_nature_rho();
  EXPECT_DOUBLE_EQ(DdpgOptions::FromConfig(c, {18, 18, 18}, {false, false, false}).nature_rho, 4.0);
  c.mutable_env()->set_scenario("simple_push");
  EXPECT_FALSE(DdpgOptions::FromConfig(c, {8, 19}, {true, false}).shared_reward);
}

}  // namespace
}  // namespace rmarl::learner
