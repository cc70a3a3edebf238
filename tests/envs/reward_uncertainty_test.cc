#include "envs/reward_uncertainty.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <utility>

#include "envs/env.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/testing/status_matchers.h"

namespace rmarl::envs {
namespace {

using ::rmarl::testing::StatusIs;
using ::testing::HasSubstr;

RewardUncertainty Make(double lambda, double kappa = 2.0) {
  RewardUncertaintyOptions o;
  o.lambda = lambda;
  o.kappa = kappa;
  return RewardUncertainty(o);
}

TEST(RewardUncertaintyTest, TruncatedNormalHasTheoreticalMeanAndStd) {
  const RewardUncertainty u = Make(1.0);
  Rng rng(1);
  constexpr int kDraws = 2'000'000;
  double sum = 0, sum_sq = 0, max_abs = 0;
  for (int i = 0; i < kDraws; ++i) {
    const double z = u.SampleTruncatedNormal(rng);
    sum += z;
    sum_sq += z * z;
    max_abs = std::max(max_abs, std::abs(z));
  }
  const double mean = sum / kDraws;
  // Var of N(0,1) truncated to (-2, 2): 1 - 2*2*phi(2)/(2*Phi(2) - 1) = 0.77374.
  EXPECT_NEAR(mean, 0.0, 0.003);
  EXPECT_NEAR(std::sqrt(sum_sq / kDraws - mean * mean), std::sqrt(0.77374), 0.002);
  EXPECT_LT(max_abs, 2.0);
  EXPECT_GT(max_abs, 1.99);
}

TEST(RewardUncertaintyTest, KappaSetsTheTruncation) {
  const RewardUncertainty u = Make(1.0, /*kappa=*/0.5);
  Rng rng(2);
  double sum_sq = 0;
  for (int i = 0; i < 200000; ++i) {
    const double z = u.SampleTruncatedNormal(rng);
    ASSERT_LT(std::abs(z), 0.5);
    sum_sq += z * z;
  }
  // Var truncated to (-0.5, 0.5): 1 - 2*0.5*phi(0.5)/(2*Phi(0.5) - 1) = 0.080589.
  EXPECT_NEAR(sum_sq / 200000, 0.080589, 0.0005);
}

TEST(RewardUncertaintyTest, ApplyAddsLambdaTimesAnIndependentDrawPerAgent) {
  const RewardUncertainty u = Make(3.0);
  Rng rng(3), replay(3);
  const double reward[3] = {-1.0, 0.5, 10.0};
  double noisy[3];
  u.Apply(reward, noisy, 3, rng);
  for (int i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(noisy[i], reward[i] + 3.0 * u.SampleTruncatedNormal(replay)) << i;
  }
  EXPECT_NE(noisy[0] - reward[0], noisy[1] - reward[1]);
}

TEST(RewardUncertaintyTest, ZeroLambdaIsExactlyTheIdentityAndDrawsNothing) {
  const RewardUncertainty u = Make(0.0);
  Rng rng(4), untouched(4);
  const double reward[3] = {-0.0, 1e-300, -3.25};
  double noisy[3];
  u.Apply(reward, noisy, 3, rng);
  EXPECT_EQ(std::memcmp(reward, noisy, sizeof(reward)), 0);  // Even -0.0 keeps its sign.
  EXPECT_EQ(rng.NextU64(), untouched.NextU64());
}

TEST(RewardUncertaintyTest, ValidateNamesTheBadField) {
  RewardUncertaintyOptions o;
  o.lambda = -1;
  EXPECT_THAT(o.Validate(), StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("lambda")));
  o.lambda = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(o.Validate(), StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("lambda")));
  o.lambda = std::numeric_limits<double>::infinity();
  EXPECT_THAT(o.Validate(), StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("lambda")));
  o.lambda = 1;
  o.kappa = 0;
  EXPECT_THAT(o.Validate(), StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("kappa")));
  o.kappa = 2;
  EXPECT_TRUE(o.Validate().ok());
}

// BEFORE_SHARED_SUM draws the same z_i as the default placement (one per agent and step, in
// agent order) but adds them to the individual rewards before the team sum: every agent then
// sees R + lambda * sum_i z_i, where the default gives agent i R + lambda * z_i.
// Two envs of one scenario, reset alike: the default placement and BEFORE_SHARED_SUM.
std::pair<std::unique_ptr<Env>, std::unique_ptr<Env>> PlacementPair(const char* scenario,
                                                                    double lambda, uint64_t seed) {
  EnvOptions after, before;
  after.reward_uncertainty.lambda = before.reward_uncertainty.lambda = lambda;
  before.reward_uncertainty.noise_before_shared_sum = true;
  std::pair<std::unique_ptr<Env>, std::unique_ptr<Env>> envs{*Env::Create(scenario, after),
                                                             *Env::Create(scenario, before)};
  envs.first->Reset(seed);
  envs.second->Reset(seed);
  return envs;
}

TEST(NoisePlacementTest, BeforeTheSharedSumEveryAgentSeesTheSumOfTheDraws) {
  auto [a, b] = PlacementPair("simple_spread", 1.5, 11);
  std::vector<double> joint(15);
  double spread = 0;
  for (int t = 0; t < 25; ++t) {
    for (size_t k = 0; k < joint.size(); ++k) joint[k] = std::sin(0.3 * t + k);
    ASSERT_TRUE(a->Step(joint).ok());
    ASSERT_TRUE(b->Step(joint).ok());
    double sum_of_draws = 0;
    for (int i = 0; i < 3; ++i) {
      ASSERT_EQ(a->rewards()[i], b->rewards()[i]);  // The true reward is unchanged.
      sum_of_draws += a->noisy_rewards()[i] - a->rewards()[i];
    }
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(b->noisy_rewards()[i] - b->rewards()[i], sum_of_draws, 1e-9) << t;
      EXPECT_EQ(b->noisy_rewards()[i], b->noisy_rewards()[0]);
    }
    spread += std::abs(a->noisy_rewards()[0] - a->noisy_rewards()[1]);
  }
  EXPECT_GT(spread, 0) << "the default placement draws per agent";
}

TEST(NoisePlacementTest, ScenariosWithoutASharedRewardIgnoreIt) {
  auto [a, b] = PlacementPair("simple_push", 2.0, 5);
  for (int t = 0; t < 25; ++t) {
    const std::vector<double> joint(10, 0.1 * t);
    ASSERT_TRUE(a->Step(joint).ok());
    ASSERT_TRUE(b->Step(joint).ok());
    for (int i = 0; i < 2; ++i) EXPECT_EQ(a->noisy_rewards()[i], b->noisy_rewards()[i]);
  }
}

}  // namespace
}  // namespace rmarl::envs
