// ProgressMeter: the learner's update and env-step rates over a sliding window (10 s by
// default), from samples the training loop takes about once a second; and the progress line
// the learner logs. Thread-safe (the status RPC reads rates while the loop samples).
#ifndef RMARL_LEARNER_PROGRESS_METER_H_
#define RMARL_LEARNER_PROGRESS_METER_H_

#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "obs/metrics_log.h"
#include "rmarl/v1/learner.pb.h"

namespace rmarl::learner {

struct Rates {
  double updates_per_s = 0;
  double env_steps_per_s = 0;
};

class ProgressMeter {
 public:
  explicit ProgressMeter(absl::Duration window = absl::Seconds(10),
                         absl::Duration spacing = absl::Seconds(1));

  // Records the counters at `now`; ignored within `spacing` of the previous sample.
  void Sample(absl::Time now, uint64_t updates, uint64_t env_steps) ABSL_LOCKS_EXCLUDED(mu_);
  // Rates between the oldest sample inside the window (or the newest one before it) and the
  // newest sample; nullopt until two samples exist.
  std::optional<Rates> rates() const ABSL_LOCKS_EXCLUDED(mu_);

 private:
  struct Point {
    absl::Time t;
    uint64_t updates, env_steps;
  };
  const absl::Duration window_, spacing_;
  mutable absl::Mutex mu_;
  std::deque<Point> points_ ABSL_GUARDED_BY(mu_);
};

// "<u> updates | <s>/<max> env steps | <r> upd/s | <r> steps/s | version <v> | actors <l> live
// of <n> | <team> true <x> noisy <y>...": `rates` since the previous line, actors and teams
// from the status board's view in `board`.
std::string ProgressLine(uint64_t updates, uint64_t env_steps, uint64_t max_env_steps,
                         uint64_t version, const Rates& rates, const v1::TrainingStatus& board);

// The columns of a run's metrics.csv (and its TensorBoard scalars), the same for rmarl-train
// and rmarl-learner: counters, wall seconds, rates, each team's true and noisy return, then
// the scenario's episode metrics (mean over the logging window), then each agent's update
// statistics (LossColumnNames: means over the recent updates).
std::vector<obs::MetricColumn> TrainingMetricColumns(const std::vector<std::string>& metric_names,
                                                     int num_agents);

// One row of those columns from the learner's status (`board` filled by the StatusBoard):
// episodes the actors reported, the learner's env steps and updates, the team "agents"'
// metrics, the board's losses. NaN where a team has no episode in the window (or the scenario
// has no such team) and where an agent has no update yet.
std::vector<double> TrainingMetricRow(const v1::TrainingStatus& board, double wall_s,
                                      const Rates& rates,
                                      const std::vector<std::string>& metric_names,
                                      int num_agents);

}  // namespace rmarl::learner

#endif  // RMARL_LEARNER_PROGRESS_METER_H_
