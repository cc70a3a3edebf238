// Robust value iteration (paper eq. 3.1) and the equilibrium check of Definition 2.1 for
// finite robust Markov games.
#ifndef RMARL_TABULAR_ROBUST_VI_H_
#define RMARL_TABULAR_ROBUST_VI_H_

#include <functional>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "tabular/game.h"
#include "tabular/stage_game.h"

namespace rmarl::tabular {

// The stage game of state s given continuation values `value` (agents x states): agent i's
// payoff under nature choice k is R^i_{s,k}(a) + gamma * sum_s' P(s'|s,a) value(i, s').
// A one-agent game gets a dummy second agent with one action and zero payoff.
StageGame BuildStageGame(const RobustGame& game, int state, const Eigen::MatrixXd& value);
// The same from per-choice Q tables: q[i][k] over joint actions.
StageGame StageGameFromQ(const RobustGame& game,
                         const std::vector<std::vector<Eigen::VectorXd>>& q);

// One mixed strategy per agent (a one-agent game's second entry is the dummy's [1]).
struct JointPolicy {
  Eigen::VectorXd x, y;
};

struct ViOptions {
  // Stop when the contraction bound on the error, last change * gamma / (1 - gamma), is at
  // most this times max(1, max |V|).
  double tolerance = 1e-10;
  int max_iterations = 100000;
  StageOptions stage;
  // Called after every iteration with (iteration, max value change).
  std::function<void(int, double)> on_iteration;
};

struct RobustSolution {
  Eigen::MatrixXd value;             // agents x states: the robust values V_i(s).
  std::vector<StageSolution> stage;  // Per state: equilibrium strategies and natures.
  int iterations = 0;
  double last_change = 0;
  bool converged = false;
  // States whose last stage solution is only approximate (see StageMethod::kApproximate).
  // Value iteration stops at the first one: `message` says where.
  int approximate_states = 0;
  // Why it did not converge; empty when it did.
  std::string message;

  std::vector<JointPolicy> Policy() const;
};

// Iterates V_{t+1}^i(s) = f_i(equilibrium of the stage game of s under V_t) from V_0 = 0.
// A contraction for one agent and for zero-sum games; for general-sum games it is not in
// general (as for Nash-VI), so `converged` may be false. Each state's stage solve starts from
// the previous iteration's supports, so the iteration keeps following one equilibrium.
RobustSolution RobustValueIteration(const RobustGame& game, const ViOptions& options = {});

// Definition 2.1 checked over whole stationary policies: for each agent i, with the others
// held at `policy`, the robust value of `policy` (nature worst-case in every state) and the
// robust value of agent i's best stationary deviation (a robust MDP, solved by value
// iteration with one LP per state).
struct EquilibriumCheck {
  Eigen::MatrixXd policy_value;         // agents x states.
  Eigen::MatrixXd best_response_value;  // agents x states.
  std::vector<double> gain;             // Per agent: max_s (best response - policy value).
  double epsilon = 0;                   // max over agents of gain.
};
EquilibriumCheck CheckRobustEquilibrium(const RobustGame& game,
                                        const std::vector<JointPolicy>& policy);

}  // namespace rmarl::tabular

#endif  // RMARL_TABULAR_ROBUST_VI_H_
