// A training run's actor (policy) networks, read as rmarlctl eval reads them: a directory
// with config.textproto and algorithm.ckpt (what rmarl-train and rmarl-learner write). Used
// by the evaluation and by the Python module (rmarl.Policy). Includes LibTorch: keep it out
// of widely included headers.
#ifndef RMARL_TOOLS_RUN_ACTORS_H_
#define RMARL_TOOLS_RUN_ACTORS_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "envs/scenario.h"
#include "models/networks.h"
#include "rmarl/v1/config.pb.h"

namespace rmarl::tools {

struct RunActors {
  v1::ExperimentConfig config;     // The run's complete config.
  std::vector<models::Mlp> actors;  // One per agent of the scenario, in agent order.
};

// NotFound when `dir` is not a run; InvalidArgument when its scenario differs from `expect`
// (if given), or the checkpoint's agent count or a tensor's shape does not match its config.
absl::StatusOr<RunActors> LoadRunActors(const std::string& dir,
                                        const envs::ScenarioInfo* expect = nullptr);

}  // namespace rmarl::tools

#endif  // RMARL_TOOLS_RUN_ACTORS_H_
