// A training run's actor (policy) networks, read as rmarlctl eval reads them: a directory
// with config.textproto and policy.rmpol (the policy export, codec/policy_export.h: what a
// run's committed record keeps), or, for a run directory written before the export existed,
// algorithm.ckpt. Used by the evaluation, rmarlctl export-policy and the Python module
// (rmarl.Policy). Includes LibTorch: keep it out of widely included headers.
#ifndef RMARL_TOOLS_RUN_ACTORS_H_
#define RMARL_TOOLS_RUN_ACTORS_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "envs/scenario.h"
#include "models/networks.h"
#include "rmarl/v1/config.pb.h"
#include "rmarl/v1/policy.pb.h"

namespace rmarl::tools {

struct RunActors {
  v1::ExperimentConfig config;     // The run's complete config.
  std::vector<models::Mlp> actors;  // One per agent of the scenario, in agent order.
  std::string source;               // The file the actors came from.
  uint64_t updates = 0;             // The learner's update rounds when they were saved.
};

// policy.rmpol when the directory has one, else algorithm.ckpt. NotFound when `dir` is not a
// run or has neither file; DataLoss for a corrupt export; InvalidArgument when its scenario
// differs from `expect` (if given), or the file's agents or tensors do not match its config.
absl::StatusOr<RunActors> LoadRunActors(const std::string& dir,
                                        const envs::ScenarioInfo* expect = nullptr);

// The actors from algorithm.ckpt alone (what rmarlctl export-policy converts).
absl::StatusOr<RunActors> LoadRunActorsFromCheckpoint(const std::string& dir,
                                                      const envs::ScenarioInfo* expect = nullptr);

// The policy export of `run`'s actors (env_steps and source left for the caller).
v1::PolicyExport PolicyExportOf(const RunActors& run, const envs::ScenarioInfo& info);

}  // namespace rmarl::tools

#endif  // RMARL_TOOLS_RUN_ACTORS_H_
