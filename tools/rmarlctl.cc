// rmarlctl: the operator's command line.
//   rmarlctl status --learner=HOST:PORT [--replay=HOST:PORT] [--watch] [--interval_s=2] [--json]
//   rmarlctl health --learner=HOST:PORT [--timeout_s=5]   (exit 0 healthy, 1 not: the probe)
//   rmarlctl eval --agents=RUN_DIR [--adversaries=RUN_DIR] [--lambda=L] [--episodes=1000]
//                 [--seed=1] [--sample] [--envs=100] [--json] [--progress]
//   rmarlctl policy --run_dir=DIR [--from_checkpoint] [--env_steps=N] [--json]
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
#include "base/cli_help.h"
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

ABSL_FLAG(bool, json, false, "Print JSON (one object per refresh) instead of a table");
ABSL_FLAG(uint64_t, seed, 1, "eval and robust-game learn: seed (same seed, same episodes)");
ABSL_FLAG(bool, progress, true, "eval and robust-game: progress on stderr");

namespace {

// `rmarlctl --help` lists the subcommands; `rmarlctl SUB --help` that subcommand's usage and
// flags. Both exit 0.
void HelpForSubcommand(int argc, char** argv) {
  if (!rmarl::HelpRequested(argc, argv)) return;
  std::string sub;
  for (int i = 1; i < argc && sub.empty(); ++i) {
    if (argv[i][0] != '-') sub = argv[i];
  }
  const std::vector<std::string> security = {"tls_cert", "tls_key", "tls_ca", "token_file"};
  auto with = [](std::vector<std::string> a, const std::vector<std::string>& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
  };
  if (sub == "status") {
    rmarl::ExitWithHelpIfRequested(
        argc, argv,
        "rmarlctl status: the learner's training status (and the replay server's Info) as a "
        "table or JSON.\nusage: rmarlctl status [--run_dir=DIR | --learner=HOST:PORT] "
        "[--replay=HOST:PORT] [--watch] [--interval_s=2] [--json]\n"
        "Without --run_dir and --learner: the newest launch-local run under ./runs.\n",
        with({"run_dir", "learner", "replay", "watch", "interval_s", "timeout_s", "json"},
             security));
  }
  if (sub == "health") {
    rmarl::ExitWithHelpIfRequested(
        argc, argv,
        "rmarlctl health: exit 0 when the learner reports healthy, 1 when not (a probe).\n"
        "usage: rmarlctl health [--run_dir=DIR | --learner=HOST:PORT] [--timeout_s=5]\n",
        with({"run_dir", "learner", "timeout_s"}, security));
  }
  if (sub == "eval") {
    rmarl::ExitWithHelpIfRequested(
        argc, argv,
        "rmarlctl eval: cross-play of trained teams (the paper's tables).\n"
        "usage: rmarlctl eval --agents=RUN_DIR [--adversaries=RUN_DIR] [--lambda=L] "
        "[--episodes=1000] [--seed=1] [--sample] [--envs=100] [--json]\n",
        rmarl::FlagsDefinedIn({"tools/ctl_eval.cc"}));
  }
  if (sub == "policy") {
    std::vector<std::string> flags = rmarl::FlagsDefinedIn({"tools/ctl_policy.cc"});
    flags.push_back("run_dir");
    flags.push_back("json");
    rmarl::ExitWithHelpIfRequested(
        argc, argv,
        "rmarlctl policy: a run's policy export (policy.rmpol: the actors' weights, what eval "
        "reads).\nusage: rmarlctl policy --run_dir=DIR [--json]\n"
        "       rmarlctl policy --run_dir=DIR --from_checkpoint [--env_steps=N]   write it "
        "from DIR/algorithm.ckpt\n",
        flags);
  }
  if (sub == "robust-game") {
    std::vector<std::string> flags = rmarl::FlagsDefinedIn({"tools/ctl_robust_game.cc"});
    flags.push_back("seed");
    flags.push_back("json");
    flags.push_back("progress");
    rmarl::ExitWithHelpIfRequested(
        argc, argv,
        "rmarlctl robust-game: finite robust Markov games.\n"
        "usage: rmarlctl robust-game solve FILE [--tolerance=1e-10] [--json]\n"
        "       rmarlctl robust-game learn FILE [--steps=100000] "
        "[--schedule=visit|constant|harmonic] [--seed=1] [--json]\n",
        flags);
  }
  rmarl::ExitWithHelpIfRequested(
      argc, argv,
      "rmarlctl: the operator's command line.\n"
      "usage: rmarlctl status  [--learner=HOST:PORT] [--watch] [--json]   training status\n"
      "       rmarlctl health  [--learner=HOST:PORT]                      health probe\n"
      "       rmarlctl eval    --agents=RUN_DIR [--adversaries=RUN_DIR]   cross-play\n"
      "       rmarlctl policy  --run_dir=DIR [--from_checkpoint]          a run's policy export\n"
      "       rmarlctl robust-game solve|learn FILE                      finite robust games\n"
      "'rmarlctl SUBCOMMAND --help' lists that subcommand's flags.\n",
      {});
}

}  // namespace

int main(int argc, char** argv) {
  absl::SetProgramUsageMessage(
      "rmarlctl status --learner=HOST:PORT [--replay=HOST:PORT] [--watch] [--json]\n"
      "rmarlctl health --learner=HOST:PORT [--timeout_s=5]\n"
      "rmarlctl eval --agents=RUN_DIR [--adversaries=RUN_DIR] [--lambda=L] [--episodes=N]\n"
      "rmarlctl policy --run_dir=DIR [--from_checkpoint] [--json]\n"
      "rmarlctl robust-game solve FILE [--json]\n"
      "rmarlctl robust-game learn FILE [--steps=N] [--schedule=visit] [--seed=S] [--json]");
  HelpForSubcommand(argc, argv);
  std::vector<char*> rest = absl::ParseCommandLine(argc, argv);
  if (rest.size() == 2 && std::string(rest[1]) == "eval") return rmarl::tools::EvalCommand();
  if (rest.size() == 2 && std::string(rest[1]) == "health") return rmarl::tools::HealthCommand();
  if (rest.size() == 2 && std::string(rest[1]) == "policy") {
    return rmarl::tools::PolicyCommand(absl::GetFlag(FLAGS_run_dir));
  }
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
    return rmarl::tools::RobustGameCommand(rest[2], rest[3]);
  }
  if (rest.size() != 2 || std::string(rest[1]) != "status") {
    std::fprintf(stderr,
                 "usage: rmarlctl status --learner=HOST:PORT [--replay=HOST:PORT] [--watch] "
                 "[--json]\n       rmarlctl health --learner=HOST:PORT\n"
                 "       rmarlctl eval --agents=RUN_DIR [--adversaries=RUN_DIR] "
                 "[--lambda=L] [--episodes=1000] [--seed=1] [--sample] [--json]\n"
                 "       rmarlctl policy --run_dir=DIR [--from_checkpoint] [--json]\n"
                 "       rmarlctl robust-game solve|learn FILE [...]\n");
    return 2;
  }
  return rmarl::tools::StatusCommand();
}
