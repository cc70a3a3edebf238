// rmarlctl eval: cross-play of trained teams (tools/eval.h).
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "absl/flags/usage.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/time/clock.h"
#include "google/protobuf/util/json_util.h"
#include "grpcpp/client_context.h"
#include "replay/client.h"
#include "rmarl/v1/learner.grpc.pb.h"
#include "tabular/game.h"
#include "tabular/nash_q.h"
#include "tabular/robust_vi.h"
#include "tools/eval.h"
#include "tools/robust_game_report.h"
#include "tools/ctl.h"

ABSL_FLAG(std::string, agents, "", "eval: run directory of the agents team");
ABSL_FLAG(std::string, adversaries, "",
          "eval: run directory of the adversaries (default: --agents)");
ABSL_FLAG(double, lambda, -1, "eval: reward uncertainty (default: the agents run's)");
ABSL_FLAG(int64_t, episodes, 1000, "eval: episodes to play");
ABSL_FLAG(bool, sample, false, "eval: sample actions (Gumbel-softmax) instead of deterministic");
ABSL_FLAG(int32_t, envs, 100, "eval: games stepped together");


namespace rmarl::tools {

int EvalCommand() {
  rmarl::tools::EvalOptions o;
  o.agents_run = absl::GetFlag(FLAGS_agents);
  o.adversaries_run = absl::GetFlag(FLAGS_adversaries);
  o.lambda = absl::GetFlag(FLAGS_lambda);
  o.episodes = absl::GetFlag(FLAGS_episodes);
  o.seed = absl::GetFlag(FLAGS_seed);
  o.sample = absl::GetFlag(FLAGS_sample);
  o.envs = absl::GetFlag(FLAGS_envs);
  o.progress = absl::GetFlag(FLAGS_progress);
  if (o.agents_run.empty()) {
    std::fprintf(stderr, "rmarlctl eval: --agents=RUN_DIR is required\n");
    return 2;
  }
  absl::StatusOr<rmarl::tools::EvalResult> r = rmarl::tools::Evaluate(o);
  if (!r.ok()) {
    std::fprintf(stderr, "rmarlctl eval: %s\n", std::string(r.status().message()).c_str());
    return absl::IsNotFound(r.status()) ? 1 : 2;
  }
  const std::string out = absl::GetFlag(FLAGS_json) ? rmarl::tools::EvalToJson(*r, o) + "\n"
                                                    : rmarl::tools::EvalToTable(*r, o);
  std::printf("%s", out.c_str());
  return 0;
}

}  // namespace rmarl::tools
