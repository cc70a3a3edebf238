// rmarl-train: single-process training (VectorEnv + replay Table + algorithm, no network).
//   rmarl-train [--config=FILE] [--set=field.path=value,...] [--run_dir=runs/train]
//               [--episodes=60000] [--envs=1] [--log_every=1000] [--threads=1]
//               [--diagnose_every=0] [--diagnose_games=64]
// SIGINT/SIGTERM stop after the current step and save the algorithm checkpoint.
#include <ATen/Parallel.h>

#include <atomic>
#include <csignal>

#include <thread>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "base/cli_help.h"
#include "absl/flags/usage.h"
#include "config/config.h"
#include "base/logging.h"
#include "base/malloc_tuning.h"
#include "base/stop_signal.h"
#include "learner/trainer.h"

ABSL_FLAG(std::string, config, "", "Experiment config (text proto); empty: built-in defaults");
ABSL_FLAG(std::vector<std::string>, set, {}, "Config overrides, field.path=value, comma-separated");
ABSL_FLAG(std::string, run_dir, "runs/train", "Where metrics and checkpoints go");
ABSL_FLAG(int64_t, episodes, 0, "Episodes to run (0: learner.max_env_steps / env.episode_limit)");
ABSL_FLAG(int32_t, envs, 1, "Games stepped together (1: the reference schedule)");
ABSL_FLAG(int64_t, log_every, 1000, "Episodes per progress line and metrics row");
ABSL_FLAG(int64_t, checkpoint_every, 10000, "Episodes between algorithm checkpoints");
ABSL_FLAG(int32_t, threads, 1, "LibTorch intra-op threads (1 is fastest at these sizes)");
ABSL_FLAG(int64_t, diagnose_every, 0,
          "Episodes between critic probes written to RUN_DIR/diagnostics.csv (0: none; "
          "learner/training_probe.h)");
ABSL_FLAG(int32_t, diagnose_games, 64, "Fresh games each critic probe plays");

int main(int argc, char** argv) {
  rmarl::TuneMallocForTensors();
  absl::SetProgramUsageMessage("rmarl single-process trainer");
  rmarl::ExitWithHelpIfRequested(
      argc, argv,
      "rmarl-train: single-process training (VectorEnv + replay Table + algorithm, no network).\n"
      "usage: rmarl-train [--config=FILE] [--set=field.path=value,...] [--run_dir=runs/train]\n"
      "       [--episodes=60000] [--envs=1] [--log_every=1000] [--threads=1]\n"
      "       [--diagnose_every=0] [--diagnose_games=64]\n",
      rmarl::FlagsDefinedIn({"learner/train_main.cc"}));
  absl::ParseCommandLine(argc, argv);
  (void)rmarl::InitLogging("info");
  const std::string path = absl::GetFlag(FLAGS_config);
  absl::StatusOr<rmarl::v1::ExperimentConfig> config =
      rmarl::LoadExperimentConfigOrDefaults(path, absl::GetFlag(FLAGS_set));
  if (!config.ok()) {
    rmarl::GetLogger("learner")->error("{}", config.status().ToString());
    return 1;
  }
  if (absl::GetFlag(FLAGS_threads) < 1) {
    rmarl::GetLogger("learner")->error("--threads: must be >= 1");
    return 1;
  }
  at::set_num_threads(absl::GetFlag(FLAGS_threads));
  rmarl::GetLogger("learner")->info("{}", rmarl::ApplyMachineDefaults(
      static_cast<int>(std::thread::hardware_concurrency()), &*config));
  rmarl::learner::TrainerOptions options;
  options.config = *config;
  options.num_envs = absl::GetFlag(FLAGS_envs);
  const int64_t episodes = absl::GetFlag(FLAGS_episodes);
  // --episodes is folded into the config the run directory keeps, so that its
  // config.textproto says what really ran.
  if (episodes > 0) {
    config->mutable_learner()->set_max_env_steps(episodes * config->env().episode_limit());
  }
  options.config = *config;
  options.max_episodes = config->learner().max_env_steps() / config->env().episode_limit();
  options.log_every_episodes = absl::GetFlag(FLAGS_log_every);
  options.checkpoint_every_episodes = absl::GetFlag(FLAGS_checkpoint_every);
  options.run_dir = absl::GetFlag(FLAGS_run_dir);
  options.diagnose_every_episodes = absl::GetFlag(FLAGS_diagnose_every);
  options.diagnose_games = absl::GetFlag(FLAGS_diagnose_games);
  options.stop = rmarl::StopOnSignals();
  auto trainer = rmarl::learner::Trainer::Create(options);
  if (!trainer.ok()) {
    rmarl::GetLogger("learner")->error("{}", trainer.status().ToString());
    return 1;
  }
  auto result = (*trainer)->Run();
  if (!result.ok()) {
    rmarl::GetLogger("learner")->error("{}", result.status().ToString());
    return 1;
  }
  if (result->episodes < options.max_episodes) {
    // Stopped by a signal: the checkpoint is saved, but the run is not the one asked for.
    rmarl::GetLogger("learner")->warn(
        "stopped at episode {} of {} ({} updates); the run in {} is incomplete (exit 3)",
        result->episodes, options.max_episodes, result->updates, options.run_dir);
    return 3;
  }
  rmarl::GetLogger("learner")->info(
      "done: {} episodes, {} env steps, {} updates in {:.1f} s; run in {}", result->episodes,
      result->env_steps, result->updates, result->seconds, options.run_dir);
  return 0;
}
