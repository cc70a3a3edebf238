// The robust stage game of one state (paper eq. 2.2): two agents with m and n actions, and
// for each agent i a list of payoff matrices M^i_k (one per choice k of agent i's nature).
// Agent i's robust payoff for mixed strategies (x, y) is
//   f_i(x, y) = min_k x' M^i_k y,
// the nature's inner minimization (a minimum over mixtures of choices is attained at a
// choice). A robust equilibrium is (x, y) with x in argmax f_0(., y) and y in argmax
// f_1(x, .): Definition 2.1 at one state.
#ifndef RMARL_TABULAR_STAGE_GAME_H_
#define RMARL_TABULAR_STAGE_GAME_H_

#include <array>
#include <cstdint>
#include <vector>

#include "Eigen/Core"

namespace rmarl::tabular {

struct StageGame {
  // payoffs[i][k]: agent i's payoff under nature choice k, rows = agent 0's actions,
  // columns = agent 1's actions. Every list is non-empty; all matrices have one shape.
  std::array<std::vector<Eigen::MatrixXd>, 2> payoffs;

  int rows() const { return static_cast<int>(payoffs[0][0].rows()); }
  int cols() const { return static_cast<int>(payoffs[0][0].cols()); }
};

// f_i(x, y); `nature` (optional) receives the index of a minimizing choice.
double RobustPayoff(const StageGame& game, int agent, const Eigen::VectorXd& x,
                    const Eigen::VectorXd& y, int* nature = nullptr);

struct BestResponse {
  double value = 0;          // max over the agent's mixed strategies of f_i.
  Eigen::VectorXd strategy;  // A maximizer.
  Eigen::VectorXd nature;    // The nature's optimal mix over its choices against it.
};
// Agent `agent`'s robust best response to the other agent's mixed strategy `other`: the
// zero-sum game between the agent and its nature, solved exactly by linear programming.
BestResponse RobustBestResponse(const StageGame& game, int agent, const Eigen::VectorXd& other);

// Supports of agent 0, agent 1, nature 0 and nature 1, as bit masks.
struct Supports {
  std::array<uint32_t, 4> mask = {0, 0, 0, 0};
  bool operator==(const Supports& o) const { return mask == o.mask; }
};

enum class StageMethod {
  kSingleAgentLp,       // One agent has a single action: the other's robust best response.
  kZeroSumLp,           // Known rewards (one choice each) and M^1 = -M^0: one LP.
  kSupportEnumeration,  // Equilibrium equations on each support, solved and certified.
  kApproximate,         // No support certified: the least exploitable candidate.
};
const char* StageMethodName(StageMethod method);

struct StageSolution {
  Eigen::VectorXd x, y;                   // The agents' mixed strategies.
  std::array<Eigen::VectorXd, 2> nature;  // Each nature's mix over its choices.
  std::array<double, 2> value = {0, 0};   // f_0(x, y), f_1(x, y).
  // max_i (max f_i over agent i's deviations - f_i(x, y)): 0 up to rounding for a robust
  // equilibrium, and what kApproximate could not remove otherwise.
  double gain = 0;
  StageMethod method = StageMethod::kSupportEnumeration;
  Supports supports;
  int64_t newton_solves = 0;  // Support systems solved (support enumeration only).
};

struct StageOptions {
  // A candidate is accepted when its certified gain is at most this times the payoff scale
  // (max |entry|: the game is solved scaled to 1).
  double tolerance = 1e-9;
  // Support enumeration gives up (kApproximate) after this many Newton solves: a bound on the
  // time one stage game may take (~0.02-0.3 ms per solve, by system size). Random games up to
  // 3 x 3 with 3 nature choices each need at most a few thousand (bench/tabular_bench).
  int64_t max_newton_solves = 50000;
};

// Computes a robust equilibrium of `game`. Deterministic: for general-sum games, supports are
// tried with the agents' support sizes equal first (the only ones a nondegenerate bimatrix
// game has), then the rest; within each phase smallest total size first, then by support
// sizes and masks in increasing order (agent 0, agent 1, nature 0, nature 1). So a pure
// equilibrium with pure natures wins when one exists. `hint` (e.g. the previous
// value-iteration sweep's supports) is tried before all others.
StageSolution SolveStageGame(const StageGame& game, const StageOptions& options = {},
                             const Supports* hint = nullptr);

}  // namespace rmarl::tabular

#endif  // RMARL_TABULAR_STAGE_GAME_H_
