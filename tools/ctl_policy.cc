// rmarlctl policy: a run's policy export (codec/policy_export.h).
//   rmarlctl policy --run_dir=DIR [--json]                 what DIR/policy.rmpol holds
//   rmarlctl policy --run_dir=DIR --from_checkpoint [--env_steps=N] [--json]
//       writes DIR/policy.rmpol from DIR/algorithm.ckpt's actors (a run trained before the
//       export existed), reads it back and checks that every tensor is the checkpoint's, bit
//       for bit. An existing export that holds other tensors is refused, not overwritten.
#include <cstdio>
#include <string>

#include "absl/flags/flag.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "codec/policy_export.h"
#include "config/config.h"
#include "tools/ctl.h"
#include "tools/run_actors.h"

ABSL_FLAG(bool, from_checkpoint, false,
          "policy: write RUN_DIR/policy.rmpol from RUN_DIR/algorithm.ckpt's actors");
ABSL_FLAG(uint64_t, env_steps, 0,
          "policy --from_checkpoint: the run's env steps, recorded in the export (0: unknown)");

namespace rmarl::tools {
namespace {

// The tensors of two exports, byte for byte (names, shapes and data, in order).
bool SameTensors(const v1::PolicyExport& a, const v1::PolicyExport& b) {
  if (a.tensors_size() != b.tensors_size()) return false;
  for (int k = 0; k < a.tensors_size(); ++k) {
    if (a.tensors(k).SerializeAsString() != b.tensors(k).SerializeAsString()) return false;
  }
  return true;
}

int Fail(const absl::Status& s) {
  std::fprintf(stderr, "rmarlctl policy: %s\n", std::string(s.message()).c_str());
  return absl::IsNotFound(s) ? 1 : 2;
}

std::string Describe(const v1::PolicyExport& e, const std::string& path, const std::string& digest,
                     bool json) {
  int64_t params = 0;
  for (const v1::NamedTensor& t : e.tensors()) params += static_cast<int64_t>(t.data().size()) / 4;
  if (json) {
    std::string agents;
    for (int i = 0; i < e.agents_size(); ++i) {
      const v1::PolicyAgent& a = e.agents(i);
      absl::StrAppendFormat(&agents, "%s{\"name\":\"%s\",\"adversary\":%s,\"obs_dim\":%d,"
                            "\"action_dim\":%d}", i ? "," : "", a.name(),
                            a.adversary() ? "true" : "false", a.obs_dim(), a.action_dim());
    }
    return absl::StrFormat(
        "{\"file\":\"%s\",\"format_version\":%d,\"sha256\":\"%s\",\"scenario\":\"%s\","
        "\"action_space\":\"%s\",\"hidden_units\":%d,\"updates\":%d,\"env_steps\":%d,"
        "\"source\":\"%s\",\"parameters\":%d,\"agents\":[%s]}\n",
        path, e.format_version(), digest, e.scenario(), v1::ActionSpace_Name(e.action_space()),
        e.hidden_units(), e.updates(), e.env_steps(), e.source(), params, agents);
  }
  std::string out = absl::StrFormat(
      "%s: policy export v%d, sha256 %s\n  %s, %s actions, hidden %d, %d updates, %d env "
      "steps, from %s\n",
      path, e.format_version(), digest, e.scenario(), v1::ActionSpace_Name(e.action_space()),
      e.hidden_units(), e.updates(), e.env_steps(), e.source());
  for (const v1::PolicyAgent& a : e.agents()) {
    absl::StrAppendFormat(&out, "  %-14s %-10s obs %3d -> actions %d\n", a.name(),
                          a.adversary() ? "adversary" : "agent", a.obs_dim(), a.action_dim());
  }
  absl::StrAppendFormat(&out, "  %d parameters\n", params);
  return out;
}

int Show(const std::string& path, bool json) {
  absl::StatusOr<v1::PolicyExport> e = ReadPolicyExport(path);
  if (!e.ok()) return Fail(e.status());
  absl::StatusOr<std::string> bytes = FramePolicyExport(*e);
  if (!bytes.ok()) return Fail(bytes.status());
  absl::StatusOr<std::string> digest = PolicyExportDigest(*bytes, path);
  if (!digest.ok()) return Fail(digest.status());
  std::printf("%s", Describe(*e, path, *digest, json).c_str());
  return 0;
}

}  // namespace

int PolicyCommand(const std::string& run_dir) {
  if (run_dir.empty()) {
    std::fprintf(stderr, "rmarlctl policy: --run_dir=DIR is required\n");
    return 2;
  }
  const std::string path = absl::StrCat(run_dir, "/", kPolicyExportFile);
  const bool json = absl::GetFlag(FLAGS_json);
  if (!absl::GetFlag(FLAGS_from_checkpoint)) return Show(path, json);

  absl::StatusOr<RunActors> run = LoadRunActorsFromCheckpoint(run_dir);
  if (!run.ok()) return Fail(run.status());
  absl::StatusOr<envs::ScenarioInfo> info = GameInfoFor(run->config.env());
  if (!info.ok()) return Fail(info.status());
  v1::PolicyExport e = PolicyExportOf(*run, *info);
  e.set_env_steps(absl::GetFlag(FLAGS_env_steps));
  e.set_source("rmarlctl policy --from_checkpoint (algorithm.ckpt)");
  if (absl::StatusOr<v1::PolicyExport> old = ReadPolicyExport(path); old.ok()) {
    if (!SameTensors(*old, e)) {
      return Fail(absl::FailedPreconditionError(absl::StrCat(
          path, " exists and holds other weights than ", run->source,
          "; remove it first to replace it")));
    }
  }
  if (absl::Status s = WritePolicyExport(path, e); !s.ok()) return Fail(s);
  absl::StatusOr<RunActors> back = LoadRunActors(run_dir);
  if (!back.ok()) return Fail(back.status());
  if (!SameTensors(PolicyExportOf(*back, *info), PolicyExportOf(*run, *info))) {
    return Fail(absl::DataLossError(
        absl::StrCat(path, ": read back, its actors differ from ", run->source)));
  }
  return Show(path, json);
}

}  // namespace rmarl::tools
