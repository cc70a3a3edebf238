// Robust Nash-Q learning (paper eq. 3.3): model-free Q-learning of every agent's
// Q_i(s, a, R) over (state, joint action, nature choice) from transitions sampled from a
// simulator of the game, with the stage-game equilibrium of the current Q at every step.
// The learner knows the uncertainty sets (it must, to play the nature), not P.
#ifndef RMARL_TABULAR_NASH_Q_H_
#define RMARL_TABULAR_NASH_Q_H_

#include <cstdint>
#include <functional>
#include <vector>

#include "Eigen/Core"
#include "absl/status/statusor.h"
#include "tabular/game.h"
#include "tabular/robust_vi.h"
#include "tabular/stage_game.h"

namespace rmarl::tabular {

enum class StepSchedule {
  kConstant,    // alpha_t = alpha.
  kVisitPower,  // alpha_t = alpha / n^omega, n the updates of the entry Q_i(s, a, R) so far.
  kHarmonic,    // alpha_t = alpha * tau / (tau + t).
};

struct NashQOptions {
  int64_t steps = 100000;
  uint64_t seed = 1;
  StepSchedule schedule = StepSchedule::kVisitPower;
  double alpha = 1.0;
  double omega = 0.7;  // kVisitPower, in (0.5, 1] (Robbins-Monro).
  double tau = 1000;   // kHarmonic, > 0.
  // Behaviour: with probability epsilon a uniformly random joint action and uniformly random
  // nature choices, otherwise each agent samples from its current equilibrium strategy (the
  // paper's a_t ~ pi_{*,t}) and each nature from its own. Q-learning needs every
  // (s, a, R) tried infinitely often, hence the default.
  double epsilon = 0.2;
  // false (the paper's 3.3): update only Q_i(s_t, a_t, R_t) for the nature's choice R_t.
  // true: update every nature choice from the same transition (the reward of each choice is
  // known). Both have the fixed point Q* = R + gamma P V*; true gets there faster.
  bool update_all_choices = false;
  // Distance to the reference is measured every this many steps (0: 20 times in all).
  int64_t report_every = 0;
  StageOptions stage;
};

struct NashQReport {
  int64_t step = 0;
  double value_error = 0;  // max_{i,s} |V_Q(i, s) - V*(i, s)|, V_Q the stage values of Q.
  double q_error = 0;      // max |Q - Q*|, Q* = R + gamma P V* of the reference.
  int states_visited = 0;
};

struct NashQResult {
  // q[s][i][k]: agent i's Q over joint actions at state s under nature choice k.
  std::vector<std::vector<std::vector<Eigen::VectorXd>>> q;
  Eigen::MatrixXd value;  // agents x states: the stage-game values of the final Q.
  std::vector<StageSolution> stage;
  std::vector<int64_t> visits;  // Per state.
  std::vector<NashQReport> trace;

  std::vector<JointPolicy> Policy() const;
};

// InvalidArgument naming the option (as its rmarlctl flag) when one is out of range.
absl::Status ValidateNashQOptions(const NashQOptions& options);

// Runs robust Nash-Q. `reference` (optional, e.g. from RobustValueIteration) is what the
// trace measures the distance to; `on_report` is called with each trace entry.
absl::StatusOr<NashQResult> RobustNashQ(
    const RobustGame& game, const NashQOptions& options, const RobustSolution* reference,
    const std::function<void(const NashQReport&)>& on_report = nullptr);

}  // namespace rmarl::tabular

#endif  // RMARL_TABULAR_NASH_Q_H_
