// The learner's rate window and progress line, with explicit times.
#include "learner/progress_meter.h"

#include <cmath>

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace rmarl::learner {
namespace {

const absl::Time kT0 = absl::FromUnixSeconds(1'000'000);

TEST(ProgressMeterTest, NoRatesUntilTwoSamples) {
  ProgressMeter m;
  EXPECT_FALSE(m.rates().has_value());
  m.Sample(kT0, 0, 0);
  EXPECT_FALSE(m.rates().has_value());
  m.Sample(kT0 + absl::Seconds(2), 100, 5000);
  ASSERT_TRUE(m.rates().has_value());
  EXPECT_DOUBLE_EQ(m.rates()->updates_per_s, 50.0);
  EXPECT_DOUBLE_EQ(m.rates()->env_steps_per_s, 2500.0);
}

TEST(ProgressMeterTest, SamplesCloserThanTheSpacingAreIgnored) {
  ProgressMeter m(absl::Seconds(10), absl::Seconds(1));
  m.Sample(kT0, 0, 0);
  m.Sample(kT0 + absl::Milliseconds(500), 1000, 1000);  // Ignored.
  EXPECT_FALSE(m.rates().has_value());
  m.Sample(kT0 + absl::Seconds(1), 10, 20);
  EXPECT_DOUBLE_EQ(m.rates()->updates_per_s, 10.0);
}

TEST(ProgressMeterTest, RatesCoverTheLastWindowOnly) {
  ProgressMeter m(absl::Seconds(10), absl::Seconds(1));
  // 100 updates/s for 20 s, then 10 updates/s for 20 s: one sample a second.
  uint64_t u = 0;
  for (int s = 0; s <= 40; ++s) {
    m.Sample(kT0 + absl::Seconds(s), u, 2 * u);
    u += s < 20 ? 100 : 10;
  }
  EXPECT_DOUBLE_EQ(m.rates()->updates_per_s, 10.0);
  EXPECT_DOUBLE_EQ(m.rates()->env_steps_per_s, 20.0);
}

TEST(ProgressLineTest, NamesCountersRatesActorsAndTeams) {
  v1::TrainingStatus board;
  board.set_live_actors(2);
  board.add_actors();
  board.add_actors();
  board.add_actors();
  v1::TeamStatus* t = board.add_teams();
  t->set_team("agents");
  t->set_mean_true_return(-12.345);
  t->set_mean_noisy_return(-13.0);
  EXPECT_EQ(ProgressLine(120, 3000, 10000, 4, {12.5, 300.4}, board),
            "120 updates | 3000/10000 env steps | 12.5 upd/s | 300 steps/s | version 4 | actors 2 "
            "live of 3 | agents true -12.35 noisy -13.00");
}

TEST(TrainingMetricRowTest, FollowsTheColumnsAndMarksMissingTeamsNaN) {
  const std::vector<std::string> names = {"agent_success", "agent_min_dist_non_target"};
  const std::vector<obs::MetricColumn> columns = TrainingMetricColumns(names, 2);
  ASSERT_EQ(columns.size(), 20u);
  EXPECT_EQ(columns[0].name, "episodes");
  EXPECT_EQ(columns[6].name, "agents_true_return");
  EXPECT_EQ(columns[9].name, "adversaries_noisy_return");
  EXPECT_EQ(columns[11].name, "agent_min_dist_non_target");
  EXPECT_EQ(columns[12].name, "agent0_critic_loss");
  EXPECT_EQ(columns[15].name, "agent0_nature_loss");
  EXPECT_EQ(columns[16].name, "agent1_critic_loss");
  EXPECT_EQ(columns[18].name, "agent1_q_mean");

  v1::TrainingStatus board;
  board.set_env_steps(5000);
  board.set_updates(40);
  board.add_actors()->set_episodes(120);
  board.add_actors()->set_episodes(80);
  v1::TeamStatus* agents = board.add_teams();
  agents->set_team("agents");
  agents->set_episodes(10);
  agents->set_mean_true_return(-3.5);
  agents->set_mean_noisy_return(-4.0);
  (*agents->mutable_metrics())["agent_success"] = 0.25;
  v1::TeamStatus* adversaries = board.add_teams();
  adversaries->set_team("adversaries");
  adversaries->set_episodes(0);  // Nothing reported in the window yet.
  adversaries->set_mean_true_return(7.0);
  v1::AgentLosses* l = board.add_losses();  // Agent 1 only: agent 0's columns stay NaN.
  l->set_agent(1);
  l->set_critic_loss(0.5);
  l->set_actor_loss(-2.0);
  l->set_q_mean(2.25);
  l->set_nature_loss(0.125);
  const std::vector<double> row = TrainingMetricRow(board, 12.5, {3.0, 400.0}, names, 2);
  ASSERT_EQ(row.size(), columns.size());
  EXPECT_EQ(row[0], 200);
  EXPECT_EQ(row[1], 5000);
  EXPECT_EQ(row[2], 40);
  EXPECT_EQ(row[3], 12.5);
  EXPECT_EQ(row[4], 400.0);
  EXPECT_EQ(row[5], 3.0);
  EXPECT_EQ(row[6], -3.5);
  EXPECT_EQ(row[7], -4.0);
  EXPECT_TRUE(std::isnan(row[8]));
  EXPECT_TRUE(std::isnan(row[9]));
  EXPECT_EQ(row[10], 0.25);
  EXPECT_TRUE(std::isnan(row[11]));  // A metric the team did not report.
  for (int k = 12; k < 16; ++k) EXPECT_TRUE(std::isnan(row[k])) << k;
  EXPECT_EQ(row[16], 0.5);
  EXPECT_EQ(row[17], -2.0);
  EXPECT_EQ(row[18], 2.25);
  EXPECT_EQ(row[19], 0.125);
}

}  // namespace
}  // namespace rmarl::learner
