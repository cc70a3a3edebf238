// Episode metrics of the paper's tables. Where the reference records benchmark data, the
// metrics are checked against values derived from the reference trajectories themselves.
#include <cmath>
#include <string>

#include "envs/env.h"
#include "envs/golden.h"
#include "gtest/gtest.h"

namespace rmarl::envs {
namespace {

GoldenEpisode Load(const std::string& name) {
  absl::StatusOr<GoldenEpisode> ep =
      LoadGoldenEpisode(std::string(RMARL_TEST_DATA_DIR) + "/mpe_golden/" + name);
  EXPECT_TRUE(ep.ok()) << ep.status();
  return *ep;
}

// Replays a reference episode, calling check(env, step record) after every step.
template <typename F>
void Replay(const GoldenEpisode& ep, F check) {
  auto env = *Env::Create(ep.scenario);
  ASSERT_TRUE(env->LoadState(ep.initial_state).ok());
  for (const GoldenStep& s : ep.steps) {
    std::vector<double> joint;
    for (const auto& a : s.actions) joint.insert(joint.end(), a.begin(), a.end());
    ASSERT_TRUE(env->Step(joint).ok());
    check(*env, s);
  }
}

class SpreadMetricsTest : public testing::TestWithParam<const char*> {};

TEST_P(SpreadMetricsTest, AgreeWithTheReferenceBenchmarkRecords) {
  double occupied_sum = 0, collisions = 0;
  Replay(Load(GetParam()), [&](const Env& env, const GoldenStep& s) {
    // Reference tuples: (rew, collisions incl. self, min_dists, occupied_landmarks).
    double pair_count = 0;
    for (const auto& b : s.benchmark) pair_count += b[1] - 1;  // Drop the self-collision.
    collisions += pair_count / 2;                              // Each pair counted twice.
    occupied_sum += s.benchmark[0][3];
    const std::vector<double>& m = env.episode().metrics;
    EXPECT_EQ(m[0], s.benchmark[0][3] == 3 ? 1.0 : 0.0);
    EXPECT_EQ(m[1], s.benchmark[0][2]);
    EXPECT_NEAR(m[2], occupied_sum / s.t, 1e-12);
    EXPECT_EQ(m[3], collisions);
  });
  EXPECT_GT(collisions + occupied_sum, 0) << "the file should exercise the metrics";
}

INSTANTIATE_TEST_SUITE_P(Files, SpreadMetricsTest,
                         testing::Values("simple_spread_0.json", "simple_spread_1.json",
                                         "simple_spread_7.json", "simple_spread_42.json"),
                         [](const testing::TestParamInfo<const char*>& p) {
                           std::string name = p.param;
                           return name.substr(0, name.find('.'));  // "simple_spread_7".
                         });

TEST(TagMetricsTest, PreyTouchesAgreeWithTheReferenceBenchmarkRecords) {
  double total = 0;
  for (const char* file :
       {"simple_tag_0.json", "simple_tag_1.json", "simple_tag_7.json", "simple_tag_42.json"}) {
    double touches = 0;
    Replay(Load(file), [&](const Env& env, const GoldenStep& s) {
      for (int a = 0; a < 3; ++a) touches += s.benchmark[a][0];  // Prey touching adversary a.
      EXPECT_EQ(env.episode().metrics[0], touches) << file << " t=" << s.t;
    });
    total += touches;
  }
  EXPECT_GT(total, 0) << "the directed episodes force some touches";
}

EntityState At(double x, double y) {
  EntityState e;
  e.pos = Vec2(x, y);
  return e;
}

TEST(PushMetricsTest, CountsStepsOnTheTargetPerRole) {
  auto env = *Env::Create("keep_away");
  WorldState s;
  s.goal = 1;
  s.agents = {At(-0.8, -0.8), At(0.52, 0.5)};  // Adversary far; agent touching the goal.
  s.landmarks = {At(-0.5, 0.5), At(0.5, 0.5)};
  ASSERT_TRUE(env->LoadState(s).ok());
  const std::vector<double> still(10, 0.0);
  for (int t = 0; t < 4; ++t) ASSERT_TRUE(env->Step(still).ok());
  EXPECT_EQ(env->episode().metrics, (std::vector<double>{4.0, 0.0}));
}

TEST(AdversaryMetricsTest, SuccessAtTheCurrentStepAndDistanceToTheNonTarget) {
  auto env = *Env::Create("physical_deception");
  WorldState s;
  s.goal = 0;
  s.agents = {At(0.9, -0.9), At(-0.5, 0.1), At(0.5, 0.6)};
  s.landmarks = {At(-0.5, 0.0), At(0.5, 0.0)};
  ASSERT_TRUE(env->LoadState(s).ok());
  ASSERT_TRUE(env->Step(std::vector<double>(15, 0.0)).ok());
  const std::vector<double>& m = env->episode().metrics;
  EXPECT_EQ(m[0], 1.0);           // Agent 1 is 0.1 from the goal (< 0.15 + 0.08).
  EXPECT_EQ(m[1], 0.0);           // The adversary is far from it.
  EXPECT_NEAR(m[2], 0.6, 1e-12);  // Agent 2 to landmark 1.
  // The adversary moves onto the goal: success flips at the step it arrives.
  s.agents[0] = At(-0.6, 0.05);
  ASSERT_TRUE(env->LoadState(s).ok());
  ASSERT_TRUE(env->Step(std::vector<double>(15, 0.0)).ok());
  EXPECT_EQ(env->episode().metrics[1], 1.0);
}

TEST(SpreadMetricsSuccessTest, AllLandmarksCoveredIsSuccess) {
  auto env = *Env::Create("cooperative_navigation");
  WorldState s;
  s.agents = {At(-1.0, 0.0), At(1.0, 0.0), At(0.0, 1.5)};
  s.landmarks = {At(-1.0, 0.05), At(1.0, 0.0), At(0.0, 1.5)};
  ASSERT_TRUE(env->LoadState(s).ok());
  ASSERT_TRUE(env->Step(std::vector<double>(15, 0.0)).ok());
  const std::vector<double>& m = env->episode().metrics;
  EXPECT_EQ(m[0], 1.0);
  EXPECT_NEAR(m[1], 0.05, 1e-12);
  EXPECT_EQ(m[2], 3.0);
  EXPECT_EQ(m[3], 0.0);
  EXPECT_EQ(m[4], 1.0);
}

// covered_any_step: every landmark overlapped (distance < 0.15 + 0.05) at some step, kept
// after the agents leave; success needs all within 0.1 at the current step.
TEST(SpreadMetricsSuccessTest, CoverAtAnyStepUsesTheOverlapAndIsKept) {
  auto env = *Env::Create("cooperative_navigation");
  WorldState s;
  s.agents = {At(-1.0, 0.0), At(1.0, 0.0), At(0.0, 1.5)};
  s.agents[0].vel = Vec2(0.0, -1.0);  // Moves 0.075 down in step 1, 0.05625 in step 2.
  s.landmarks = {At(-1.0, 0.12), At(1.0, 0.0), At(0.0, 1.5)};
  ASSERT_TRUE(env->LoadState(s).ok());
  const std::vector<double> still(15, 0.0);
  ASSERT_TRUE(env->Step(still).ok());  // Landmark 0 is 0.195 from agent 0: covered, not occupied.
  EXPECT_EQ(env->episode().metrics[0], 0.0);
  EXPECT_EQ(env->episode().metrics[4], 1.0);
  ASSERT_TRUE(env->Step(still).ok());  // 0.25125 away now: no longer covered, still counted.
  EXPECT_NEAR(env->episode().metrics[1], 0.12 + 0.075 + 0.05625, 1e-12);
  EXPECT_EQ(env->episode().metrics[4], 1.0);
  // Never all covered: landmark 2 stays 0.3 from every agent.
  s.agents[0].vel = Vec2::Zero();
  s.landmarks[2] = At(0.0, 1.8);
  ASSERT_TRUE(env->LoadState(s).ok());
  for (int t = 0; t < 3; ++t) ASSERT_TRUE(env->Step(still).ok());
  EXPECT_EQ(env->episode().metrics[4], 0.0);
}

}  // namespace
}  // namespace rmarl::envs
