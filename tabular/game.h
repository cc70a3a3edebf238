// A finite robust Markov game with reward uncertainty (paper §2.2): N agents (1 or 2),
// finite states and actions, a known transition tensor P(s'|s, a), and for every (agent,
// state) an uncertainty set of reward vectors over joint actions from which agent i's nature
// picks the worst case. Loaded from protobuf text (rmarl.v1.RobustGameSpec) and validated.
#ifndef RMARL_TABULAR_GAME_H_
#define RMARL_TABULAR_GAME_H_

#include <string>
#include <vector>

#include "Eigen/Core"
#include "absl/status/statusor.h"

namespace rmarl::v1 {
class RobustGameSpec;
}

namespace rmarl::tabular {

// The solvers handle at most this many agents (see NOTES.md, "Tabular robust games").
inline constexpr int kMaxAgents = 2;

// One agent's uncertainty set at one state.
struct RewardSet {
  enum class Kind { kBox, kVertices };
  Kind kind = Kind::kVertices;
  // As written: the box's lower and upper bounds, or the listed vectors.
  Eigen::VectorXd lower, upper;
  std::vector<Eigen::VectorXd> vectors;

  // What the nature chooses among. The agent's expected reward sum_a pi(a) R(a) has
  // non-negative weights, so its minimum over a box is at `lower` (one choice), and over a
  // finite list it is a minimum over the listed vectors, less any vector that is >= another
  // in every entry (never strictly worse for the agent). `choice_ids[k]` is the index of
  // choice k in `vectors` (-1 for a box's lower bound).
  std::vector<Eigen::VectorXd> choices;
  std::vector<int> choice_ids;
};

struct RobustGame {
  std::string name;
  double gamma = 0;
  std::vector<int> num_actions;  // Per agent.
  int num_joint_actions = 0;
  int num_states = 0;
  int initial_state = 0;
  std::vector<std::string> state_names;
  // transition[s](a, s') = P(s' | s, a), a the joint action index.
  std::vector<Eigen::MatrixXd> transition;
  // reward[s][i]: agent i's uncertainty set at state s.
  std::vector<std::vector<RewardSet>> reward;

  int num_agents() const { return static_cast<int>(num_actions.size()); }
  // Actions of agent i, with agent 1 of a one-agent game a dummy with a single action.
  int actions(int agent) const { return agent < num_agents() ? num_actions[agent] : 1; }
  // Joint action (a0, a1) -> index, agent 0 slowest.
  int JointIndex(int a0, int a1) const { return a0 * actions(1) + a1; }
};

absl::StatusOr<RobustGame> RobustGameFromSpec(const v1::RobustGameSpec& spec);
// Parses protobuf text; `source` names the input in errors.
absl::StatusOr<RobustGame> ParseRobustGame(const std::string& text, const std::string& source);
absl::StatusOr<RobustGame> LoadRobustGame(const std::string& path);

}  // namespace rmarl::tabular

#endif  // RMARL_TABULAR_GAME_H_
