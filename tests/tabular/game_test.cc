#include "tabular/game.h"

#include <cctype>
#include <string>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/tabular/test_games.h"

namespace rmarl::tabular {
namespace {

using ::testing::HasSubstr;

// Not R"pb(: clang-format would reflow a proto-tagged raw string, and the cases below edit
// this text by exact substring.
const char* kGood = R"txt(
  name: "g"
  gamma: 0.5
  num_actions: [2, 2]
  states {
    name: "a"
    transition { next: 1 }
    transition { p: [0.25, 0.75] }
    transition { next: 0 }
    transition { next: 0 }
    reward { box { lower: [0, 0, 0, 0] upper: [1, 1, 1, 1] } }
    reward { vertices { vector { r: [1, 2, 3, 4] } vector { r: [0, 2, 3, 4] } } }
  }
  states {
    transition { next: 0 }
    transition { next: 0 }
    transition { next: 0 }
    transition { next: 0 }
    reward { vertices { vector { r: [1, 0, 0, 1] } vector { r: [0, 1, 1, 0] } } }
    reward { vertices { vector { r: [0, 0, 0, 0] } vector { r: [0, 0, 0, 0] } } }
  }
)txt";

TEST(RobustGameTest, ParsesShapesTransitionsAndNatureChoices) {
  absl::StatusOr<RobustGame> g = ParseRobustGame(kGood, "good");
  ASSERT_TRUE(g.ok()) << g.status();
  EXPECT_EQ(g->num_agents(), 2);
  EXPECT_EQ(g->num_joint_actions, 4);
  EXPECT_EQ(g->num_states, 2);
  EXPECT_EQ(g->state_names[0], "a");
  EXPECT_EQ(g->state_names[1], "s1");
  EXPECT_EQ(g->JointIndex(1, 0), 2);
  EXPECT_DOUBLE_EQ(g->transition[0](0, 1), 1);
  EXPECT_DOUBLE_EQ(g->transition[0](1, 0), 0.25);
  EXPECT_DOUBLE_EQ(g->transition[0](1, 1), 0.75);
  // A box's only choice is its lower bound.
  ASSERT_EQ(g->reward[0][0].choices.size(), 1u);
  EXPECT_EQ(g->reward[0][0].choice_ids[0], -1);
  EXPECT_TRUE(g->reward[0][0].choices[0].isZero());
  // [1, 2, 3, 4] >= [0, 2, 3, 4] everywhere: never nature's strict choice, dropped.
  ASSERT_EQ(g->reward[0][1].choices.size(), 1u);
  EXPECT_EQ(g->reward[0][1].choice_ids[0], 1);
  // Neither of [1, 0, 0, 1] and [0, 1, 1, 0] dominates: both kept.
  EXPECT_EQ(g->reward[1][0].choices.size(), 2u);
  // Exact duplicates: the first is kept.
  ASSERT_EQ(g->reward[1][1].choices.size(), 1u);
  EXPECT_EQ(g->reward[1][1].choice_ids[0], 0);
}

TEST(RobustGameTest, ShippedGamesLoad) {
  for (const char* name : {"robust_matching_pennies", "two_state_zero_sum", "risky_choice", "hedge",
                           "degraded_pennies", "stochastic_zero_sum"}) {
    absl::StatusOr<RobustGame> g = LoadRobustGame(testing::ShippedGamePath(name));
    EXPECT_TRUE(g.ok()) << g.status();
  }
}

// Replaces the first occurrence of `from` in the good file.
std::string Edit(const std::string& from, const std::string& to) {
  std::string text = kGood;
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

struct BadCase {
  std::string from, to, error;
};

class BadGameTest : public ::testing::TestWithParam<BadCase> {};

// "3_transition_0_next_must_be_in_0_2": the case's index and the start of its expected error.
std::string BadCaseName(const ::testing::TestParamInfo<BadCase>& info) {
  std::string name = std::to_string(info.index) + "_";
  for (char c : info.param.error) {
    if (name.size() >= 48) break;
    const bool word = std::isalnum(static_cast<unsigned char>(c)) != 0;
    if (word) {
      name += c;
    } else if (name.back() != '_') {
      name += '_';
    }
  }
  while (name.back() == '_') name.pop_back();
  return name;
}

TEST_P(BadGameTest, IsRejectedNamingTheEntry) {
  const BadCase& c = GetParam();
  absl::StatusOr<RobustGame> g = ParseRobustGame(Edit(c.from, c.to), "bad.textproto");
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(g.status().message()), HasSubstr("bad.textproto"));
  EXPECT_THAT(std::string(g.status().message()), HasSubstr(c.error));
}

INSTANTIATE_TEST_SUITE_P(
    Files, BadGameTest,
    ::testing::Values(
        BadCase{"p: [0.25, 0.75]", "p: [0.25, 0.7]",
                "states[0] (\"a\").transition[1].p: sums to 0.95, want 1"},
        BadCase{"p: [0.25, 0.75]", "p: [1.25, -0.25]", "transition[1].p[0]: must be a probability"},
        BadCase{"p: [0.25, 0.75]", "p: [1]", "transition[1].p: has 1 entries, want 2"},
        BadCase{"transition { next: 1 }", "transition { next: 2 }",
                "transition[0].next: must be in [0, 2), got 2"},
        BadCase{"transition { next: 1 }", "transition { next: 1 p: [0, 1] }",
                "transition[0]: give either"},
        BadCase{"transition { next: 1 }", "", "states[0] (\"a\").transition: has 3 rows, want 4"},
        BadCase{"lower: [0, 0, 0, 0] upper: [1, 1, 1, 1]",
                "lower: [0, 2, 0, 0] upper: [1, 1, 1, 1]",
                "reward[0].box: lower[1] = 2 > upper[1] = 1"},
        BadCase{"lower: [0, 0, 0, 0]", "lower: [0, 0, 0]",
                "reward[0].box.lower: has 3 entries, want 4 (one per joint action)"},
        BadCase{"vector { r: [1, 2, 3, 4] }", "vector { r: [1, 2, nan, 4] }",
                "reward[1].vertices.vector[0].r[2]: must be finite"},
        BadCase{"reward { vertices { vector { r: [1, 2, 3, 4] } vector { r: [0, 2, 3, 4] } } }",
                "reward { vertices { } }", "states[0] (\"a\").reward[1].vertices: is empty"},
        BadCase{"reward { vertices { vector { r: [1, 2, 3, 4] } vector { r: [0, 2, 3, 4] } } }",
                "reward { }", "reward[1]: has no set"},
        BadCase{"reward { vertices { vector { r: [1, 2, 3, 4] } vector { r: [0, 2, 3, 4] } } }", "",
                "states[0] (\"a\").reward: has 1 sets, want 2 (one per agent)"},
        BadCase{"gamma: 0.5", "gamma: 1", "gamma: must be in [0, 1), got 1"},
        BadCase{"num_actions: [2, 2]", "num_actions: [2, 2, 2]",
                "num_actions: has 3 agents; the solvers handle 1 or 2"},
        BadCase{"num_actions: [2, 2]", "num_actions: [2, 0]", "num_actions[1]: must be in [1, 16]"},
        BadCase{"name: \"g\"", "name: \"g\" initial_state: 5", "initial_state: must be in [0, 2)"},
        BadCase{"name: \"g\"", "name: \"g\" discount: 0.9", "bad.textproto:2:"},
        BadCase{"num_actions: [2, 2]", "num_actions: [2, 2", "bad.textproto:5:3: Expected \",\""}),
    BadCaseName);

TEST(RobustGameTest, MissingFileIsNotFound) {
  absl::StatusOr<RobustGame> g = LoadRobustGame("/nonexistent/game.textproto");
  EXPECT_EQ(g.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(std::string(g.status().message()), HasSubstr("/nonexistent/game.textproto"));
}

TEST(RobustGameTest, EmptyFileSaysWhatIsMissing) {
  absl::StatusOr<RobustGame> g = ParseRobustGame("", "empty");
  EXPECT_THAT(std::string(g.status().message()), HasSubstr("num_actions: is empty"));
}

}  // namespace
}  // namespace rmarl::tabular
