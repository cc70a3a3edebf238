#include "tabular/nash_q.h"

#include <string>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/tabular/test_games.h"

namespace rmarl::tabular {
namespace {

using ::rmarl::tabular::testing::Load;

TEST(NashQTest, ConvergesToTheValueIterationSolutionOnAStochasticZeroSumGame) {
  const RobustGame g = Load("stochastic_zero_sum");
  ViOptions vo;
  vo.tolerance = 1e-13;
  const RobustSolution vi = RobustValueIteration(g, vo);
  NashQOptions o;
  o.steps = 100000;
  o.seed = 1;
  o.report_every = 1000;
  absl::StatusOr<NashQResult> r = RobustNashQ(g, o, &vi);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->trace.size(), 100u);
  // A fixed seed makes this one deterministic run; 1e5 samples reach 0.009 (value) and 0.011
  // (Q) here, against 0.06 and 0.08 after 1e3. The bounds leave a factor of 2.
  EXPECT_LT(r->trace.back().value_error, 0.02);
  EXPECT_LT(r->trace.back().q_error, 0.025);
  EXPECT_GT(r->trace.front().q_error, 3 * r->trace.back().q_error);
  EXPECT_EQ(r->trace.back().states_visited, 2);
  EXPECT_LT(CheckRobustEquilibrium(g, r->Policy()).epsilon, 0.02);
}

TEST(NashQTest, ConvergesOnTheDeterministicZeroSumGame) {
  // Without sampling noise the iterates contract quickly: 2e4 samples reach 1e-6.
  const RobustGame g = Load("two_state_zero_sum");
  ViOptions vo;
  vo.tolerance = 1e-13;
  const RobustSolution vi = RobustValueIteration(g, vo);
  NashQOptions o;
  o.steps = 20000;
  absl::StatusOr<NashQResult> r = RobustNashQ(g, o, &vi);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_LT(r->trace.back().value_error, 1e-6);
  EXPECT_LT(r->trace.back().q_error, 1e-4);
  EXPECT_GT(r->stage[1].x[0], 1 - 1e-9);  // U
  EXPECT_GT(r->stage[1].y[1], 1 - 1e-9);  // R
  EXPECT_NEAR(r->stage[0].x[0], 0.5, 1e-6);
}

TEST(NashQTest, LearnsToHedgeAgainstNatureInTheOneAgentGame) {
  const RobustGame g = Load("hedge");
  const RobustSolution vi = RobustValueIteration(g);
  for (bool all : {false, true}) {
    NashQOptions o;
    o.steps = 50000;
    o.update_all_choices = all;
    absl::StatusOr<NashQResult> r = RobustNashQ(g, o, &vi);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_LT(r->trace.back().value_error, 0.05) << "update_all_choices=" << all;
    EXPECT_NEAR(r->stage[0].x[0], 0.5, 0.05) << "update_all_choices=" << all;
  }
}

TEST(NashQTest, NatureExploresChoicesWhoseQWouldLookBestUntried) {
  // hedge with every reward lowered by 10: Q starts at 0, above every true Q (about -47.5).
  // A choice nature never tried would keep Q = 0, look best for the agent, and so never be
  // nature's choice; the agent would learn to play pure. Exploring nature's choices too
  // finds the hedge (value 2.5 - 10 / (1 - 0.8) = -47.5).
  absl::StatusOr<RobustGame> g = ParseRobustGame(R"txt(
    gamma: 0.8
    num_actions: [2]
    states {
      transition { next: 0 }
      transition { next: 0 }
      reward { vertices { vector { r: [-9, -10] } vector { r: [-10, -9] } } }
    })txt",
                                                 "neg_hedge");
  ASSERT_TRUE(g.ok()) << g.status();
  const RobustSolution vi = RobustValueIteration(*g);
  EXPECT_NEAR(vi.value(0, 0), -47.5, 1e-8);
  for (bool all : {false, true}) {
    NashQOptions o;
    o.steps = 50000;
    o.update_all_choices = all;
    absl::StatusOr<NashQResult> r = RobustNashQ(*g, o, &vi);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_LT(r->trace.back().value_error, 0.01) << "update_all_choices=" << all;
    EXPECT_LT(r->trace.back().q_error, 0.02) << "update_all_choices=" << all;
    EXPECT_NEAR(r->stage[0].x[0], 0.5, 0.05) << "update_all_choices=" << all;
  }
}

TEST(NashQTest, SameSeedSameRunAndSchedulesAllLearn) {
  const RobustGame g = Load("two_state_zero_sum");
  const RobustSolution vi = RobustValueIteration(g);
  NashQOptions o;
  o.steps = 20000;
  o.seed = 9;
  const NashQResult a = *RobustNashQ(g, o, &vi);
  const NashQResult b = *RobustNashQ(g, o, &vi);
  EXPECT_EQ(a.value, b.value);
  EXPECT_EQ(a.visits, b.visits);
  o.seed = 10;
  EXPECT_NE(RobustNashQ(g, o, &vi)->visits, a.visits);
  for (StepSchedule schedule : {StepSchedule::kConstant, StepSchedule::kHarmonic}) {
    o.schedule = schedule;
    o.alpha = schedule == StepSchedule::kConstant ? 0.05 : 1.0;
    o.tau = 100;
    const NashQResult r = *RobustNashQ(g, o, &vi);
    EXPECT_LT(r.trace.back().q_error, 0.1 * r.trace.front().q_error);
    EXPECT_LT(r.trace.back().value_error, 1e-3);
  }
}

TEST(NashQTest, BadOptionsNameTheFlag) {
  const RobustGame g = Load("hedge");
  NashQOptions o;
  o.alpha = 0;
  EXPECT_THAT(std::string(RobustNashQ(g, o, nullptr).status().message()),
              ::testing::HasSubstr("--alpha: must be in (0, 1]"));
  o = {};
  o.omega = 0.5;
  EXPECT_THAT(std::string(RobustNashQ(g, o, nullptr).status().message()),
              ::testing::HasSubstr("--omega"));
  o = {};
  o.steps = 0;
  EXPECT_THAT(std::string(RobustNashQ(g, o, nullptr).status().message()),
              ::testing::HasSubstr("--steps"));
  o = {};
  o.epsilon = 2;
  EXPECT_THAT(std::string(RobustNashQ(g, o, nullptr).status().message()),
              ::testing::HasSubstr("--epsilon"));
}

}  // namespace
}  // namespace rmarl::tabular
