// Writes a run's policy export (policy.rmpol, codec/policy_export.h): the algorithm's actors
// and nothing else, what evaluation and the committed record read. rmarl-train writes it with
// every algorithm checkpoint and at the end; rmarl-learner with every checkpoint.
#ifndef RMARL_LEARNER_POLICY_WRITER_H_
#define RMARL_LEARNER_POLICY_WRITER_H_

#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "envs/scenario.h"
#include "learner/algorithm.h"
#include "rmarl/v1/config.pb.h"

namespace rmarl::learner {

// Replaces run_dir/policy.rmpol atomically with `algo`'s actors. InvalidArgument (nothing
// written) when a weight is not finite.
absl::Status WritePolicyExport(const Algorithm& algo, const v1::ExperimentConfig& config,
                               const envs::ScenarioInfo& info, uint64_t env_steps,
                               const std::string& source, const std::string& run_dir);

}  // namespace rmarl::learner

#endif  // RMARL_LEARNER_POLICY_WRITER_H_
