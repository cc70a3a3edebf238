// rmarl-replay: the replay server.
//   rmarl-replay [--config=FILE] [--listen=127.0.0.1:50051] [--checkpoint_dir=DIR] [--fresh]
//                [--set=field.path=value,...] [--port_file=FILE] [--log_level=info]
//                [--http_listen=HOST:PORT] [--http_port_file=FILE]
// SIGTERM / SIGINT: graceful shutdown with a final checkpoint, exit 0.
#include <csignal>
#include <cstdio>
#include <fstream>
#include <string>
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
#include "replay/server.h"

ABSL_FLAG(std::string, config, "", "Experiment config (text proto); empty: built-in defaults");
ABSL_FLAG(std::string, listen, "127.0.0.1:50051", "Address to serve on (port 0: any free port)");
ABSL_FLAG(std::string, checkpoint_dir, "",
          "Checkpoint directory (default: <checkpoint.dir>/replay)");
ABSL_FLAG(bool, fresh, false, "Start empty even if a checkpoint exists (it is moved aside)");
ABSL_FLAG(std::vector<std::string>, set, {}, "Config overrides, field.path=value, comma-separated");
ABSL_FLAG(std::string, port_file, "", "Write the port actually bound to this file");
ABSL_FLAG(std::string, log_level, "info", "trace, debug, info, warn, error, off");
ABSL_FLAG(std::string, http_listen, "",
          "Serve Prometheus /metrics here, e.g. 127.0.0.1:50061 (empty: not served; off "
          "loopback it needs TLS, security.tls_cert)");
ABSL_FLAG(std::string, http_port_file, "", "Write the HTTP port actually bound to this file");

namespace {

int Fail(const absl::Status& status) {
  rmarl::GetLogger("replay")->error("{}", status.ToString());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  absl::SetProgramUsageMessage("rmarl replay server");
  rmarl::ExitWithHelpIfRequested(
      argc, argv,
      "rmarl-replay: the replay server.\n"
      "usage: rmarl-replay [--config=FILE] [--listen=127.0.0.1:50051] [--checkpoint_dir=DIR] [--fresh]\n"
      "       [--set=field.path=value,...] [--port_file=FILE] [--log_level=info]\n"
      "       [--http_listen=HOST:PORT] [--http_port_file=FILE]\n",
      rmarl::FlagsDefinedIn({"replay/main.cc", "rpc/security_flags.cc"}));
  absl::ParseCommandLine(argc, argv);
  if (absl::Status s = rmarl::InitLogging(absl::GetFlag(FLAGS_log_level)); !s.ok()) return Fail(s);
  // Block the stop signals before any thread starts; main waits for them below.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  const std::string config_path = absl::GetFlag(FLAGS_config);
  const std::vector<std::string> overrides = absl::GetFlag(FLAGS_set);
  absl::StatusOr<rmarl::v1::ExperimentConfig> config =
      rmarl::LoadExperimentConfigOrDefaults(config_path, overrides);
  if (!config.ok()) return Fail(config.status());

  rmarl::replay::ReplayServerOptions options;
  options.config = *config;
  rmarl::ApplySecurityFlags(options.config.mutable_security());
  options.listen = absl::GetFlag(FLAGS_listen);
  options.checkpoint_dir = absl::GetFlag(FLAGS_checkpoint_dir);
  options.fresh = absl::GetFlag(FLAGS_fresh);
  options.http_listen = absl::GetFlag(FLAGS_http_listen);
  absl::StatusOr<std::unique_ptr<rmarl::replay::ReplayServer>> server =
      rmarl::replay::ReplayServer::Start(options);
  if (!server.ok()) return Fail(server.status());
  if (const std::string port_file = absl::GetFlag(FLAGS_port_file); !port_file.empty()) {
    if (absl::Status s =
            rmarl::WriteFileAtomically(port_file, absl::StrCat((*server)->port(), "\n"));
        !s.ok()) {
      return Fail(s);
    }
  }
  if (const std::string pf = absl::GetFlag(FLAGS_http_port_file); !pf.empty()) {
    if (absl::Status s = rmarl::WriteFileAtomically(pf, absl::StrCat((*server)->http_port(), "\n"));
        !s.ok()) {
      return Fail(s);
    }
  }
  int signal = 0;
  sigwait(&stop_signals, &signal);
  rmarl::GetLogger("replay")->info("signal {}: shutting down", signal);
  if (absl::Status s = (*server)->Shutdown(); !s.ok()) return Fail(s);
  rmarl::GetLogger("replay")->info("stopped cleanly");
  return 0;
}
