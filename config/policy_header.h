// What a run's policy export (codec/policy_export.h) says about its game and networks, made
// from the run's config: the scenario, action space, hidden width and each agent's dims and
// action parts. The writers (rmarl-train, rmarl-learner, rmarlctl export-policy) fill in the
// tensors and counters; the readers check a file's header against the run's config with
// CheckPolicyHeader.
#ifndef RMARL_CONFIG_POLICY_HEADER_H_
#define RMARL_CONFIG_POLICY_HEADER_H_

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "envs/scenario.h"
#include "rmarl/v1/config.pb.h"
#include "rmarl/v1/policy.pb.h"

namespace rmarl {

// The header of an export of `info`'s actors trained under `config` (no tensors).
v1::PolicyExport PolicyHeaderFor(const v1::ExperimentConfig& config,
                                 const envs::ScenarioInfo& info);

// InvalidArgument "<path>: ..." when `file`'s header is not the one `config` and `info` mean
// (another game, action space, width, agent count, an agent's dims or side).
absl::Status CheckPolicyHeader(const v1::PolicyExport& file, const v1::ExperimentConfig& config,
                               const envs::ScenarioInfo& info, const std::string& path);

}  // namespace rmarl

#endif  // RMARL_CONFIG_POLICY_HEADER_H_
