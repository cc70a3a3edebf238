// Trainer: the single-process training loop (rmarl-train): an in-process VectorEnv, the
// replay Table and a MultiAgentDdpg, no network. It runs the reference schedule: every env
// step goes to the table, one update round per `update_every_env_steps` env steps once the
// table holds `learning_starts` transitions, each agent with its own uniformly drawn batch.
// With one env this is openai/maddpg's train.py loop; the distributed service must
// reproduce it. Progress goes to stderr and a row per `log_every_episodes` episodes to
// metrics.csv, metrics.jsonl and a TensorBoard event file in the run directory. Not thread-safe.
#ifndef RMARL_LEARNER_TRAINER_H_
#define RMARL_LEARNER_TRAINER_H_

#include <atomic>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "envs/vector_env.h"
#include "learner/multi_agent_ddpg.h"
#include "learner/training_probe.h"
#include "learner/update_stats.h"
#include "obs/metrics_log.h"
#include "replay/table.h"
#include "rmarl/v1/config.pb.h"

namespace rmarl::learner {

struct TrainerOptions {
  v1::ExperimentConfig config;
  int num_envs = 1;  // Games stepped together (1: the reference schedule).
  int64_t max_episodes = 60'000;
  int64_t log_every_episodes = 1000;
  int64_t checkpoint_every_episodes = 10'000;
  std::string run_dir;  // metrics.csv, .jsonl, algorithm.ckpt, policy.rmpol, config.textproto.
  const std::atomic<bool>* stop = nullptr;  // Set (e.g. by a signal) to end early, cleanly.
  // Every this many episodes (0: never) a TrainingProbe (training_probe.h) of diagnose_games
  // fresh games measures the critics; one row each in run_dir/diagnostics.csv.
  int64_t diagnose_every_episodes = 0;
  int diagnose_games = 64;
};

struct TrainerResult {
  int64_t episodes = 0;
  int64_t env_steps = 0;
  int64_t updates = 0;
  double seconds = 0;
  double last_agents_true_return = 0;  // Mean over the last logging window, team "agents".
};

class Trainer {
 public:
  static absl::StatusOr<std::unique_ptr<Trainer>> Create(TrainerOptions options);
  ~Trainer();

  absl::StatusOr<TrainerResult> Run();

 private:
  struct Window;  // Episode statistics since the last log line.
  explicit Trainer(TrainerOptions options);
  absl::Status Init();
  absl::Status OpenRunDir();
  void Act(int64_t env_steps);  // The exploring actions after env_steps steps of the run.
  absl::Status StoreStep();
  absl::Status UpdateRound();
  absl::Status Log(const Window& w, const TrainerResult& r, double elapsed);
  absl::Status SaveRun(const TrainerResult& r);
  absl::Status Diagnose(const TrainerResult& r);

  TrainerOptions options_;
  std::unique_ptr<envs::VectorEnv> vec_;
  std::unique_ptr<replay::Table> table_;
  std::unique_ptr<MultiAgentDdpg> algo_;
  std::vector<std::vector<float>> obs_, actions_;  // Per agent [K, dim]: what was acted on.
  std::vector<float> done_, time_limit_;
  std::vector<std::vector<std::vector<float>>> batch_buffers_;  // [round batch][column].
  uint64_t sequence_ = 0;
  int64_t update_ticks_ = 0;
  at::Generator act_generator_, act_gaussian_;  // Categorical and box exploration noise.
  models::NoiseSource act_noise_;
  std::unique_ptr<LossWindow> losses_;        // The recent updates' statistics (metrics.csv).
  std::unique_ptr<obs::MetricsLog> metrics_;  // metrics.csv, metrics.jsonl, TensorBoard events.
  std::unique_ptr<TrainingProbe> probe_;      // diagnose_every_episodes > 0 only.
  std::unique_ptr<std::ofstream> diagnostics_;  // run_dir/diagnostics.csv.
};

}  // namespace rmarl::learner

#endif  // RMARL_LEARNER_TRAINER_H_
