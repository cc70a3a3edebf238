// rmarlctl robust-game solve|learn: robust value iteration and robust Nash-Q on a game file.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "absl/flags/usage.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/time/clock.h"
#include "google/protobuf/util/json_util.h"
#include "grpcpp/client_context.h"
#include "replay/client.h"
#include "rmarl/v1/learner.grpc.pb.h"
#include "tabular/game.h"
#include "tabular/nash_q.h"
#include "tabular/robust_vi.h"
#include "tools/eval.h"
#include "tools/robust_game_report.h"
#include "tools/ctl.h"

ABSL_FLAG(double, tolerance, 1e-10,
          "robust-game: value iteration stops when its error bound (last change * gamma / "
          "(1 - gamma)) is at most this times max(1, max |V|)");
ABSL_FLAG(int32_t, max_iterations, 100000, "robust-game: value iteration's iteration limit");
ABSL_FLAG(int64_t, max_newton_solves, 50000,
          "robust-game: support-enumeration budget per general-sum stage game");
ABSL_FLAG(double, residual_tolerance, 1e-6,
          "robust-game solve: exit 1 when an agent gains more than this times max(1, max |V|) "
          "by deviating");
ABSL_FLAG(int64_t, steps, 100000, "robust-game learn: samples from the simulator");
ABSL_FLAG(std::string, schedule, "visit",
          "robust-game learn: step sizes: visit (alpha / n(s,a)^omega), constant (alpha) or "
          "harmonic (alpha * tau / (tau + t))");
ABSL_FLAG(double, alpha, 1.0, "robust-game learn: step-size scale, in (0, 1]");
ABSL_FLAG(double, omega, 0.7, "robust-game learn: visit schedule's exponent, in (0.5, 1]");
ABSL_FLAG(double, tau, 1000, "robust-game learn: harmonic schedule's time scale");
ABSL_FLAG(double, epsilon, 0.2,
          "robust-game learn: probability of a uniformly random joint action");
ABSL_FLAG(bool, update_all_choices, false,
          "robust-game learn: update every nature choice per sample (default: the paper's "
          "eq. 3.3, only the nature's current choice)");
ABSL_FLAG(int64_t, report_every, 0,
          "robust-game learn: distance to the VI solution every this many steps (0: 20 times)");

namespace rmarl::tools {
namespace {

// Value iteration with a progress line on stderr about once a second.
rmarl::tabular::RobustSolution SolveWithProgress(const rmarl::tabular::RobustGame& game) {
  rmarl::tabular::ViOptions o;
  o.tolerance = absl::GetFlag(FLAGS_tolerance);
  o.max_iterations = absl::GetFlag(FLAGS_max_iterations);
  o.stage.max_newton_solves = absl::GetFlag(FLAGS_max_newton_solves);
  const bool progress = absl::GetFlag(FLAGS_progress);
  absl::Time next = absl::Now() + absl::Seconds(1);
  o.on_iteration = [&](int iteration, double change) {
    if (!progress || absl::Now() < next) return;
    next = absl::Now() + absl::Seconds(1);
    std::fprintf(stderr, "robust value iteration: iteration %d, max change %.3g\n", iteration,
                 change);
  };
  return rmarl::tabular::RobustValueIteration(game, o);
}

std::string ViLine(const rmarl::tabular::RobustSolution& vi) {
  if (vi.converged) {
    return absl::StrFormat(
        "robust value iteration: converged after %d iterations (last change "
        "%.3g)\n",
        vi.iterations, vi.last_change);
  }
  return absl::StrFormat("robust value iteration: NOT converged: %s\n", vi.message);
}

// The learn flags, checked before any work is done.
absl::StatusOr<rmarl::tabular::NashQOptions> LearnOptions() {
  namespace tab = rmarl::tabular;
  tab::NashQOptions o;
  o.steps = absl::GetFlag(FLAGS_steps);
  o.seed = absl::GetFlag(FLAGS_seed);
  o.alpha = absl::GetFlag(FLAGS_alpha);
  o.omega = absl::GetFlag(FLAGS_omega);
  o.tau = absl::GetFlag(FLAGS_tau);
  o.epsilon = absl::GetFlag(FLAGS_epsilon);
  o.update_all_choices = absl::GetFlag(FLAGS_update_all_choices);
  o.report_every = absl::GetFlag(FLAGS_report_every);
  const std::string schedule = absl::GetFlag(FLAGS_schedule);
  if (schedule == "visit") {
    o.schedule = tab::StepSchedule::kVisitPower;
  } else if (schedule == "constant") {
    o.schedule = tab::StepSchedule::kConstant;
  } else if (schedule == "harmonic") {
    o.schedule = tab::StepSchedule::kHarmonic;
  } else {
    return absl::InvalidArgumentError(
        absl::StrCat("--schedule: '", schedule, "' is not one of visit, constant, harmonic"));
  }
  if (absl::Status s = tab::ValidateNashQOptions(o); !s.ok()) return s;
  return o;
}

// `solve`: value iteration's solution, certified as a robust equilibrium (exit 0) or not (1).
int Solve(const tabular::RobustGame& game, const tabular::RobustSolution& vi, const char* cmd) {
  const bool json = absl::GetFlag(FLAGS_json);
  if (vi.approximate_states > 0) {
    std::printf("%s%s", GameSummary(game).c_str(), ViLine(vi).c_str());
    std::fprintf(stderr, "%s: %s\n", cmd, vi.message.c_str());
    return 1;
  }
  const tabular::EquilibriumCheck check = tabular::CheckRobustEquilibrium(game, vi.Policy());
  if (json) {
    std::printf("%s\n", SolveJson(game, vi, check).c_str());
  } else {
    std::printf("%s%s%s", GameSummary(game).c_str(), ViLine(vi).c_str(),
                SolutionTable(game, vi.value, vi.stage, check).c_str());
  }
  const double allowed =
      absl::GetFlag(FLAGS_residual_tolerance) * std::max(1.0, vi.value.cwiseAbs().maxCoeff());
  if (!vi.converged || check.epsilon > allowed) {
    std::fprintf(stderr,
                 "%s: not a certified robust equilibrium (%s; deviation gain epsilon %.3g, "
                 "allowed %.3g by --residual_tolerance)\n",
                 cmd, vi.converged ? "converged" : vi.message.c_str(), check.epsilon, allowed);
    return 1;
  }
  return 0;
}

// `learn`: robust Nash-Q with its trace (distances to value iteration's solution when that
// is complete), then the learned policy's equilibrium check.
int Learn(const tabular::RobustGame& game, const tabular::RobustSolution& vi,
          const tabular::NashQOptions& o, const char* cmd) {
  const bool json = absl::GetFlag(FLAGS_json);
  const bool complete = vi.approximate_states == 0;
  // The trace goes to stdout with the table; with --json, to stderr as progress.
  FILE* trace = json ? (absl::GetFlag(FLAGS_progress) ? stderr : nullptr) : stdout;
  if (!json) {
    std::printf("%s%s", GameSummary(game).c_str(), ViLine(vi).c_str());
    if (!complete) std::printf("no reference solution: distances are not measured\n");
    std::printf("robust Nash-Q: %lld steps, seed %llu, %s step sizes, epsilon %g%s\n",
                static_cast<long long>(o.steps), static_cast<unsigned long long>(o.seed),
                absl::GetFlag(FLAGS_schedule).c_str(), o.epsilon,
                o.update_all_choices ? ", every nature choice updated" : "");
  }
  if (trace != nullptr) std::fprintf(trace, "%s", TraceHeader().c_str());
  absl::StatusOr<tabular::NashQResult> learned =
      tabular::RobustNashQ(game, o, complete ? &vi : nullptr, [&](const tabular::NashQReport& r) {
        if (trace == nullptr) return;
        std::fprintf(trace, "%s", TraceLine(r).c_str());
        std::fflush(trace);
      });
  if (!learned.ok()) {
    std::fprintf(stderr, "%s: %s\n", cmd, std::string(learned.status().message()).c_str());
    return 2;
  }
  const tabular::EquilibriumCheck check =
      tabular::CheckRobustEquilibrium(game, learned->Policy());
  if (json) {
    std::printf("%s\n", LearnJson(game, *learned, check, vi).c_str());
  } else {
    std::printf("learned (stage equilibria of the final Q):\n%s",
                SolutionTable(game, learned->value, learned->stage, check).c_str());
  }
  return 0;
}

}  // namespace

// Exit codes: 0 done (solve: a certified robust equilibrium), 1 solve found none it could
// certify, 2 bad input (file, flags).
int RobustGameCommand(const std::string& verb, const std::string& path) {
  const char* cmd = verb == "solve" ? "rmarlctl robust-game solve" : "rmarlctl robust-game learn";
  if (!(absl::GetFlag(FLAGS_tolerance) > 0) || absl::GetFlag(FLAGS_max_iterations) < 1 ||
      absl::GetFlag(FLAGS_max_newton_solves) < 1) {
    std::fprintf(stderr,
                 "%s: --tolerance must be > 0, --max_iterations and --max_newton_solves >= 1\n",
                 cmd);
    return 2;
  }
  absl::StatusOr<tabular::NashQOptions> learn = tabular::NashQOptions();
  if (verb == "learn") learn = LearnOptions();
  if (!learn.ok()) {
    std::fprintf(stderr, "%s: %s\n", cmd, std::string(learn.status().message()).c_str());
    return 2;
  }
  learn->stage.max_newton_solves = absl::GetFlag(FLAGS_max_newton_solves);
  absl::StatusOr<tabular::RobustGame> game = tabular::LoadRobustGame(path);
  if (!game.ok()) {
    std::fprintf(stderr, "%s: %s\n", cmd, std::string(game.status().message()).c_str());
    return 2;
  }
  const tabular::RobustSolution vi = SolveWithProgress(*game);
  return verb == "solve" ? Solve(*game, vi, cmd) : Learn(*game, vi, *learn, cmd);
}

}  // namespace rmarl::tools
