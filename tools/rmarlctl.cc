// rmarlctl: the operator's command line.
//   rmarlctl status --learner=HOST:PORT [--replay=HOST:PORT] [--watch] [--interval_s=2] [--json]
//   rmarlctl eval --agents=RUN_DIR [--adversaries=RUN_DIR] [--lambda=L] [--episodes=1000]
//                 [--seed=1] [--sample] [--envs=100] [--json] [--progress]
//   rmarlctl robust-game solve FILE [--tolerance=1e-10] [--max_iterations=N] [--json]
//   rmarlctl robust-game learn FILE [--steps=N] [--schedule=visit|constant|harmonic]
//                 [--alpha] [--omega] [--tau] [--epsilon] [--update_all_choices]
//                 [--report_every] [--seed] [--json]
// Prints the learner's training status (and the replay server's Info, directly from
// --replay when given, else as the learner last saw it) as a table, or as JSON. Exits 1 with
// a clear message when the learner (or the given replay server) does not answer.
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

ABSL_FLAG(std::string, learner, "127.0.0.1:50052", "Learner address");
ABSL_FLAG(std::string, replay, "", "Replay server address (optional: queried directly)");
ABSL_FLAG(bool, watch, false, "Refresh every --interval_s until interrupted");
ABSL_FLAG(double, interval_s, 2.0, "Refresh interval for --watch");
ABSL_FLAG(bool, json, false, "Print JSON (one object per refresh) instead of a table");
ABSL_FLAG(double, timeout_s, 5.0, "Deadline of each RPC");
ABSL_FLAG(std::string, agents, "", "eval: run directory of the agents team");
ABSL_FLAG(std::string, adversaries, "",
          "eval: run directory of the adversaries (default: --agents)");
ABSL_FLAG(double, lambda, -1, "eval: reward uncertainty (default: the agents run's)");
ABSL_FLAG(int64_t, episodes, 1000, "eval: episodes to play");
ABSL_FLAG(uint64_t, seed, 1, "eval: seed of the episodes (same seed, same episodes)");
ABSL_FLAG(bool, sample, false, "eval: sample actions (Gumbel-softmax) instead of deterministic");
ABSL_FLAG(int32_t, envs, 100, "eval: games stepped together");
ABSL_FLAG(bool, progress, true, "eval and robust-game: progress on stderr");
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

namespace {

std::string Ago(int64_t unix_ms) {
  if (unix_ms <= 0) return "never";
  return absl::StrFormat("%.1fs ago", (absl::ToUnixMillis(absl::Now()) - unix_ms) / 1000.0);
}

std::string Table(const rmarl::v1::TrainingStatus& s, const rmarl::v1::ReplayInfo& r,
                  const std::string& replay_note) {
  std::string out;
  absl::StrAppendFormat(
      &out, "run %s  (%s, %s)  up %.0fs%s\n", s.run_id(), s.config().env().scenario(),
      absl::StrFormat("lambda %g", s.config().env().reward_uncertainty().lambda()),
      s.uptime_ms() / 1000.0, s.finished() ? "  FINISHED" : "");
  const double progress =
      s.max_env_steps() > 0 ? 100.0 * s.env_steps() / static_cast<double>(s.max_env_steps()) : 0;
  absl::StrAppendFormat(&out, "env steps  %d / %d (%.1f%%)   %.0f steps/s\n", s.env_steps(),
                        s.max_env_steps(), progress, s.env_steps_per_s());
  absl::StrAppendFormat(&out, "updates    %d   %.2f upd/s   weights version %d\n", s.updates(),
                        s.updates_per_s(), s.weights_version());
  if (s.weight_swaps() > 0) {
    absl::StrAppendFormat(&out, "weight swap latency  p50 %.2f ms  p99 %.2f ms  (%d swaps)\n",
                          s.weight_swap_latency_p50_us() / 1000.0,
                          s.weight_swap_latency_p99_us() / 1000.0, s.weight_swaps());
  }
  absl::StrAppendFormat(&out, "last checkpoint  %s\n",
                        s.last_checkpoint().empty() ? "none" : s.last_checkpoint());
  absl::StrAppendFormat(&out, "\nreplay %s%s\n", s.replay_address(), replay_note);
  if (r.capacity() > 0) {
    const rmarl::v1::RateLimiterInfo& l = r.rate_limiter();
    absl::StrAppendFormat(&out,
                          "  size %d / %d   inserts %d   sampled %d   limiter %.2f samples/insert"
                          "  diff %.0f in [%.0f, %.0f]  waiting: %d inserts, %d samples\n",
                          r.size(), r.capacity(), r.total_inserts(), r.total_sampled(),
                          l.samples_per_insert(), l.current_diff(), l.min_diff(), l.max_diff(),
                          l.inserts_waiting(), l.samples_waiting());
  } else if (!s.replay_error().empty()) {
    absl::StrAppendFormat(&out, "  not answering: %s\n", s.replay_error());
  }
  absl::StrAppendFormat(&out, "\nteams (last %d episodes)\n",
                        s.teams_size() > 0 ? s.teams(0).episodes() : 0);
  for (const rmarl::v1::TeamStatus& t : s.teams()) {
    absl::StrAppendFormat(&out, "  %-12s true %9.2f   noisy %9.2f", t.team(), t.mean_true_return(),
                          t.mean_noisy_return());
    std::vector<std::string> m;
    for (const auto& [name, value] : t.metrics())
      m.push_back(absl::StrFormat("%s %.3f", name, value));
    std::sort(m.begin(), m.end());
    if (!m.empty()) absl::StrAppend(&out, "   ", absl::StrJoin(m, "  "));
    out += "\n";
  }
  absl::StrAppendFormat(&out, "\nactors  %d live of %d\n", s.live_actors(), s.actors_size());
  absl::StrAppendFormat(&out, "  %-20s %-6s %-12s %8s %5s %12s %9s\n", "id", "state", "last seen",
                        "version", "lag", "env steps", "episodes");
  for (const rmarl::v1::ActorStatus& a : s.actors()) {
    absl::StrAppendFormat(&out, "  %-20d %-6s %-12s %8d %5d %12d %9d\n", a.actor_id(),
                          a.alive() ? "live" : "DEAD", Ago(a.last_seen_unix_ms()),
                          a.policy_version(), a.policy_lag(), a.env_steps(), a.episodes());
  }
  return out;
}

int Status() {
  auto stub =
      rmarl::v1::LearnerService::NewStub(rmarl::replay::MakeChannel(absl::GetFlag(FLAGS_learner)));
  const std::string replay_address = absl::GetFlag(FLAGS_replay);
  std::unique_ptr<rmarl::replay::ReplayClient> replay;
  if (!replay_address.empty())
    replay = std::make_unique<rmarl::replay::ReplayClient>(replay_address);
  const absl::Duration timeout = absl::Seconds(absl::GetFlag(FLAGS_timeout_s));
  for (;;) {
    grpc::ClientContext context;
    context.set_deadline(absl::ToChronoTime(absl::Now() + timeout));
    rmarl::v1::TrainingStatus status;
    const grpc::Status rpc = stub->GetStatus(&context, rmarl::v1::StatusRequest(), &status);
    if (!rpc.ok()) {
      std::fprintf(stderr, "rmarlctl: the learner at %s did not answer: %s\n",
                   absl::GetFlag(FLAGS_learner).c_str(), rpc.error_message().c_str());
      return 1;
    }
    rmarl::v1::ReplayInfo info = status.replay();
    std::string note = " (as the learner sees it)";
    if (replay != nullptr) {
      absl::StatusOr<rmarl::v1::ReplayInfo> direct = replay->Info(timeout);
      if (!direct.ok()) {
        std::fprintf(stderr, "rmarlctl: the replay server at %s did not answer: %s\n",
                     replay_address.c_str(), std::string(direct.status().message()).c_str());
        return 1;
      }
      info = *direct;
      note = "";
    }
    if (absl::GetFlag(FLAGS_json)) {
      google::protobuf::util::JsonPrintOptions options;
      options.preserve_proto_field_names = true;
      options.always_print_primitive_fields = true;
      std::string status_json, replay_json;
      (void)google::protobuf::util::MessageToJsonString(status, &status_json, options);
      (void)google::protobuf::util::MessageToJsonString(info, &replay_json, options);
      std::printf("{\"status\":%s,\"replay\":%s}\n", status_json.c_str(), replay_json.c_str());
    } else {
      if (absl::GetFlag(FLAGS_watch) && isatty(1)) std::printf("\033[H\033[2J");
      std::printf("%s", Table(status, info, note).c_str());
    }
    std::fflush(stdout);
    if (!absl::GetFlag(FLAGS_watch)) return 0;
    absl::SleepFor(absl::Seconds(absl::GetFlag(FLAGS_interval_s)));
  }
}

int Eval() {
  rmarl::tools::EvalOptions o;
  o.agents_run = absl::GetFlag(FLAGS_agents);
  o.adversaries_run = absl::GetFlag(FLAGS_adversaries);
  o.lambda = absl::GetFlag(FLAGS_lambda);
  o.episodes = absl::GetFlag(FLAGS_episodes);
  o.seed = absl::GetFlag(FLAGS_seed);
  o.sample = absl::GetFlag(FLAGS_sample);
  o.envs = absl::GetFlag(FLAGS_envs);
  o.progress = absl::GetFlag(FLAGS_progress);
  if (o.agents_run.empty()) {
    std::fprintf(stderr, "rmarlctl eval: --agents=RUN_DIR is required\n");
    return 2;
  }
  absl::StatusOr<rmarl::tools::EvalResult> r = rmarl::tools::Evaluate(o);
  if (!r.ok()) {
    std::fprintf(stderr, "rmarlctl eval: %s\n", std::string(r.status().message()).c_str());
    return absl::IsNotFound(r.status()) ? 1 : 2;
  }
  const std::string out = absl::GetFlag(FLAGS_json) ? rmarl::tools::EvalToJson(*r, o) + "\n"
                                                    : rmarl::tools::EvalToTable(*r, o);
  std::printf("%s", out.c_str());
  return 0;
}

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

// Exit codes: 0 done (solve: a certified robust equilibrium), 1 solve found none it could
// certify, 2 bad input (file, flags).
int RobustGame(const std::string& verb, const std::string& path) {
  namespace tab = rmarl::tabular;
  const char* cmd = verb == "solve" ? "rmarlctl robust-game solve" : "rmarlctl robust-game learn";
  if (!(absl::GetFlag(FLAGS_tolerance) > 0) || absl::GetFlag(FLAGS_max_iterations) < 1 ||
      absl::GetFlag(FLAGS_max_newton_solves) < 1) {
    std::fprintf(stderr,
                 "%s: --tolerance must be > 0, --max_iterations and --max_newton_solves >= 1\n",
                 cmd);
    return 2;
  }
  absl::StatusOr<tab::NashQOptions> learn = tab::NashQOptions();
  if (verb == "learn") learn = LearnOptions();
  if (!learn.ok()) {
    std::fprintf(stderr, "%s: %s\n", cmd, std::string(learn.status().message()).c_str());
    return 2;
  }
  learn->stage.max_newton_solves = absl::GetFlag(FLAGS_max_newton_solves);
  absl::StatusOr<tab::RobustGame> game = tab::LoadRobustGame(path);
  if (!game.ok()) {
    std::fprintf(stderr, "%s: %s\n", cmd, std::string(game.status().message()).c_str());
    return 2;
  }
  const bool json = absl::GetFlag(FLAGS_json);
  const tab::RobustSolution vi = SolveWithProgress(*game);
  // Value iteration stops at a state it cannot certify, leaving later states unsolved.
  const bool complete = vi.approximate_states == 0;
  if (verb == "solve") {
    if (!complete) {
      std::printf("%s%s", rmarl::tools::GameSummary(*game).c_str(), ViLine(vi).c_str());
      std::fprintf(stderr, "%s: %s\n", cmd, vi.message.c_str());
      return 1;
    }
    const tab::EquilibriumCheck check = tab::CheckRobustEquilibrium(*game, vi.Policy());
    if (json) {
      std::printf("%s\n", rmarl::tools::SolveJson(*game, vi, check).c_str());
    } else {
      std::printf("%s%s%s", rmarl::tools::GameSummary(*game).c_str(), ViLine(vi).c_str(),
                  rmarl::tools::SolutionTable(*game, vi.value, vi.stage, check).c_str());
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
  const tab::NashQOptions& o = *learn;
  // The trace goes to stdout with the table; with --json, to stderr as progress.
  FILE* trace = json ? (absl::GetFlag(FLAGS_progress) ? stderr : nullptr) : stdout;
  if (!json) {
    std::printf("%s%s", rmarl::tools::GameSummary(*game).c_str(), ViLine(vi).c_str());
    if (!complete) std::printf("no reference solution: distances are not measured\n");
    std::printf("robust Nash-Q: %lld steps, seed %llu, %s step sizes, epsilon %g%s\n",
                static_cast<long long>(o.steps), static_cast<unsigned long long>(o.seed),
                absl::GetFlag(FLAGS_schedule).c_str(), o.epsilon,
                o.update_all_choices ? ", every nature choice updated" : "");
  }
  if (trace != nullptr) std::fprintf(trace, "%s", rmarl::tools::TraceHeader().c_str());
  absl::StatusOr<tab::NashQResult> learned =
      tab::RobustNashQ(*game, o, complete ? &vi : nullptr, [&](const tab::NashQReport& r) {
        if (trace == nullptr) return;
        std::fprintf(trace, "%s", rmarl::tools::TraceLine(r).c_str());
        std::fflush(trace);
      });
  if (!learned.ok()) {
    std::fprintf(stderr, "%s: %s\n", cmd, std::string(learned.status().message()).c_str());
    return 2;
  }
  const tab::EquilibriumCheck check = tab::CheckRobustEquilibrium(*game, learned->Policy());
  if (json) {
    std::printf("%s\n", rmarl::tools::LearnJson(*game, *learned, check, vi).c_str());
  } else {
    std::printf("learned (stage equilibria of the final Q):\n%s",
                rmarl::tools::SolutionTable(*game, learned->value, learned->stage, check).c_str());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  absl::SetProgramUsageMessage(
      "rmarlctl status --learner=HOST:PORT [--replay=HOST:PORT] [--watch] [--json]\n"
      "rmarlctl eval --agents=RUN_DIR [--adversaries=RUN_DIR] [--lambda=L] [--episodes=N]\n"
      "rmarlctl robust-game solve FILE [--json]\n"
      "rmarlctl robust-game learn FILE [--steps=N] [--schedule=visit] [--seed=S] [--json]");
  std::vector<char*> rest = absl::ParseCommandLine(argc, argv);
  if (rest.size() == 2 && std::string(rest[1]) == "eval") return Eval();
  if (rest.size() >= 2 && std::string(rest[1]) == "robust-game") {
    if (rest.size() != 4 || (std::string(rest[2]) != "solve" && std::string(rest[2]) != "learn")) {
      std::fprintf(stderr,
                   "usage: rmarlctl robust-game solve FILE [--tolerance=1e-10] [--json]\n"
                   "       rmarlctl robust-game learn FILE [--steps=100000] "
                   "[--schedule=visit|constant|harmonic] [--alpha=1] [--omega=0.7] [--tau=1000] "
                   "[--epsilon=0.2] [--update_all_choices] [--report_every=N] [--seed=1] "
                   "[--json]\n");
      return 2;
    }
    return RobustGame(rest[2], rest[3]);
  }
  if (rest.size() != 2 || std::string(rest[1]) != "status") {
    std::fprintf(stderr,
                 "usage: rmarlctl status --learner=HOST:PORT [--replay=HOST:PORT] [--watch] "
                 "[--json]\n       rmarlctl eval --agents=RUN_DIR [--adversaries=RUN_DIR] "
                 "[--lambda=L] [--episodes=1000] [--seed=1] [--sample] [--json]\n"
                 "       rmarlctl robust-game solve|learn FILE [...]\n");
    return 2;
  }
  if (!(absl::GetFlag(FLAGS_interval_s) > 0) || !(absl::GetFlag(FLAGS_timeout_s) > 0)) {
    std::fprintf(stderr, "rmarlctl: --interval_s and --timeout_s must be > 0\n");
    return 2;
  }
  return Status();
}
