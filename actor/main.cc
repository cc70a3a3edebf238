// rmarl-actor: a rollout worker.
//   rmarl-actor [--config=FILE] [--set=field.path=value,...] [--replay=HOST:PORT]
//               [--learner=HOST:PORT] [--actor_id=N] [--envs=K] [--seed=S]
//               [--max_env_steps=N] [--log_level=info] [--http_listen=HOST:PORT]
//               [--http_port_file=FILE]
// Addresses default to the config's. --actor_id 0 derives a stable id from the host name (one
// per container or pod replica), or, with --token_file, from the token's name (the only id
// the servers then accept from it). SIGTERM / SIGINT: flush unacked chunks (bounded), exit 0.
// Exit codes: 0 done, 1 runtime error, 2 bad flags or config (the message names the field).
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <functional>
#include <string>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "base/cli_help.h"
#include "absl/flags/usage.h"
#include "actor/actor.h"
#include "config/config.h"
#include "rpc/security_flags.h"
#include "base/logging.h"
#include "base/malloc_tuning.h"
#include "base/stable_hash.h"
#include "base/stop_signal.h"

ABSL_FLAG(std::string, config, "", "Experiment config (text proto); empty: built-in defaults");
ABSL_FLAG(std::vector<std::string>, set, {}, "Config overrides, field.path=value, comma-separated");
ABSL_FLAG(std::string, replay, "", "Replay server address (default: config addresses.replay)");
ABSL_FLAG(std::string, learner, "", "Learner address (default: config addresses.learner)");
ABSL_FLAG(uint64_t, actor_id, 0, "Actor id; 0: derived from the host name");
ABSL_FLAG(int32_t, envs, 0, "Games stepped together (default: config actors.envs_per_actor)");
ABSL_FLAG(uint64_t, seed, 0, "Env and exploration seed (0: derived from config seed and id)");
ABSL_FLAG(int64_t, max_env_steps, 0, "Stop after this many env steps (0: until SIGTERM)");
ABSL_FLAG(std::string, log_level, "info", "trace, debug, info, warn, error, off");
ABSL_FLAG(std::string, http_listen, "",
          "Serve Prometheus /metrics on HOST:PORT (empty: off; plaintext only on loopback)");
ABSL_FLAG(std::string, http_port_file, "", "Write the HTTP port actually bound to this file");

int main(int argc, char** argv) {
  rmarl::TuneMallocForTensors();
  absl::SetProgramUsageMessage("rmarl rollout worker");
  rmarl::ExitWithHelpIfRequested(
      argc, argv,
      "rmarl-actor: a rollout worker.\n"
      "usage: rmarl-actor [--config=FILE] [--set=field.path=value,...] [--replay=HOST:PORT]\n"
      "       [--learner=HOST:PORT] [--actor_id=N] [--envs=K] [--seed=S]\n"
      "       [--max_env_steps=N] [--log_level=info]\n"
      "       [--http_listen=HOST:PORT] [--http_port_file=FILE]\n",
      rmarl::FlagsDefinedIn({"actor/main.cc", "rpc/security_flags.cc"}));
  absl::ParseCommandLine(argc, argv);
  auto log = rmarl::GetLogger("actor");
  absl::StatusOr<rmarl::v1::ExperimentConfig> config = rmarl::InitLoggingAndLoadConfig(
      absl::GetFlag(FLAGS_log_level), absl::GetFlag(FLAGS_config), absl::GetFlag(FLAGS_set));
  if (!config.ok()) {
    log->error("{}", config.status().ToString());
    return 2;
  }
  if (absl::GetFlag(FLAGS_envs) < 0 || absl::GetFlag(FLAGS_max_env_steps) < 0) {
    log->error("--envs and --max_env_steps must be >= 0");
    return 2;
  }
  rmarl::actor::ActorOptions o;
  o.config = *config;
  rmarl::ApplySecurityFlags(o.config.mutable_security());
  absl::StatusOr<rmarl::ClientSecurity> security = rmarl::ClientSecurityFrom(o.config.security());
  if (!security.ok()) {
    log->error("{}", security.status().ToString());
    return 2;
  }
  o.security = *security;
  o.replay_address = absl::GetFlag(FLAGS_replay).empty() ? config->addresses().replay()
                                                         : absl::GetFlag(FLAGS_replay);
  o.learner_address = absl::GetFlag(FLAGS_learner).empty() ? config->addresses().learner()
                                                           : absl::GetFlag(FLAGS_learner);
  o.actor_id = absl::GetFlag(FLAGS_actor_id);
  if (o.security.token && !o.security.token->shared()) {
    // A token names its holder, and the servers accept this actor's writes only under the
    // id of that name.
    const uint64_t own = rmarl::ActorIdForName(o.security.token->name);
    if (o.actor_id != 0 && o.actor_id != own) {
      log->error("--actor_id: {} is not the id of this actor's token '{}' ({}); leave it 0",
                 o.actor_id, o.security.token->name, own);
      return 2;
    }
    o.actor_id = own;
  } else if (o.actor_id == 0) {
    char host[256] = {0};
    gethostname(host, sizeof(host) - 1);
    o.actor_id = rmarl::StableActorId(host);
  }
  o.num_envs = absl::GetFlag(FLAGS_envs);
  o.seed = absl::GetFlag(FLAGS_seed);
  o.max_env_steps = absl::GetFlag(FLAGS_max_env_steps);
  o.http_listen = absl::GetFlag(FLAGS_http_listen);
  o.http_port_file = absl::GetFlag(FLAGS_http_port_file);
  o.stop = rmarl::StopOnSignals();
  absl::StatusOr<rmarl::actor::ActorResult> r = rmarl::actor::RunActor(o);
  if (!r.ok()) {
    log->error("actor {}: {}", o.actor_id, r.status().ToString());
    return absl::IsFailedPrecondition(r.status()) || absl::IsInvalidArgument(r.status()) ? 2 : 1;
  }
  log->info(
      "actor {}: {} env steps, {} episodes, {} chunks ({} transitions) acked ({} resent, "
      "{} reconnects), {} weight swaps, version {}{}",
      o.actor_id, r->env_steps, r->episodes, r->writer.chunks_acked, r->writer.transitions_acked,
      r->writer.resent, r->writer.reconnects, r->weight_swaps, r->policy_version,
      r->flushed ? "" : "; some chunks were not acked before exit");
  return 0;
}
