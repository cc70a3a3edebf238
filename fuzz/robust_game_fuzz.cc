// Harness: a robust-game file (protobuf text, rmarl.v1.RobustGameSpec) through
// ParseRobustGame, and, for small games, a few iterations of robust value iteration.
// Properties: nothing crashes or hangs; an accepted game is consistent (every transition row
// a distribution over its states, one uncertainty set per agent and state over the joint
// actions, at least one choice for each nature).
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>

#include "fuzz/fuzz_util.h"
#include "tabular/game.h"
#include "tabular/robust_vi.h"

namespace rmarl::fuzz {
namespace {

Seeds MakeSeeds() {
  Seeds seeds;
  for (const char* dir : {"tabular/games", "tests/data/robust_games"}) {
    for (const auto& f : SourceFiles(dir, ".textproto")) {
      seeds.emplace_back(f.stem().string(), ReadFileOrDie(f.string()));
    }
  }
  return seeds;
}

int TestOne(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  absl::StatusOr<tabular::RobustGame> game = tabular::ParseRobustGame(text, "fuzz");
  if (!game.ok()) {
    FUZZ_CHECK(!game.status().message().empty());
    return 0;
  }
  const tabular::RobustGame& g = *game;
  FUZZ_CHECK(g.num_agents() >= 1 && g.num_agents() <= tabular::kMaxAgents);
  FUZZ_CHECK(g.num_states >= 1 && g.initial_state >= 0 && g.initial_state < g.num_states);
  FUZZ_CHECK(static_cast<int>(g.transition.size()) == g.num_states);
  FUZZ_CHECK(static_cast<int>(g.reward.size()) == g.num_states);
  for (int s = 0; s < g.num_states; ++s) {
    FUZZ_CHECK(g.transition[s].rows() == g.num_joint_actions);
    FUZZ_CHECK(g.transition[s].cols() == g.num_states);
    for (int a = 0; a < g.num_joint_actions; ++a) {
      FUZZ_CHECK((g.transition[s].row(a).array() >= 0).all());
      FUZZ_CHECK(std::fabs(g.transition[s].row(a).sum() - 1.0) < 1e-6);
    }
    FUZZ_CHECK(static_cast<int>(g.reward[s].size()) == g.num_agents());
    for (const tabular::RewardSet& set : g.reward[s]) {
      FUZZ_CHECK(!set.choices.empty());
      FUZZ_CHECK(set.choices.size() == set.choice_ids.size());
      for (const Eigen::VectorXd& c : set.choices) FUZZ_CHECK(c.size() == g.num_joint_actions);
    }
  }
  if (g.num_states <= 3 && g.num_joint_actions <= 9) {
    tabular::ViOptions options;
    options.max_iterations = 8;
    (void)tabular::RobustValueIteration(g, options);
  }
  return 0;
}

}  // namespace
}  // namespace rmarl::fuzz

RMARL_FUZZ_HARNESS(rmarl::fuzz::MakeSeeds, rmarl::fuzz::TestOne)
