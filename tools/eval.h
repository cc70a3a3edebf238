// Cross-play evaluation (rmarlctl eval): the agents team of one training run against the
// adversaries team of another (or the same), N episodes at a given lambda with deterministic
// seeds, each scenario's episode metrics and the teams' returns with mean and 95% confidence
// interval. A run is a directory with config.textproto and algorithm.ckpt (what rmarl-train
// and rmarl-learner write). Only the actor (policy) networks are read.
#ifndef RMARL_TOOLS_EVAL_H_
#define RMARL_TOOLS_EVAL_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace rmarl::tools {

struct EvalOptions {
  std::string agents_run;       // Directory: the agents team comes from here.
  std::string adversaries_run;  // Directory: the adversaries team (empty: agents_run).
  double lambda = -1;           // Reward uncertainty; < 0: the agents run's.
  int64_t episodes = 1000;
  uint64_t seed = 1;
  bool sample = false;    // Gumbel-softmax samples instead of the deterministic softmax action.
  int envs = 100;         // Games stepped together.
  bool progress = false;  // A progress bar on stderr.
};

struct MetricStat {
  std::string name;
  double mean = 0, ci95 = 0, stddev = 0;
};

struct EvalResult {
  std::string scenario;
  int64_t episodes = 0;
  double lambda = 0;
  std::vector<MetricStat> metrics;  // The scenario's metrics, then team returns.
};

// Errors name the problem: NotFound for a missing run or checkpoint, InvalidArgument for runs
// of different scenarios, a checkpoint whose team size or tensors do not match its config,
// episodes < 1.
absl::StatusOr<EvalResult> Evaluate(const EvalOptions& options);

std::string EvalToJson(const EvalResult& result, const EvalOptions& options);
std::string EvalToTable(const EvalResult& result, const EvalOptions& options);

}  // namespace rmarl::tools

#endif  // RMARL_TOOLS_EVAL_H_
