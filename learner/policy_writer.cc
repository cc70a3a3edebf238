#include "learner/policy_writer.h"

#include "codec/policy_export.h"
#include "config/policy_header.h"

namespace rmarl::learner {

absl::Status WritePolicyExport(const Algorithm& algo, const v1::ExperimentConfig& config,
                               const envs::ScenarioInfo& info, uint64_t env_steps,
                               const std::string& source, const std::string& run_dir) {
  v1::PolicyExport e = PolicyHeaderFor(config, info);
  algo.ExportPolicies(e.mutable_tensors());
  e.set_updates(static_cast<uint64_t>(algo.updates()));
  e.set_env_steps(env_steps);
  e.set_source(source);
  return ::rmarl::WritePolicyExport(run_dir + "/" + kPolicyExportFile, e);
}

}  // namespace rmarl::learner
