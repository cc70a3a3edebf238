// Flags shared by several rmarlctl subcommands (defined in rmarlctl.cc), and each
// subcommand's entry point (one file each: ctl_status.cc, ctl_eval.cc, ctl_policy.cc,
// ctl_robust_game.cc).
#ifndef RMARL_TOOLS_CTL_H_
#define RMARL_TOOLS_CTL_H_

#include <cstdint>
#include <string>

#include "absl/flags/declare.h"

ABSL_DECLARE_FLAG(bool, json);
ABSL_DECLARE_FLAG(uint64_t, seed);
ABSL_DECLARE_FLAG(bool, progress);
ABSL_DECLARE_FLAG(std::string, run_dir);

namespace rmarl::tools {

// `rmarlctl status`: exit 0, 1 (the learner or replay server did not answer) or 2 (usage).
int StatusCommand();
// `rmarlctl health`: exit 0 when the learner answers and reports itself healthy, 1 when it
// does not answer or is unhealthy (stalled, diverged): the probe of k8s and compose.
int HealthCommand();
// `rmarlctl eval`: exit 0, 1 (a run directory is missing) or 2 (bad flag or run).
int EvalCommand();
// `rmarlctl policy`: a run's policy export, shown or written from its algorithm.ckpt: exit 0,
// 1 (no such file) or 2 (a bad file, a mismatch, or an export that would be overwritten).
int PolicyCommand(const std::string& run_dir);
// `rmarlctl robust-game solve|learn FILE`: exit 0, 1 (not certified) or 2 (bad file or flag).
int RobustGameCommand(const std::string& verb, const std::string& path);

}  // namespace rmarl::tools

#endif  // RMARL_TOOLS_CTL_H_
