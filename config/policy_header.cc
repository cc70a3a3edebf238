#include "config/policy_header.h"

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "codec/policy_export.h"

namespace rmarl {

v1::PolicyExport PolicyHeaderFor(const v1::ExperimentConfig& config,
                                 const envs::ScenarioInfo& info) {
  v1::PolicyExport e;
  e.set_format_version(static_cast<int32_t>(kPolicyExportVersion));
  e.set_scenario(info.name);
  e.set_action_space(config.env().action_space());
  e.set_hidden_units(config.algorithm().hidden_units());
  for (const envs::AgentInfo& a : info.agents) {
    v1::PolicyAgent* p = e.add_agents();
    p->set_name(a.name);
    p->set_adversary(a.adversary);
    p->set_obs_dim(a.obs_dim);
    p->set_action_dim(a.action_dim);
    for (int64_t d : a.part_dims()) p->add_action_parts(static_cast<int32_t>(d));
  }
  return e;
}

absl::Status CheckPolicyHeader(const v1::PolicyExport& file, const v1::ExperimentConfig& config,
                               const envs::ScenarioInfo& info, const std::string& path) {
  const v1::PolicyExport want = PolicyHeaderFor(config, info);
  auto bad = [&](auto&&... parts) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": ", parts...,
                                                   " (the export is not of this run's config)"));
  };
  if (file.scenario() != want.scenario()) {
    return bad("scenario is ", file.scenario(), ", the config's game is ", want.scenario());
  }
  if (file.action_space() != want.action_space()) {
    return bad("action_space is ", v1::ActionSpace_Name(file.action_space()), ", the config's is ",
               v1::ActionSpace_Name(want.action_space()));
  }
  if (file.hidden_units() != want.hidden_units()) {
    return bad("hidden_units is ", file.hidden_units(), ", the config's algorithm.hidden_units is ",
               want.hidden_units());
  }
  if (file.agents_size() != want.agents_size()) {
    return bad(file.agents_size(), " agents, ", want.scenario(), " has ", want.agents_size());
  }
  for (int i = 0; i < want.agents_size(); ++i) {
    const v1::PolicyAgent &f = file.agents(i), &w = want.agents(i);
    if (f.obs_dim() != w.obs_dim() || f.action_dim() != w.action_dim() ||
        f.adversary() != w.adversary() ||
        absl::StrJoin(f.action_parts(), ",") != absl::StrJoin(w.action_parts(), ",")) {
      return bad("agent ", i, " (", f.name(), ") has obs_dim ", f.obs_dim(), ", action parts [",
                 absl::StrJoin(f.action_parts(), ", "), "]", f.adversary() ? ", adversary" : "",
                 "; the game's ", w.name(), " has obs_dim ", w.obs_dim(), ", action parts [",
                 absl::StrJoin(w.action_parts(), ", "), "]", w.adversary() ? ", adversary" : "");
    }
  }
  return absl::OkStatus();
}

}  // namespace rmarl
