#include "tabular/robust_vi.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"

namespace rmarl::tabular {
namespace {

using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

Eigen::MatrixXd Reshape(const Eigen::VectorXd& joint, int m, int n) {
  return Eigen::Map<const RowMajor>(joint.data(), m, n);
}

// Sweeps of a gamma-contraction until the change is below `tolerance` (with a guard for
// gamma close to 1).
int SweepLimit(double gamma) {
  if (gamma <= 0) return 2;
  return static_cast<int>(std::min(1e6, std::ceil(std::log(1e-15) / std::log(gamma)) + 10));
}

}  // namespace

StageGame BuildStageGame(const RobustGame& game, int state, const Eigen::MatrixXd& value) {
  const int m = game.actions(0), n = game.actions(1);
  StageGame g;
  for (int i = 0; i < game.num_agents(); ++i) {
    const Eigen::VectorXd continuation =
        game.gamma * (game.transition[state] * value.row(i).transpose());
    for (const Eigen::VectorXd& r : game.reward[state][i].choices) {
      g.payoffs[i].push_back(Reshape(r + continuation, m, n));
    }
  }
  if (game.num_agents() == 1) g.payoffs[1].push_back(Eigen::MatrixXd::Zero(m, n));
  return g;
}

StageGame StageGameFromQ(const RobustGame& game,
                         const std::vector<std::vector<Eigen::VectorXd>>& q) {
  const int m = game.actions(0), n = game.actions(1);
  StageGame g;
  for (int i = 0; i < game.num_agents(); ++i) {
    for (const Eigen::VectorXd& qk : q[i]) g.payoffs[i].push_back(Reshape(qk, m, n));
  }
  if (game.num_agents() == 1) g.payoffs[1].push_back(Eigen::MatrixXd::Zero(m, n));
  return g;
}

std::vector<JointPolicy> RobustSolution::Policy() const {
  std::vector<JointPolicy> out;
  for (const StageSolution& s : stage) out.push_back({s.x, s.y});
  return out;
}

RobustSolution RobustValueIteration(const RobustGame& game, const ViOptions& options) {
  const int agents = game.num_agents(), states = game.num_states;
  RobustSolution out;
  out.value = Eigen::MatrixXd::Zero(agents, states);
  out.stage.resize(states);
  std::vector<Supports> hints(states);
  for (int it = 1; it <= options.max_iterations; ++it) {
    Eigen::MatrixXd next(agents, states);
    int approximate = 0;
    for (int s = 0; s < states; ++s) {
      StageSolution sol =
          SolveStageGame(BuildStageGame(game, s, out.value), options.stage, &hints[s]);
      hints[s] = sol.supports;
      approximate += sol.method == StageMethod::kApproximate;
      for (int i = 0; i < agents; ++i) next(i, s) = sol.value[i];
      if (sol.method == StageMethod::kApproximate) {
        // Every later sweep would spend the whole budget here again: stop and say why.
        out.stage[s] = std::move(sol);
        out.approximate_states = approximate;
        out.iterations = it;
        out.message =
            absl::StrCat("state ", game.state_names[s], ": no certified stage equilibrium within ",
                         options.stage.max_newton_solves,
                         " Newton solves of support enumeration (best candidate's gain ",
                         out.stage[s].gain, "); the game is beyond the exact general-sum solver");
        return out;
      }
      out.stage[s] = std::move(sol);
    }
    out.last_change = (next - out.value).cwiseAbs().maxCoeff();
    out.value = std::move(next);
    out.iterations = it;
    out.approximate_states = approximate;
    if (options.on_iteration) options.on_iteration(it, out.last_change);
    // For a gamma-contraction the distance to the fixed point is at most
    // change * gamma / (1 - gamma): stop when that is within the tolerance.
    const double bound = game.gamma < 1 ? out.last_change * game.gamma / (1 - game.gamma) : 0;
    if (bound <= options.tolerance * std::max(1.0, out.value.cwiseAbs().maxCoeff())) {
      out.converged = true;
      break;
    }
  }
  if (!out.converged && out.message.empty()) {
    const bool general_sum = std::any_of(
        out.stage.begin(), out.stage.end(),
        [](const StageSolution& st) { return st.method == StageMethod::kSupportEnumeration; });
    out.message = absl::StrCat(
        "after ", out.iterations, " iterations the last change was ", out.last_change,
        ", error bound (change * gamma / (1 - gamma)) above tolerance ", options.tolerance,
        " x max(1, max |V|)", general_sum ? " (general-sum robust VI need not converge)" : "");
  }
  return out;
}

EquilibriumCheck CheckRobustEquilibrium(const RobustGame& game,
                                        const std::vector<JointPolicy>& policy) {
  const int agents = game.num_agents(), states = game.num_states;
  EquilibriumCheck out;
  out.policy_value = Eigen::MatrixXd::Zero(agents, states);
  out.best_response_value = Eigen::MatrixXd::Zero(agents, states);
  const int sweeps = SweepLimit(game.gamma);
  for (int i = 0; i < agents; ++i) {
    // value row i only: the other agents' rows do not enter agent i's payoffs.
    for (int pass = 0; pass < 2; ++pass) {
      Eigen::MatrixXd v = Eigen::MatrixXd::Zero(agents, states);
      for (int sweep = 0; sweep < sweeps; ++sweep) {
        Eigen::MatrixXd next = v;
        for (int s = 0; s < states; ++s) {
          const StageGame g = BuildStageGame(game, s, v);
          const JointPolicy& p = policy[s];
          next(i, s) = pass == 0 ? RobustPayoff(g, i, p.x, p.y)
                                 : RobustBestResponse(g, i, i == 0 ? p.y : p.x).value;
        }
        const double change = (next - v).cwiseAbs().maxCoeff();
        v = std::move(next);
        if (change <= 1e-13 * std::max(1.0, v.cwiseAbs().maxCoeff())) break;
      }
      (pass == 0 ? out.policy_value : out.best_response_value).row(i) = v.row(i);
    }
    out.gain.push_back(
        std::max(0.0, (out.best_response_value.row(i) - out.policy_value.row(i)).maxCoeff()));
  }
  out.epsilon = *std::max_element(out.gain.begin(), out.gain.end());
  return out;
}

}  // namespace rmarl::tabular
