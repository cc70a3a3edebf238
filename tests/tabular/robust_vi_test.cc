#include "tabular/robust_vi.h"

#include <string>

#include "gtest/gtest.h"
#include "tabular/game.h"
#include "tests/tabular/test_games.h"

namespace rmarl::tabular {
namespace {

using ::rmarl::tabular::testing::Load;
using ::rmarl::tabular::testing::Parse;

TEST(RobustViTest, RobustMatchingPenniesClosedForm) {
  // gamma = 0: the stage game. y(H) = 2 / (3 + a), a = 1 - d = 0.5; values -1/7 and 0.
  const RobustGame g = Load("robust_matching_pennies");
  const RobustSolution s = RobustValueIteration(g);
  ASSERT_TRUE(s.converged);
  EXPECT_NEAR(s.value(0, 0), -1.0 / 7, 1e-12);
  EXPECT_NEAR(s.value(1, 0), 0, 1e-12);
  EXPECT_NEAR(s.stage[0].x[0], 0.5, 1e-12);
  EXPECT_NEAR(s.stage[0].y[0], 4.0 / 7, 1e-12);
  EXPECT_LE(CheckRobustEquilibrium(g, s.Policy()).epsilon, 1e-12);
}

TEST(RobustViTest, TwoStateZeroSumGameMatchesTheHandDerivedValue) {
  // Agent 0's values V0 = V(pennies), V1 = V(saddle), gamma = 1/2.
  // saddle: payoff [[3, r], [2, 0]] + gamma V0 everywhere (every move returns to pennies),
  //   nature sets r = 0.5. U dominates D; agent 1 (paying agent 0) answers R:
  //   V1 = 0.5 + gamma V0, with U and R pure.
  // pennies: [[1 + gamma V1, -1 + gamma V0], [-1 + gamma V0, 1 + gamma V1]] (a match moves
  //   to saddle). Symmetric with diagonal p = 1 + gamma V1 > off-diagonal q = -1 + gamma V0, so
  //   both agents mix 1/2 - 1/2 and V0 = (p + q) / 2 = gamma (V0 + V1) / 2.
  // So V0 = (1/4)(V0 + 0.5 + V0 / 2) = 0.375 V0 + 0.125: V0 = 0.2, V1 = 0.6; agent 1's values
  // are the negatives. (With r known to be 1: V0 = 0.4, V1 = 1.2.)
  const RobustGame g = Load("two_state_zero_sum");
  const RobustSolution s = RobustValueIteration(g);
  ASSERT_TRUE(s.converged);
  EXPECT_NEAR(s.value(0, 0), 0.2, 1e-9);
  EXPECT_NEAR(s.value(0, 1), 0.6, 1e-9);
  EXPECT_NEAR(s.value(1, 0), -0.2, 1e-9);
  EXPECT_NEAR(s.value(1, 1), -0.6, 1e-9);
  EXPECT_EQ(s.stage[0].method, StageMethod::kZeroSumLp);
  EXPECT_EQ(s.stage[1].method, StageMethod::kZeroSumLp);
  EXPECT_NEAR(s.stage[0].x[0], 0.5, 1e-9);
  EXPECT_NEAR(s.stage[0].y[0], 0.5, 1e-9);
  EXPECT_NEAR(s.stage[1].x[0], 1, 1e-12);  // U
  EXPECT_NEAR(s.stage[1].y[1], 1, 1e-12);  // R
  const EquilibriumCheck check = CheckRobustEquilibrium(g, s.Policy());
  EXPECT_LE(check.epsilon, 1e-9);
  EXPECT_LE((check.policy_value - s.value).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(RobustViTest, GeneralSumUniquePureEquilibriumAndItsNominalCounterpart) {
  // Robustly Safe (2) beats Risky (worst case 1), so (Safe, L): 2 / (1 - 0.9) and 1 / 0.1.
  const RobustGame g = Load("risky_choice");
  const RobustSolution s = RobustValueIteration(g);
  ASSERT_TRUE(s.converged);
  EXPECT_NEAR(s.value(0, 0), 20, 1e-8);
  EXPECT_NEAR(s.value(1, 0), 10, 1e-8);
  EXPECT_NEAR(s.stage[0].x[0], 1, 1e-12);
  EXPECT_NEAR(s.stage[0].y[0], 1, 1e-12);
  EXPECT_LE(CheckRobustEquilibrium(g, s.Policy()).epsilon, 1e-8);
}

// The ordinary (non-robust) Nash conditions, checked without any of the robust machinery:
// at every state, with T_i = R_i + gamma P V_i, no pure deviation gains and V_i = x' T_i y.
void ExpectOrdinaryMarkovNash(const RobustGame& g, const RobustSolution& s, double tol) {
  const int m = g.actions(0), n = g.actions(1);
  for (int st = 0; st < g.num_states; ++st) {
    const Eigen::VectorXd& x = s.stage[st].x;
    const Eigen::VectorXd& y = s.stage[st].y;
    for (int i = 0; i < g.num_agents(); ++i) {
      ASSERT_EQ(g.reward[st][i].vectors.size(), 1u);
      Eigen::MatrixXd t(m, n);
      for (int a0 = 0; a0 < m; ++a0) {
        for (int a1 = 0; a1 < n; ++a1) {
          const int a = g.JointIndex(a0, a1);
          t(a0, a1) =
              g.reward[st][i].vectors[0][a] + g.gamma * g.transition[st].row(a).dot(s.value.row(i));
        }
      }
      const double v = x.dot(t * y);
      EXPECT_NEAR(v, s.value(i, st), tol);
      const double best = i == 0 ? (t * y).maxCoeff() : (t.transpose() * x).maxCoeff();
      EXPECT_LE(best, v + tol) << "agent " << i << " state " << st;
    }
  }
}

TEST(RobustViTest, SingletonSetsGiveTheOrdinaryNashSolution) {
  // risky_choice with Risky's reward known (3): the ordinary Nash equilibrium (Risky, R),
  // 3 / 0.1 = 30 and 10; once with one-vector sets and once with degenerate boxes.
  const std::string vertices = R"pb(
    gamma: 0.9
    num_actions: [ 2, 2 ]
    states {
      transition { next: 0 }
      transition { next: 0 }
      transition { next: 0 }
      transition { next: 0 }
      reward { vertices { vector { r: [ 2, 2, 3, 3 ] } } }
      reward { vertices { vector { r: [ 1, 0, 0, 1 ] } } }
    })pb";
  const std::string boxes = R"pb(
    gamma: 0.9
    num_actions: [ 2, 2 ]
    states {
      transition { next: 0 }
      transition { next: 0 }
      transition { next: 0 }
      transition { next: 0 }
      reward {
        box {
          lower: [ 2, 2, 3, 3 ]
          upper: [ 2, 2, 3, 3 ]
        }
      }
      reward {
        box {
          lower: [ 1, 0, 0, 1 ]
          upper: [ 1, 0, 0, 1 ]
        }
      }
    })pb";
  const RobustSolution a = RobustValueIteration(Parse(vertices));
  const RobustSolution b = RobustValueIteration(Parse(boxes));
  ASSERT_TRUE(a.converged);
  EXPECT_NEAR(a.value(0, 0), 30, 1e-8);
  EXPECT_NEAR(a.value(1, 0), 10, 1e-8);
  EXPECT_NEAR(a.stage[0].x[1], 1, 1e-12);
  EXPECT_NEAR(a.stage[0].y[1], 1, 1e-12);
  EXPECT_EQ(a.value, b.value);
  ExpectOrdinaryMarkovNash(Parse(vertices), a, 1e-8);
  // And the two-state zero-sum game with r known: 0.4 and 1.2, mixing in pennies.
  RobustGame known = Load("two_state_zero_sum");
  known.reward[1][0].kind = RewardSet::Kind::kVertices;
  known.reward[1][0].vectors = {(Eigen::VectorXd(4) << 3, 1, 2, 0).finished()};
  known.reward[1][0].choices = known.reward[1][0].vectors;
  known.reward[1][1].vectors = {(Eigen::VectorXd(4) << -3, -1, -2, 0).finished()};
  known.reward[1][1].choices = known.reward[1][1].vectors;
  const RobustSolution k = RobustValueIteration(known);
  EXPECT_NEAR(k.value(0, 0), 0.4, 1e-9);
  EXPECT_NEAR(k.value(0, 1), 1.2, 1e-9);
  ExpectOrdinaryMarkovNash(known, k, 1e-9);
}

TEST(RobustViTest, BoxGameEqualsTheOrdinaryGameOfItsLowerBounds) {
  // Nature's closed form for boxes: the robust solution of risky_choice is an ordinary Nash
  // solution of the game whose rewards are the box's lower bounds, written out here as a
  // known-reward game and checked by the ordinary Nash conditions alone.
  const RobustGame box = Load("risky_choice");
  const RobustGame lower = Parse(R"txt(
    gamma: 0.9 num_actions: [2, 2]
    states {
      transition { next: 0 } transition { next: 0 } transition { next: 0 } transition { next: 0 }
      reward { vertices { vector { r: [2, 2, 1, 1] } } }
      reward { vertices { vector { r: [1, 0, 0, 1] } } }
    })txt");
  const RobustSolution robust = RobustValueIteration(box);
  ExpectOrdinaryMarkovNash(lower, robust, 1e-8);
  EXPECT_LE((robust.value - RobustValueIteration(lower).value).cwiseAbs().maxCoeff(), 1e-12);
  // The upper bounds would give another game (Risky pays 5 > 2): not what nature plays.
  EXPECT_NEAR(robust.stage[0].x[0], 1, 1e-12);
}

TEST(RobustViTest, OneAgentHedgesAgainstNature) {
  const RobustGame g = Load("hedge");
  const RobustSolution s = RobustValueIteration(g);
  ASSERT_TRUE(s.converged);
  EXPECT_NEAR(s.value(0, 0), 0.5 / (1 - 0.8), 1e-9);
  EXPECT_NEAR(s.stage[0].x[0], 0.5, 1e-12);
  EXPECT_EQ(s.stage[0].method, StageMethod::kSingleAgentLp);
  const EquilibriumCheck check = CheckRobustEquilibrium(g, s.Policy());
  EXPECT_LE(check.epsilon, 1e-9);
}

TEST(RobustViTest, EquilibriumCheckCatchesAProfitableDeviation) {
  // In the zero-sum game, agent 0 playing D (not U) in saddle loses 1 there every visit; the
  // check must report a positive gain for agent 0 and none for agent 1.
  const RobustGame g = Load("two_state_zero_sum");
  const RobustSolution s = RobustValueIteration(g);
  std::vector<JointPolicy> policy = s.Policy();
  policy[1].x = Eigen::Vector2d(0, 1);
  const EquilibriumCheck check = CheckRobustEquilibrium(g, policy);
  EXPECT_GT(check.gain[0], 0.1);
  EXPECT_LE(check.gain[1], 1e-9);
  // Uniform play in the one-agent game is optimal; a pure policy is punished by nature:
  // it earns 0 per step, 2.5 less than hedging.
  const RobustGame h = Load("hedge");
  const EquilibriumCheck pure =
      CheckRobustEquilibrium(h, {JointPolicy{Eigen::Vector2d(1, 0), Eigen::VectorXd::Ones(1)}});
  EXPECT_NEAR(pure.gain[0], 2.5, 1e-9);
}

TEST(RobustViTest, DegradedPenniesIsCertified) {
  const RobustGame g = Load("degraded_pennies");
  const RobustSolution s = RobustValueIteration(g);
  ASSERT_TRUE(s.converged);
  EXPECT_EQ(s.approximate_states, 0);
  EXPECT_LE(CheckRobustEquilibrium(g, s.Policy()).epsilon, 1e-12);
}

}  // namespace
}  // namespace rmarl::tabular
