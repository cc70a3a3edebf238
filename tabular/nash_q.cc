#include "tabular/nash_q.h"

#include <array>
#include <cmath>
#include <limits>
#include <random>

#include "absl/strings/str_cat.h"

namespace rmarl::tabular {
namespace {

// Uniform in [0, 1) from the top 53 bits: the same stream on every platform.
double Uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

int SampleIndex(const Eigen::VectorXd& p, std::mt19937_64& rng) {
  const double u = Uniform01(rng);
  double cumulative = 0;
  for (int k = 0; k < p.size(); ++k) {
    cumulative += p[k];
    if (u < cumulative) return k;
  }
  for (int k = static_cast<int>(p.size()) - 1; k >= 0; --k) {
    if (p[k] > 0) return k;  // Rounding left u above the total.
  }
  return 0;
}

int UniformIndex(int n, std::mt19937_64& rng) {
  return std::min(n - 1, static_cast<int>(Uniform01(rng) * n));
}

}  // namespace

absl::Status ValidateNashQOptions(const NashQOptions& o) {
  auto bad = [](const char* flag, double v, const char* want) {
    return absl::InvalidArgumentError(absl::StrCat(flag, ": must be ", want, ", got ", v));
  };
  if (o.steps < 1) return bad("--steps", static_cast<double>(o.steps), ">= 1");
  if (!(o.alpha > 0 && o.alpha <= 1)) return bad("--alpha", o.alpha, "in (0, 1]");
  if (o.schedule == StepSchedule::kVisitPower && !(o.omega > 0.5 && o.omega <= 1)) {
    return bad("--omega", o.omega, "in (0.5, 1]");
  }
  if (o.schedule == StepSchedule::kHarmonic && !(o.tau > 0 && std::isfinite(o.tau))) {
    return bad("--tau", o.tau, "> 0");
  }
  if (!(o.epsilon >= 0 && o.epsilon <= 1)) return bad("--epsilon", o.epsilon, "in [0, 1]");
  if (o.report_every < 0) {
    return bad("--report_every", static_cast<double>(o.report_every), ">= 0");
  }
  return absl::OkStatus();
}

std::vector<JointPolicy> NashQResult::Policy() const {
  std::vector<JointPolicy> out;
  for (const StageSolution& s : stage) out.push_back({s.x, s.y});
  return out;
}

absl::StatusOr<NashQResult> RobustNashQ(const RobustGame& game, const NashQOptions& options,
                                        const RobustSolution* reference,
                                        const std::function<void(const NashQReport&)>& on_report) {
  if (absl::Status s = ValidateNashQOptions(options); !s.ok()) return s;
  const int agents = game.num_agents(), states = game.num_states;
  const int joint = game.num_joint_actions;
  const int m = game.actions(0), n = game.actions(1);

  NashQResult out;
  out.q.resize(states);
  for (int s = 0; s < states; ++s) {
    out.q[s].resize(agents);
    for (int i = 0; i < agents; ++i) {
      out.q[s][i].assign(game.reward[s][i].choices.size(), Eigen::VectorXd::Zero(joint));
    }
  }
  out.stage.resize(states);
  out.visits.assign(states, 0);
  std::vector<bool> dirty(states, true);
  std::vector<Supports> hints(states);
  // Updates of each entry Q_i(s, a, k), for the visit-count step size.
  std::vector<std::vector<std::vector<std::vector<int64_t>>>> counts(states);
  for (int s = 0; s < states; ++s) {
    counts[s].resize(agents);
    for (int i = 0; i < agents; ++i) {
      counts[s][i].assign(game.reward[s][i].choices.size(), std::vector<int64_t>(joint, 0));
    }
  }
  auto stage_at = [&](int s) -> const StageSolution& {
    if (dirty[s]) {
      out.stage[s] = SolveStageGame(StageGameFromQ(game, out.q[s]), options.stage, &hints[s]);
      hints[s] = out.stage[s].supports;
      dirty[s] = false;
    }
    return out.stage[s];
  };

  // Q* = R + gamma P V* of the reference, for the trace.
  std::vector<std::vector<std::vector<Eigen::VectorXd>>> q_star;
  if (reference != nullptr) {
    q_star.resize(states);
    for (int s = 0; s < states; ++s) {
      q_star[s].resize(agents);
      for (int i = 0; i < agents; ++i) {
        const Eigen::VectorXd cont =
            game.gamma * (game.transition[s] * reference->value.row(i).transpose());
        for (const Eigen::VectorXd& r : game.reward[s][i].choices) q_star[s][i].push_back(r + cont);
      }
    }
  }
  auto report = [&](int64_t step) {
    NashQReport r;
    r.step = step;
    r.value_error = r.q_error = std::numeric_limits<double>::quiet_NaN();
    for (int s = 0; s < states; ++s) r.states_visited += out.visits[s] > 0;
    if (reference != nullptr) {
      r.value_error = r.q_error = 0;
      for (int s = 0; s < states; ++s) {
        const StageSolution& sol = stage_at(s);
        for (int i = 0; i < agents; ++i) {
          r.value_error = std::max(r.value_error, std::abs(sol.value[i] - reference->value(i, s)));
          for (size_t k = 0; k < out.q[s][i].size(); ++k) {
            r.q_error =
                std::max(r.q_error, (out.q[s][i][k] - q_star[s][i][k]).cwiseAbs().maxCoeff());
          }
        }
      }
    }
    out.trace.push_back(r);
    if (on_report) on_report(r);
  };

  const int64_t every =
      options.report_every > 0 ? options.report_every : std::max<int64_t>(1, options.steps / 20);
  std::mt19937_64 rng(options.seed);
  int state = game.initial_state;
  for (int64_t t = 1; t <= options.steps; ++t) {
    const StageSolution& here = stage_at(state);
    const bool explore = Uniform01(rng) < options.epsilon;
    const int a0 = explore ? UniformIndex(m, rng) : SampleIndex(here.x, rng);
    const int a1 = explore ? UniformIndex(n, rng) : SampleIndex(here.y, rng);
    const int a = game.JointIndex(a0, a1);
    // Nature i's choice at s_t: from its strategy of Q_t, or uniform when exploring (Q of a
    // choice never tried would otherwise keep its initial value; with rewards below it that
    // choice looks best for the agent, and nature would never try it).
    std::array<int, 2> chosen = {0, 0};
    for (int i = 0; i < agents; ++i) {
      const int choices = static_cast<int>(game.reward[state][i].choices.size());
      chosen[i] = explore ? UniformIndex(choices, rng) : SampleIndex(here.nature[i], rng);
    }
    const int next = SampleIndex(game.transition[state].row(a).transpose(), rng);
    std::array<double, 2> next_value = {0, 0};
    {
      const StageSolution& there = stage_at(next);
      next_value = there.value;
    }
    for (int i = 0; i < agents; ++i) {
      const auto& choices = game.reward[state][i].choices;
      const int first = options.update_all_choices ? 0 : chosen[i];
      const int last =
          options.update_all_choices ? static_cast<int>(choices.size()) - 1 : chosen[i];
      for (int k = first; k <= last; ++k) {
        const int64_t visit = ++counts[state][i][k][a];
        double alpha = options.alpha;
        if (options.schedule == StepSchedule::kVisitPower) {
          alpha = options.alpha / std::pow(static_cast<double>(visit), options.omega);
        } else if (options.schedule == StepSchedule::kHarmonic) {
          alpha = options.alpha * options.tau / (options.tau + static_cast<double>(t - 1));
        }
        const double target = choices[k][a] + game.gamma * next_value[i];
        double& q = out.q[state][i][k][a];
        q += alpha * (target - q);
      }
    }
    ++out.visits[state];
    dirty[state] = true;
    state = next;
    if (t % every == 0 || t == options.steps) report(t);
  }
  out.value = Eigen::MatrixXd::Zero(agents, states);
  for (int s = 0; s < states; ++s) {
    const StageSolution& sol = stage_at(s);
    for (int i = 0; i < agents; ++i) out.value(i, s) = sol.value[i];
  }
  return out;
}

}  // namespace rmarl::tabular
