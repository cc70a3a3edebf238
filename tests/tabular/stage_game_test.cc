#include "tabular/stage_game.h"

#include <cstdlib>

#include "gtest/gtest.h"

namespace rmarl::tabular {
namespace {

Eigen::MatrixXd M(int m, int n, std::initializer_list<double> v) {
  Eigen::MatrixXd out(m, n);
  auto it = v.begin();
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < n; ++j) out(i, j) = *it++;
  }
  return out;
}

TEST(StageGameTest, RobustPayoffIsTheMinimumOverChoices) {
  StageGame g;
  g.payoffs[0] = {M(2, 2, {1, 0, 0, 0}), M(2, 2, {0, 0, 0, 1})};
  g.payoffs[1] = {M(2, 2, {0, 0, 0, 0})};
  const Eigen::Vector2d x(0.75, 0.25), y(0.5, 0.5);
  int nature = -1;
  // Choice 0: 0.75 * 0.5 = 0.375; choice 1: 0.25 * 0.5 = 0.125.
  EXPECT_DOUBLE_EQ(RobustPayoff(g, 0, x, y, &nature), 0.125);
  EXPECT_EQ(nature, 1);
}

TEST(StageGameTest, RobustBestResponseHedgesAgainstNature) {
  // Against y = (1, 0): choice 0 pays [1, 0] by row, choice 1 pays [0, 1]. Any pure row can
  // be punished, so the best response is (1/2, 1/2), worth 1/2, nature mixing 1/2 - 1/2.
  StageGame g;
  g.payoffs[0] = {M(2, 2, {1, 0, 0, 0}), M(2, 2, {0, 0, 1, 0})};
  g.payoffs[1] = {M(2, 2, {0, 0, 0, 0})};
  const BestResponse br = RobustBestResponse(g, 0, Eigen::Vector2d(1, 0));
  EXPECT_NEAR(br.value, 0.5, 1e-12);
  EXPECT_NEAR(br.strategy[0], 0.5, 1e-12);
  EXPECT_NEAR(br.nature[0], 0.5, 1e-12);
}

TEST(StageGameTest, ZeroSumKnownRewardsUseTheLp) {
  StageGame g;
  g.payoffs[0] = {M(2, 2, {1, -1, -1, 1})};
  g.payoffs[1] = {M(2, 2, {-1, 1, 1, -1})};
  const StageSolution s = SolveStageGame(g);
  EXPECT_EQ(s.method, StageMethod::kZeroSumLp);
  EXPECT_NEAR(s.x[0], 0.5, 1e-12);
  EXPECT_NEAR(s.y[0], 0.5, 1e-12);
  EXPECT_NEAR(s.value[0], 0, 1e-12);
  EXPECT_LE(s.gain, 1e-12);
}

TEST(StageGameTest, PrisonersDilemmaHasTheUniquePureEquilibrium) {
  StageGame g;  // Actions: cooperate (0), defect (1).
  g.payoffs[0] = {M(2, 2, {3, 0, 5, 1})};
  g.payoffs[1] = {M(2, 2, {3, 5, 0, 1})};
  const StageSolution s = SolveStageGame(g);
  EXPECT_EQ(s.method, StageMethod::kSupportEnumeration);
  EXPECT_NEAR(s.x[1], 1, 1e-12);
  EXPECT_NEAR(s.y[1], 1, 1e-12);
  EXPECT_NEAR(s.value[0], 1, 1e-12);
  EXPECT_NEAR(s.value[1], 1, 1e-12);
}

TEST(StageGameTest, BattleOfTheSexesPicksTheFirstPureEquilibriumDeterministically) {
  // Two pure equilibria, (0, 0) and (1, 1), and a mixed one; smallest support first, then
  // lexicographic: (0, 0).
  StageGame g;
  g.payoffs[0] = {M(2, 2, {2, 0, 0, 1})};
  g.payoffs[1] = {M(2, 2, {1, 0, 0, 2})};
  for (int repeat = 0; repeat < 3; ++repeat) {
    const StageSolution s = SolveStageGame(g);
    EXPECT_NEAR(s.x[0], 1, 1e-12);
    EXPECT_NEAR(s.y[0], 1, 1e-12);
  }
  // A hint for the mixed supports is honoured when it is an equilibrium: x = (2/3, 1/3),
  // y = (1/3, 2/3) keeps each agent indifferent.
  const Supports mixed{{3u, 3u, 1u, 1u}};
  const StageSolution s = SolveStageGame(g, {}, &mixed);
  EXPECT_NEAR(s.x[0], 2.0 / 3, 1e-12);
  EXPECT_NEAR(s.y[0], 1.0 / 3, 1e-12);
  EXPECT_LE(s.gain, 1e-12);
}

TEST(StageGameTest, RobustMatchingPenniesWithABoxMatchesTheClosedForm) {
  // Agent 0's HH reward is known to lie in [1 - d, 1 + d]; nature plays 1 - d = a. Agent 1
  // keeps agent 0 indifferent: a y - (1 - y) = -y + (1 - y) gives y = 2 / (a + 3), and agent 0
  // keeps agent 1 indifferent with x = 1/2. Agent 0's value: 1 - 2y = (a - 1) / (a + 3).
  const double a = 0.5;
  StageGame g;
  g.payoffs[0] = {M(2, 2, {a, -1, -1, 1})};
  g.payoffs[1] = {M(2, 2, {-1, 1, 1, -1})};
  const StageSolution s = SolveStageGame(g);
  EXPECT_EQ(s.method, StageMethod::kSupportEnumeration);
  EXPECT_NEAR(s.x[0], 0.5, 1e-12);
  EXPECT_NEAR(s.y[0], 2 / (a + 3), 1e-12);
  EXPECT_NEAR(s.value[0], (a - 1) / (a + 3), 1e-12);
  EXPECT_NEAR(s.value[1], 0, 1e-12);
}

TEST(StageGameTest, DegradedPenniesFindsACertifiedEquilibriumWithMixingNature) {
  // Agent 0's reward is A_a (HH degraded to 1 - d) or A_b (TT degraded), nature's choice.
  // Robust equilibria, derived by hand (d = 1/2):
  //  - nature pure on A_a: x = 1/2, y(H) = 2 / (4 - d); agent 0's value -d / (4 - d) = -1/7;
  //  - nature pure on A_b: the mirror image, y(H) = 1 - 2 / (4 - d), value -1/7;
  //  - nature mixing 1/2 - 1/2 with x = y = 1/2: value -d / 4 = -1/8.
  // With the pure natures' supports first in the order, the first one is returned.
  const double d = 0.5;
  StageGame g;
  g.payoffs[0] = {M(2, 2, {1 - d, -1, -1, 1}), M(2, 2, {1, -1, -1, 1 - d})};
  g.payoffs[1] = {M(2, 2, {-1, 1, 1, -1})};
  const StageSolution s = SolveStageGame(g);
  EXPECT_EQ(s.method, StageMethod::kSupportEnumeration);
  EXPECT_LE(s.gain, 1e-12);
  EXPECT_NEAR(s.x[0], 0.5, 1e-12);
  EXPECT_NEAR(s.y[0], 2 / (4 - d), 1e-12);
  EXPECT_NEAR(s.value[0], -d / (4 - d), 1e-12);
  // The mixed-nature equilibrium is found from its supports (a bilinear system).
  const Supports mixed{{3u, 3u, 3u, 1u}};
  const StageSolution m = SolveStageGame(g, {}, &mixed);
  EXPECT_LE(m.gain, 1e-12);
  EXPECT_NEAR(m.x[0], 0.5, 1e-12);
  EXPECT_NEAR(m.y[0], 0.5, 1e-12);
  EXPECT_NEAR(m.value[0], -d / 4, 1e-12);
  EXPECT_NEAR(m.nature[0][0], 0.5, 1e-9);
}

TEST(StageGameTest, SingleActionOpponentReducesToTheAgentsLp) {
  StageGame g;  // Agent 1 has one action: agent 0 against its nature alone.
  g.payoffs[0] = {M(2, 1, {1, 0}), M(2, 1, {0, 1})};
  g.payoffs[1] = {M(2, 1, {0, 0})};
  const StageSolution s = SolveStageGame(g);
  EXPECT_EQ(s.method, StageMethod::kSingleAgentLp);
  EXPECT_NEAR(s.x[0], 0.5, 1e-12);
  EXPECT_NEAR(s.value[0], 0.5, 1e-12);
}

// Random games: every solution is certified (gain within tolerance) or flagged approximate;
// the count of approximate ones is printed and bounded, so a regression in the support
// solver shows.
TEST(StageGameTest, RandomRobustGamesAreSolvedAndCertified) {
  std::srand(11);
  int approximate = 0, total = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int m = 2 + trial % 2, n = 2 + (trial / 2) % 2;
    const int c0 = 1 + (trial / 4) % 2, c1 = 1 + (trial / 8) % 2;
    StageGame g;
    for (int k = 0; k < c0; ++k) g.payoffs[0].push_back(Eigen::MatrixXd::Random(m, n));
    for (int k = 0; k < c1; ++k) g.payoffs[1].push_back(Eigen::MatrixXd::Random(m, n));
    const StageSolution s = SolveStageGame(g);
    ++total;
    if (s.method == StageMethod::kApproximate) {
      ++approximate;
      continue;
    }
    ASSERT_LE(s.gain, 1e-9) << "trial " << trial;
    ASSERT_NEAR(s.x.sum(), 1, 1e-12);
    ASSERT_NEAR(s.y.sum(), 1, 1e-12);
    ASSERT_GE(s.x.minCoeff(), 0);
    ASSERT_GE(s.y.minCoeff(), 0);
  }
  std::printf("approximate: %d of %d\n", approximate, total);
  EXPECT_EQ(approximate, 0);
}

TEST(StageGameTest, PayoffScaleDoesNotChangeTheEquilibrium) {
  // The same random robust games at scale 1 and 1e7 (and 1e-7): the same strategies, values
  // scaled, every one certified. (Unscaled tolerances once lost a 1e7-scale equilibrium.)
  std::srand(13);
  for (int trial = 0; trial < 60; ++trial) {
    StageGame g;
    for (int k = 0; k < 2; ++k) g.payoffs[0].push_back(Eigen::MatrixXd::Random(2, 2));
    for (int k = 0; k < 2; ++k) g.payoffs[1].push_back(Eigen::MatrixXd::Random(2, 2));
    const StageSolution base = SolveStageGame(g);
    ASSERT_NE(base.method, StageMethod::kApproximate);
    for (double scale : {1e7, 1e-7}) {
      StageGame big = g;
      for (auto& list : big.payoffs) {
        for (Eigen::MatrixXd& mat : list) mat *= scale;
      }
      const StageSolution s = SolveStageGame(big);
      ASSERT_NE(s.method, StageMethod::kApproximate) << "trial " << trial << " scale " << scale;
      EXPECT_LE(s.gain, 1e-9 * scale) << "trial " << trial;
      EXPECT_LE((s.x - base.x).cwiseAbs().maxCoeff(), 1e-9) << "trial " << trial;
      EXPECT_LE((s.y - base.y).cwiseAbs().maxCoeff(), 1e-9) << "trial " << trial;
      EXPECT_NEAR(s.value[0], base.value[0] * scale, 1e-9 * scale) << "trial " << trial;
    }
  }
}

}  // namespace
}  // namespace rmarl::tabular
