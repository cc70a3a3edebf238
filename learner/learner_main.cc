// rmarl-learner: the central learner.
//   rmarl-learner [--config=FILE] [--set=field.path=value,...] [--listen=127.0.0.1:50052]
//                 [--replay=HOST:PORT] [--run_dir=DIR] [--port_file=FILE] [--threads=1]
//                 [--log_every_s=10] [--log_level=info] [--http_listen=HOST:PORT]
//                 [--http_port_file=FILE]
// Resumes from DIR (default <checkpoint.dir>/learner) when it holds a checkpoint. SIGTERM /
// SIGINT: final checkpoint, exit 0. Exit codes: 0 finished or stopped, 1 runtime error, 2 bad
// flags or config or a replay server of another scenario (the message names the field).
#include <ATen/Parallel.h>

#include <atomic>
#include <csignal>
#include <fstream>
#include <string>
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

int main(int argc, char** argv) {
  rmarl::TuneMallocForTensors();
  absl::SetProgramUsageMessage("rmarl central learner");
  rmarl::ExitWithHelpIfRequested(
      argc, argv,
      "rmarl-learner: the central learner.\n"
      "usage: rmarl-learner [--config=FILE] [--set=field.path=value,...] [--listen=127.0.0.1:50052]\n"
      "       [--replay=HOST:PORT] [--run_dir=DIR] [--port_file=FILE] [--threads=1]\n"
      "       [--log_every_s=10] [--log_level=info] [--http_listen=HOST:PORT]\n"
      "       [--http_port_file=FILE]\n",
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
  auto server = rmarl::learner::LearnerServer::Start(o);
  if (!server.ok()) {
    log->error("{}", server.status().ToString());
    return absl::IsFailedPrecondition(server.status()) || absl::IsInvalidArgument(server.status())
               ? 2
               : 1;
  }
  if (const std::string pf = absl::GetFlag(FLAGS_port_file); !pf.empty()) {
    if (absl::Status s = rmarl::WriteFileAtomically(pf, absl::StrCat((*server)->port(), "\n"));
        !s.ok()) {
      log->error("--port_file: {}", s.ToString());
      return 1;
    }
  }
  if (const std::string pf = absl::GetFlag(FLAGS_http_port_file); !pf.empty()) {
    if (absl::Status s = rmarl::WriteFileAtomically(pf, absl::StrCat((*server)->http_port(), "\n"));
        !s.ok()) {
      log->error("--http_port_file: {}", s.ToString());
      return 1;
    }
  }
  absl::StatusOr<rmarl::learner::LearnerRunResult> r = (*server)->Run();
  if (!r.ok()) {
    log->error("{}", r.status().ToString());
    return 1;
  }
  return 0;
}
