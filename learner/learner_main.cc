// rmarl-learner: the central learner.
//   rmarl-learner [--config=FILE] [--set=field.path=value,...] [--listen=127.0.0.1:50052]
//                 [--replay=HOST:PORT] [--run_dir=DIR] [--port_file=FILE] [--threads=1]
//                 [--log_every_s=10] [--log_level=info] [--http_listen=HOST:PORT]
//                 [--http_port_file=FILE] [--host_replay=HOST:PORT [--replay_port_file=FILE]
//                 [--replay_checkpoint_dir=DIR] [--replay_http_listen=HOST:PORT]
//                 [--replay_http_port_file=FILE]]
// --host_replay runs the replay server inside this process (what rmarl-replay would serve, on
// that address, with the same checkpoints) and draws rounds from its table directly: no Sample
// RPC, no serialization, no loopback copies. On a single machine that is the cheapest cluster;
// actors insert into it as into rmarl-replay. When the learner ends, the hosted replay server
// writes its final checkpoint (after the learner's own, on a finished or stopped run).
// Resumes from DIR (default <checkpoint.dir>/learner) when it holds a checkpoint. SIGTERM /
// SIGINT: final checkpoint, exit 0. Exit codes: 0 finished or stopped, 1 runtime error, 2 bad
// flags or config or a replay server of another scenario (the message names the field).
#include <ATen/Parallel.h>

#include <atomic>
#include <csignal>
#include <fstream>
#include <memory>
#include <string>
#include <utility>
#include <thread>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "base/cli_help.h"
#include "absl/flags/usage.h"
#include "config/config.h"
#include "rpc/security_flags.h"
#include "absl/strings/str_cat.h"
#include "base/file_util.h"
#include "base/logging.h"
#include "base/malloc_tuning.h"
#include "base/stop_signal.h"
#include "learner/learner_server.h"
#include "replay/server.h"

ABSL_FLAG(std::string, config, "", "Experiment config (text proto); empty: built-in defaults");
ABSL_FLAG(std::vector<std::string>, set, {}, "Config overrides, field.path=value, comma-separated");
ABSL_FLAG(std::string, listen, "127.0.0.1:50052", "Address to serve on (port 0: any free port)");
ABSL_FLAG(std::string, replay, "", "Replay server (default: config addresses.replay)");
ABSL_FLAG(std::string, run_dir, "", "Checkpoints and config (default: <checkpoint.dir>/learner)");
ABSL_FLAG(std::string, port_file, "", "Write the port actually bound to this file");
ABSL_FLAG(std::string, http_listen, "",
          "Serve /metrics, the dashboard (/) and /api/status here, e.g. 127.0.0.1:50062 "
          "(empty: not served; off loopback it needs TLS, security.tls_cert)");
ABSL_FLAG(std::string, http_port_file, "", "Write the HTTP port actually bound to this file");
ABSL_FLAG(double, log_every_s, 10, "Seconds between progress lines");
ABSL_FLAG(int32_t, threads, 1, "LibTorch intra-op threads (1 is fastest on 2 cores)");
ABSL_FLAG(std::string, log_level, "info", "trace, debug, info, warn, error, off");
ABSL_FLAG(std::string, host_replay, "",
          "Host the replay server in this process on HOST:PORT (port 0: any free port) and draw "
          "rounds from its table without RPCs; empty: use the replay server at --replay");
ABSL_FLAG(std::string, replay_port_file, "", "With --host_replay: write its port to this file");
ABSL_FLAG(std::string, replay_checkpoint_dir, "",
          "With --host_replay: its checkpoint directory (default: <checkpoint.dir>/replay)");
ABSL_FLAG(std::string, replay_http_listen, "",
          "With --host_replay: serve its Prometheus /metrics here (empty: not served)");
ABSL_FLAG(std::string, replay_http_port_file, "",
          "With --host_replay: write its HTTP port to this file");

namespace {

// HOST:PORT to reach a server listening on `listen` (a wildcard host: loopback) at `port`.
std::string LocalAddress(const std::string& listen, int port) {
  std::string host = listen.substr(0, listen.rfind(':'));
  if (host.empty() || host == "0.0.0.0" || host == "[::]") host = "127.0.0.1";
  return absl::StrCat(host, ":", port);
}

int WritePortFile(const std::string& flag, const std::string& path, int port) {
  if (path.empty()) return 0;
  if (absl::Status s = rmarl::WriteFileAtomically(path, absl::StrCat(port, "\n")); !s.ok()) {
    rmarl::GetLogger("learner")->error("--{}: {}", flag, s.ToString());
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  rmarl::TuneMallocForTensors();
  absl::SetProgramUsageMessage("rmarl central learner");
  rmarl::ExitWithHelpIfRequested(
      argc, argv,
      "rmarl-learner: the central learner.\n"
      "usage: rmarl-learner [--config=FILE] [--set=field.path=value,...] [--listen=127.0.0.1:50052]\n"
      "       [--replay=HOST:PORT] [--run_dir=DIR] [--port_file=FILE] [--threads=1]\n"
      "       [--log_every_s=10] [--log_level=info] [--http_listen=HOST:PORT]\n"
      "       [--http_port_file=FILE] [--host_replay=HOST:PORT [--replay_port_file=FILE]\n"
      "       [--replay_checkpoint_dir=DIR] [--replay_http_listen=HOST:PORT]\n"
      "       [--replay_http_port_file=FILE]]\n",
      rmarl::FlagsDefinedIn({"learner/learner_main.cc", "rpc/security_flags.cc"}));
  absl::ParseCommandLine(argc, argv);
  auto log = rmarl::GetLogger("learner");
  absl::StatusOr<rmarl::v1::ExperimentConfig> config = rmarl::InitLoggingAndLoadConfig(
      absl::GetFlag(FLAGS_log_level), absl::GetFlag(FLAGS_config), absl::GetFlag(FLAGS_set));
  if (!config.ok()) {
    log->error("{}", config.status().ToString());
    return 2;
  }
  if (absl::GetFlag(FLAGS_threads) < 1) {
    log->error("--threads: must be >= 1, got {}", absl::GetFlag(FLAGS_threads));
    return 2;
  }
  at::set_num_threads(absl::GetFlag(FLAGS_threads));
  log->info("{}", rmarl::ApplyMachineDefaults(
      static_cast<int>(std::thread::hardware_concurrency()), &*config));
  rmarl::learner::LearnerServerOptions o;
  o.config = *config;
  rmarl::ApplySecurityFlags(o.config.mutable_security());
  o.listen = absl::GetFlag(FLAGS_listen);
  o.replay_address = absl::GetFlag(FLAGS_replay);
  o.run_dir = absl::GetFlag(FLAGS_run_dir);
  o.stop = rmarl::StopOnSignals();
  if (!(absl::GetFlag(FLAGS_log_every_s) > 0)) {
    log->error("--log_every_s: must be > 0");
    return 2;
  }
  o.log_every = absl::Seconds(absl::GetFlag(FLAGS_log_every_s));
  o.http_listen = absl::GetFlag(FLAGS_http_listen);
  const std::string host_replay = absl::GetFlag(FLAGS_host_replay);
  if (host_replay.empty()) {
    const std::pair<const char*, std::string> only_with_host[] = {
        {"replay_port_file", absl::GetFlag(FLAGS_replay_port_file)},
        {"replay_checkpoint_dir", absl::GetFlag(FLAGS_replay_checkpoint_dir)},
        {"replay_http_listen", absl::GetFlag(FLAGS_replay_http_listen)},
        {"replay_http_port_file", absl::GetFlag(FLAGS_replay_http_port_file)}};
    for (const auto& [flag, value] : only_with_host) {
      if (!value.empty()) {
        log->error("--{}: only with --host_replay (the replay server is another process)", flag);
        return 2;
      }
    }
  }
  std::unique_ptr<rmarl::replay::ReplayServer> replay;
  if (!host_replay.empty()) {
    if (!o.replay_address.empty()) {
      log->error("--replay: must be empty with --host_replay (the learner samples its own)");
      return 2;
    }
    rmarl::replay::ReplayServerOptions ro;
    ro.config = o.config;
    ro.listen = host_replay;
    ro.checkpoint_dir = absl::GetFlag(FLAGS_replay_checkpoint_dir);
    ro.http_listen = absl::GetFlag(FLAGS_replay_http_listen);
    absl::StatusOr<std::unique_ptr<rmarl::replay::ReplayServer>> r =
        rmarl::replay::ReplayServer::Start(ro);
    if (!r.ok()) {
      log->error("--host_replay: {}", r.status().ToString());
      return absl::IsInvalidArgument(r.status()) || absl::IsFailedPrecondition(r.status()) ? 2 : 1;
    }
    replay = *std::move(r);
    if (WritePortFile("replay_port_file", absl::GetFlag(FLAGS_replay_port_file), replay->port()) ||
        WritePortFile("replay_http_port_file", absl::GetFlag(FLAGS_replay_http_port_file),
                      replay->http_port())) {
      return 1;
    }
    o.replay_address = LocalAddress(host_replay, replay->port());
    o.local_replay = &replay->table();
    log->info("replay server hosted in this process on {}; rounds are drawn from its table",
              o.replay_address);
  }
  // Every exit from here shuts the hosted replay server down with its final checkpoint; a
  // failed one makes the exit code 1.
  auto finish = [&replay, &log](int rc) {
    if (replay == nullptr) return rc;
    if (absl::Status s = replay->Shutdown(); !s.ok()) {
      log->error("hosted replay server: final checkpoint failed: {}", s.ToString());
      return 1;
    }
    return rc;
  };
  auto server = rmarl::learner::LearnerServer::Start(o);
  if (!server.ok()) {
    log->error("{}", server.status().ToString());
    return finish(absl::IsFailedPrecondition(server.status()) ||
                          absl::IsInvalidArgument(server.status())
                      ? 2
                      : 1);
  }
  if (WritePortFile("port_file", absl::GetFlag(FLAGS_port_file), (*server)->port()) ||
      WritePortFile("http_port_file", absl::GetFlag(FLAGS_http_port_file),
                    (*server)->http_port())) {
    return finish(1);
  }
  absl::StatusOr<rmarl::learner::LearnerRunResult> r = (*server)->Run();
  if (!r.ok()) {
    log->error("{}", r.status().ToString());
    server->reset();
    return finish(1);
  }
  server->reset();  // The learner's checkpoint is written: now the hosted replay server's.
  return finish(0);
}
