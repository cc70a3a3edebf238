// The critic probe (training_probe.h): its two formulas by hand, what it measures on real
// runs where the answer is known (the oracle's trained target is the true one; a run without
// noise has one target), and that probing leaves the run itself unchanged.
#include "learner/training_probe.h"

#include <cmath>
#include <filesystem>
#include <fstream>

#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "config/config.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "learner/trainer.h"
#include "tests/testing/status_matchers.h"

namespace rmarl::learner {
namespace {

using ::rmarl::testing::StatusIs;
using ::testing::HasSubstr;

TEST(TrainingProbeTest, BootstrappedReturnsByHand) {
  // G_2 = 3 + 0.5 * 8 = 7, G_1 = 2 + 0.5 * 7 = 5.5, G_0 = 1 + 0.5 * 5.5 = 3.75.
  const std::vector<double> g = BootstrappedReturns({1, 2, 3}, 0.5, 8);
  ASSERT_EQ(g.size(), 3u);
  EXPECT_DOUBLE_EQ(g[0], 3.75);
  EXPECT_DOUBLE_EQ(g[1], 5.5);
  EXPECT_DOUBLE_EQ(g[2], 7);
}

TEST(TrainingProbeTest, RSquaredByHand) {
  // truth mean 2, total 2; residuals 0.25 + 0 + 0.25 = 0.5: R^2 = 0.75.
  EXPECT_DOUBLE_EQ(RSquared({1, 2, 3}, {1.5, 2, 2.5}), 0.75);
  EXPECT_DOUBLE_EQ(RSquared({1, 2, 3}, {1, 2, 3}), 1.0);
  EXPECT_TRUE(std::isnan(RSquared({2, 2}, {1, 3})));
}

v1::ExperimentConfig Small(double lambda, const std::string& algorithm, bool oracle) {
  return *ParseExperimentConfig(
      "", {"env.scenario=simple_push", "algorithm.agents=" + algorithm,
           "algorithm.adversaries=" + algorithm, "algorithm.batch_size=32",
           "algorithm.learning_starts=200", "replay.capacity=5000",
           "replay.max_chunk_transitions=100", "actors.chunk_transitions=64",
           "replay.rate_limiter.min_size_to_sample=200", "replay.rate_limiter.error_buffer=1e9",
           "env.reward_uncertainty.lambda=" + std::to_string(lambda),
           std::string("algorithm.oracle_true_reward=") + (oracle ? "true" : "false")});
}

// Trains 40 episodes; a probe of 8 games every 20 when `diagnose`.
std::string Train(const std::string& name, const v1::ExperimentConfig& c, bool diagnose) {
  const std::string dir = ::testing::TempDir() + name;
  std::filesystem::remove_all(dir);
  TrainerOptions o;
  o.config = c;
  o.max_episodes = 40;
  o.log_every_episodes = 20;
  o.run_dir = dir;
  o.diagnose_every_episodes = diagnose ? 20 : 0;
  o.diagnose_games = 8;
  absl::StatusOr<TrainerResult> r = (*Trainer::Create(o))->Run();
  EXPECT_TRUE(r.ok()) << r.status();
  return dir;
}

std::string Read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// Column `name` of the last row of diagnostics.csv.
double Last(const std::string& dir, const std::string& name) {
  std::ifstream in(dir + "/diagnostics.csv");
  std::string header, line, last;
  std::getline(in, header);
  while (std::getline(in, line)) last = line;
  std::vector<std::string> names = absl::StrSplit(header, ','),
                           values = absl::StrSplit(last, ',');
  for (size_t k = 0; k < names.size(); ++k) {
    if (names[k] == name) return std::stod(values[k]);
  }
  ADD_FAILURE() << "no column " << name;
  return 0;
}

TEST(TrainingProbeTest, ProbingLeavesTheRunAsItWas) {
  const v1::ExperimentConfig c = Small(2, "MADDPG", false);
  const std::string with = Train("rmarl_probe_on", c, true);
  const std::string without = Train("rmarl_probe_off", c, false);
  EXPECT_EQ(Read(with + "/policy.rmpol"), Read(without + "/policy.rmpol"));
  EXPECT_FALSE(std::filesystem::exists(without + "/diagnostics.csv"));
  std::ifstream in(with + "/diagnostics.csv");
  std::string header, line;
  std::getline(in, header);
  EXPECT_EQ(header, absl::StrJoin(ProbeColumnNames(2), ","));
  int rows = 0;
  while (std::getline(in, line)) ++rows;
  EXPECT_EQ(rows, 2);  // Episodes 20 and 40.
}

TEST(TrainingProbeTest, WhatTheTargetIsTrainedOnIsWhatItMeasures) {
  // MADDPG under noise trains on r~: its target's reward is not the true one.
  const std::string noisy = Train("rmarl_probe_noisy", Small(2, "MADDPG", false), true);
  EXPECT_LT(Last(noisy, "agent1_target_reward_r2"), 0.99);
  EXPECT_NE(Last(noisy, "agent1_td_true_mse"), Last(noisy, "agent1_td_trained_mse"));
  EXPECT_TRUE(std::isnan(Last(noisy, "agent1_reward_model_r2")));
  // The oracle trains on R: the two targets are one.
  const std::string oracle = Train("rmarl_probe_oracle", Small(2, "MADDPG", true), true);
  EXPECT_DOUBLE_EQ(Last(oracle, "agent1_target_reward_r2"), 1.0);
  EXPECT_DOUBLE_EQ(Last(oracle, "agent1_td_true_mse"), Last(oracle, "agent1_td_trained_mse"));
  // The agents' oracle alone: the good agent (agent 1) trains on R, the adversary on r~.
  v1::ExperimentConfig agents_only = Small(2, "MADDPG", true);
  agents_only.mutable_algorithm()->set_oracle_team(v1::ORACLE_AGENTS);
  const std::string half = Train("rmarl_probe_oracle_agents", agents_only, true);
  EXPECT_DOUBLE_EQ(Last(half, "agent1_target_reward_r2"), 1.0);
  EXPECT_LT(Last(half, "agent0_target_reward_r2"), 0.99);
  // R-MADDPG has a reward model to score.
  const std::string robust = Train("rmarl_probe_rmaddpg", Small(2, "RMADDPG", false), true);
  EXPECT_FALSE(std::isnan(Last(robust, "agent1_reward_model_r2")));
}

TEST(TrainingProbeTest, BadOptionsAreRefusedByFlag) {
  EXPECT_THAT(TrainingProbe::Create(Small(0, "MADDPG", false), 0),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("--diagnose_games")));
  TrainerOptions o;
  o.config = Small(0, "MADDPG", false);
  o.diagnose_every_episodes = -1;
  EXPECT_THAT(Trainer::Create(o),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("--diagnose_every")));
}

}  // namespace
}  // namespace rmarl::learner
