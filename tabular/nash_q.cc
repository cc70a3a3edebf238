#include "tabular/nash_q.h"

#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <utility>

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

namespace {

// One run of robust Nash-Q: the tables, the step (behaviour, transition, update), the trace.
class NashQRun {
 public:
  NashQRun(const RobustGame& game, const NashQOptions& options, const RobustSolution* reference,
           const std::function<void(const NashQReport&)>& on_report)
      : game_(game),
        o_(options),
        reference_(reference),
        on_report_(on_report),
        rng_(options.seed),
        dirty_(game.num_states, true),
        hints_(game.num_states) {
    const int states = game.num_states, agents = game.num_agents();
    out_.q.resize(states);
    counts_.resize(states);
    for (int s = 0; s < states; ++s) {
      out_.q[s].resize(agents);
      counts_[s].resize(agents);
      for (int i = 0; i < agents; ++i) {
        const size_t choices = game.reward[s][i].choices.size();
        out_.q[s][i].assign(choices, Eigen::VectorXd::Zero(game.num_joint_actions));
        counts_[s][i].assign(choices, std::vector<int64_t>(game.num_joint_actions, 0));
      }
    }
    out_.stage.resize(states);
    out_.visits.assign(states, 0);
    if (reference != nullptr) InitReferenceQ();
  }

  NashQResult Run() {
    const int64_t every =
        o_.report_every > 0 ? o_.report_every : std::max<int64_t>(1, o_.steps / 20);
    int state = game_.initial_state;
    for (int64_t t = 1; t <= o_.steps; ++t) {
      state = Step(t, state);
      if (t % every == 0 || t == o_.steps) Report(t);
    }
    out_.value = Eigen::MatrixXd::Zero(game_.num_agents(), game_.num_states);
    for (int s = 0; s < game_.num_states; ++s) {
      const StageSolution& sol = StageAt(s);
      for (int i = 0; i < game_.num_agents(); ++i) out_.value(i, s) = sol.value[i];
    }
    return std::move(out_);
  }

 private:
  // The stage-game equilibrium of the current Q at s, re-solved only after Q(s) changed
  // (warm-started from the previous supports).
  const StageSolution& StageAt(int s) {
    if (dirty_[s]) {
      out_.stage[s] = SolveStageGame(StageGameFromQ(game_, out_.q[s]), o_.stage, &hints_[s]);
      hints_[s] = out_.stage[s].supports;
      dirty_[s] = false;
    }
    return out_.stage[s];
  }

  // Q* = R + gamma P V* of the reference, for the trace.
  void InitReferenceQ() {
    q_star_.resize(game_.num_states);
    for (int s = 0; s < game_.num_states; ++s) {
      q_star_[s].resize(game_.num_agents());
      for (int i = 0; i < game_.num_agents(); ++i) {
        const Eigen::VectorXd cont =
            game_.gamma * (game_.transition[s] * reference_->value.row(i).transpose());
        for (const Eigen::VectorXd& r : game_.reward[s][i].choices) {
          q_star_[s][i].push_back(r + cont);
        }
      }
    }
  }

  // One transition from `state` and the updates it drives; returns the next state.
  int Step(int64_t t, int state) {
    const StageSolution& here = StageAt(state);
    const bool explore = Uniform01(rng_) < o_.epsilon;
    const int a0 = explore ? UniformIndex(game_.actions(0), rng_) : SampleIndex(here.x, rng_);
    const int a1 = explore ? UniformIndex(game_.actions(1), rng_) : SampleIndex(here.y, rng_);
    const int a = game_.JointIndex(a0, a1);
    // Nature i's choice at s_t: from its strategy of Q_t, or uniform when exploring (Q of a
    // choice never tried would otherwise keep its initial value; with rewards below it that
    // choice looks best for the agent, and nature would never try it).
    std::array<int, 2> chosen = {0, 0};
    for (int i = 0; i < game_.num_agents(); ++i) {
      const int choices = static_cast<int>(game_.reward[state][i].choices.size());
      chosen[i] = explore ? UniformIndex(choices, rng_) : SampleIndex(here.nature[i], rng_);
    }
    const int next = SampleIndex(game_.transition[state].row(a).transpose(), rng_);
    const std::array<double, 2> next_value = StageAt(next).value;
    for (int i = 0; i < game_.num_agents(); ++i) {
      const auto& choices = game_.reward[state][i].choices;
      const int first = o_.update_all_choices ? 0 : chosen[i];
      const int last = o_.update_all_choices ? static_cast<int>(choices.size()) - 1 : chosen[i];
      for (int k = first; k <= last; ++k) {
        const double alpha = StepSize(t, ++counts_[state][i][k][a]);
        const double target = choices[k][a] + game_.gamma * next_value[i];
        double& q = out_.q[state][i][k][a];
        q += alpha * (target - q);
      }
    }
    ++out_.visits[state];
    dirty_[state] = true;
    return next;
  }

  double StepSize(int64_t t, int64_t visit) const {
    switch (o_.schedule) {
      case StepSchedule::kVisitPower:
        return o_.alpha / std::pow(static_cast<double>(visit), o_.omega);
      case StepSchedule::kHarmonic:
        return o_.alpha * o_.tau / (o_.tau + static_cast<double>(t - 1));
      case StepSchedule::kConstant:
        break;
    }
    return o_.alpha;
  }

  void Report(int64_t step) {
    NashQReport r;
    r.step = step;
    r.value_error = r.q_error = std::numeric_limits<double>::quiet_NaN();
    for (int s = 0; s < game_.num_states; ++s) r.states_visited += out_.visits[s] > 0;
    if (reference_ != nullptr) {
      r.value_error = r.q_error = 0;
      for (int s = 0; s < game_.num_states; ++s) {
        const StageSolution& sol = StageAt(s);
        for (int i = 0; i < game_.num_agents(); ++i) {
          r.value_error =
              std::max(r.value_error, std::abs(sol.value[i] - reference_->value(i, s)));
          for (size_t k = 0; k < out_.q[s][i].size(); ++k) {
            r.q_error =
                std::max(r.q_error, (out_.q[s][i][k] - q_star_[s][i][k]).cwiseAbs().maxCoeff());
          }
        }
      }
    }
    out_.trace.push_back(r);
    if (on_report_) on_report_(r);
  }

  const RobustGame& game_;
  const NashQOptions& o_;
  const RobustSolution* const reference_;
  const std::function<void(const NashQReport&)>& on_report_;
  std::mt19937_64 rng_;
  NashQResult out_;
  std::vector<bool> dirty_;
  std::vector<Supports> hints_;
  // Updates of each entry Q_i(s, a, k), for the visit-count step size.
  std::vector<std::vector<std::vector<std::vector<int64_t>>>> counts_;
  std::vector<std::vector<std::vector<Eigen::VectorXd>>> q_star_;
};

}  // namespace

absl::StatusOr<NashQResult> RobustNashQ(const RobustGame& game, const NashQOptions& options,
                                        const RobustSolution* reference,
                                        const std::function<void(const NashQReport&)>& on_report) {
  if (absl::Status s = ValidateNashQOptions(options); !s.ok()) return s;
  return NashQRun(game, options, reference, on_report).Run();
}

}  // namespace rmarl::tabular
