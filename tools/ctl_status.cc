// rmarlctl status: the learner's training status (and the replay server's Info, directly from
// --replay when given, else as the learner last saw it) as a table or JSON.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <optional>
#include <string>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "absl/flags/usage.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/time/clock.h"
#include "google/protobuf/util/json_util.h"
#include "grpcpp/client_context.h"
#include "replay/client.h"
#include "rpc/channel.h"
#include "rpc/grpc_status.h"
#include "rpc/security_flags.h"
#include "rmarl/v1/learner.grpc.pb.h"
#include "tabular/game.h"
#include "tabular/nash_q.h"
#include "tabular/robust_vi.h"
#include "tools/eval.h"
#include "tools/robust_game_report.h"
#include "tools/ctl.h"

ABSL_FLAG(std::string, learner, "",
          "Learner address (default: the --run_dir's, else the newest run's, else "
          "127.0.0.1:50052)");
ABSL_FLAG(std::string, replay, "", "Replay server address (optional: queried directly)");
ABSL_FLAG(bool, watch, false, "Refresh every --interval_s until interrupted");
ABSL_FLAG(double, interval_s, 2.0, "Refresh interval for --watch");
ABSL_FLAG(double, timeout_s, 5.0, "Deadline of each RPC");
ABSL_FLAG(std::string, run_dir, "",
          "A launch-local run directory: its endpoints.json gives the addresses and the admin "
          "credential (default without --learner: the newest run under ./runs)");

namespace rmarl::tools {
namespace {

// Strings from the network reach a terminal: anything but printable ASCII is shown as \xNN,
// so no escape sequence gets through.
std::string Printable(const std::string& s) {
  std::string out;
  for (unsigned char c : s) {
    if (c >= 0x20 && c < 0x7f) {
      out.push_back(static_cast<char>(c));
    } else {
      absl::StrAppendFormat(&out, "\\x%02x", c);
    }
  }
  return out;
}

std::string Ago(int64_t unix_ms) {
  if (unix_ms <= 0) return "never";
  return absl::StrFormat("%.1fs ago", (absl::ToUnixMillis(absl::Now()) - unix_ms) / 1000.0);
}

// Run, progress, checkpoints and health.
std::string TrainingLines(const rmarl::v1::TrainingStatus& s) {
  std::string out;
  absl::StrAppendFormat(
      &out, "run %s  (%s, %s)  up %.0fs%s\n", Printable(s.run_id()),
      Printable(s.config().env().scenario()),
      absl::StrFormat("lambda %g", s.config().env().reward_uncertainty().lambda()),
      s.uptime_ms() / 1000.0, s.finished() ? "  FINISHED" : "");
  const double progress =
      s.max_env_steps() > 0 ? 100.0 * s.env_steps() / static_cast<double>(s.max_env_steps()) : 0;
  absl::StrAppendFormat(&out, "env steps  %d / %d (%.1f%%)   %.0f steps/s\n", s.env_steps(),
                        s.max_env_steps(), progress, s.env_steps_per_s());
  absl::StrAppendFormat(&out, "updates    %d   %.2f upd/s   weights version %d\n", s.updates(),
                        s.updates_per_s(), s.weights_version());
  if (s.weight_swaps() > 0) {
    absl::StrAppendFormat(&out, "weight swap latency  p50 %.2f ms  p99 %.2f ms  (%d swaps)\n",
                          s.weight_swap_latency_p50_us() / 1000.0,
                          s.weight_swap_latency_p99_us() / 1000.0, s.weight_swaps());
  }
  absl::StrAppendFormat(&out, "last checkpoint  %s\n",
                        s.last_checkpoint().empty() ? "none" : Printable(s.last_checkpoint()));
  if (s.checkpoint_failures() > 0) {
    absl::StrAppendFormat(&out, "checkpoint failures  %d (last: %s)\n", s.checkpoint_failures(),
                          s.last_checkpoint_error().empty()
                              ? "none since the last good one"
                              : Printable(s.last_checkpoint_error()));
  }
  if (s.bad_updates() > 0) {
    absl::StrAppendFormat(&out, "non-finite updates  %d (never published)\n", s.bad_updates());
  }
  if (s.unauthenticated_calls() > 0 || s.permission_denied_calls() > 0) {
    absl::StrAppendFormat(&out, "refused calls  %d unauthenticated, %d permission denied\n",
                          s.unauthenticated_calls(), s.permission_denied_calls());
  }
  absl::StrAppendFormat(
      &out, "health  %s\n",
      s.healthy() ? "ok" : absl::StrCat("FAILING: ", Printable(s.health_reason())));
  return out;
}

std::string ReplayLines(const rmarl::v1::TrainingStatus& s, const rmarl::v1::ReplayInfo& r,
                        const std::string& replay_note) {
  std::string out;
  absl::StrAppendFormat(&out, "\nreplay %s%s\n", Printable(s.replay_address()), replay_note);
  if (r.capacity() > 0) {
    const rmarl::v1::RateLimiterInfo& l = r.rate_limiter();
    absl::StrAppendFormat(&out,
                          "  size %d / %d   inserts %d   sampled %d   limiter %.2f samples/insert"
                          "  diff %.0f in [%.0f, %.0f]  waiting: %d inserts, %d samples\n",
                          r.size(), r.capacity(), r.total_inserts(), r.total_sampled(),
                          l.samples_per_insert(), l.current_diff(), l.min_diff(), l.max_diff(),
                          l.inserts_waiting(), l.samples_waiting());
    if (r.unauthenticated_calls() > 0 || r.permission_denied_calls() > 0) {
      absl::StrAppendFormat(&out, "  refused calls %d unauthenticated, %d permission denied\n",
                            r.unauthenticated_calls(), r.permission_denied_calls());
    }
  } else if (!s.replay_error().empty()) {
    absl::StrAppendFormat(&out, "  not answering: %s\n", Printable(s.replay_error()));
  }
  return out;
}

std::string TeamAndActorLines(const rmarl::v1::TrainingStatus& s) {
  std::string out;
  absl::StrAppendFormat(&out, "\nteams (last %d episodes)\n",
                        s.teams_size() > 0 ? s.teams(0).episodes() : 0);
  for (const rmarl::v1::TeamStatus& t : s.teams()) {
    absl::StrAppendFormat(&out, "  %-12s true %9.2f   noisy %9.2f", Printable(t.team()),
                          t.mean_true_return(),
                          t.mean_noisy_return());
    std::vector<std::string> m;
    for (const auto& [name, value] : t.metrics())
      m.push_back(absl::StrFormat("%s %.3f", Printable(name), value));
    std::sort(m.begin(), m.end());
    if (!m.empty()) absl::StrAppend(&out, "   ", absl::StrJoin(m, "  "));
    out += "\n";
  }
  if (s.losses_size() > 0) {
    absl::StrAppendFormat(&out, "\nlosses (mean of the last %d updates)\n", s.losses(0).updates());
    for (const rmarl::v1::AgentLosses& l : s.losses()) {
      absl::StrAppendFormat(&out, "  agent %-6d critic %10.4f   actor %10.4f   Q %10.4f",
                            l.agent(), l.critic_loss(), l.actor_loss(), l.q_mean());
      if (l.nature_loss() != 0) absl::StrAppendFormat(&out, "   nature %10.4f", l.nature_loss());
      out += "\n";
    }
  }
  absl::StrAppendFormat(&out, "\nactors  %d live of %d\n", s.live_actors(), s.actors_size());
  absl::StrAppendFormat(&out, "  %-20s %-6s %-12s %8s %5s %12s %9s\n", "id", "state", "last seen",
                        "version", "lag", "env steps", "episodes");
  for (const rmarl::v1::ActorStatus& a : s.actors()) {
    absl::StrAppendFormat(&out, "  %-20d %-6s %-12s %8d %5d %12d %9d\n", a.actor_id(),
                          a.alive() ? "live" : "DEAD", Ago(a.last_seen_unix_ms()),
                          a.policy_version(), a.policy_lag(), a.env_steps(), a.episodes());
  }
  return out;
}

std::string Table(const rmarl::v1::TrainingStatus& s, const rmarl::v1::ReplayInfo& r,
                  const std::string& replay_note) {
  return TrainingLines(s) + ReplayLines(s, r, replay_note) + TeamAndActorLines(s);
}

// Where rmarlctl connects: --learner/--replay and the security flags, filled from a run's
// endpoints.json (--run_dir, or without --learner the newest runs/*/endpoints.json) where
// the flags are not given.
struct Target {
  std::string learner, replay;
  rmarl::v1::SecurityConfig security;
};

absl::StatusOr<rmarl::v1::RunEndpoints> ReadEndpoints(const std::string& path) {
  std::ifstream in(path);
  if (!in) return absl::NotFoundError(absl::StrCat(path, ": cannot read (not a launch-local run?)"));
  std::stringstream ss;
  ss << in.rdbuf();
  rmarl::v1::RunEndpoints e;
  const auto parsed = google::protobuf::util::JsonStringToMessage(ss.str(), &e);
  if (!parsed.ok())
    return absl::InvalidArgumentError(absl::StrCat(path, ": ", parsed.ToString()));
  if (e.learner().empty()) return absl::InvalidArgumentError(absl::StrCat(path, ": no learner"));
  return e;
}

// The newest runs/*/endpoints.json under the working directory, if any.
std::string NewestEndpoints() {
  std::error_code ec;
  std::string best;
  std::filesystem::file_time_type best_time;
  for (const auto& d : std::filesystem::directory_iterator("runs", ec)) {
    const std::filesystem::path p = d.path() / "endpoints.json";
    const auto t = std::filesystem::last_write_time(p, ec);
    if (ec) continue;
    if (best.empty() || t > best_time) {
      best = p.string();
      best_time = t;
    }
  }
  return best;
}

absl::StatusOr<Target> ResolveTarget() {
  Target t;
  t.learner = absl::GetFlag(FLAGS_learner);
  t.replay = absl::GetFlag(FLAGS_replay);
  std::string path;
  if (!absl::GetFlag(FLAGS_run_dir).empty()) {
    path = absl::GetFlag(FLAGS_run_dir) + "/endpoints.json";
  } else if (t.learner.empty()) {
    path = NewestEndpoints();
  }
  if (!path.empty()) {
    absl::StatusOr<rmarl::v1::RunEndpoints> e = ReadEndpoints(path);
    if (!e.ok()) return absl::Status(e.status().code(), absl::StrCat("--run_dir: ", e.status().message()));
    if (t.learner.empty()) t.learner = e->learner();
    if (t.replay.empty()) t.replay = e->replay();
    t.security.set_tls_cert(e->tls_cert());
    t.security.set_tls_key(e->tls_key());
    t.security.set_tls_ca(e->tls_ca());
    t.security.set_token_file(e->token_file());
    if (absl::GetFlag(FLAGS_run_dir).empty())
      std::fprintf(stderr, "rmarlctl: the newest run, %s\n", path.c_str());
  }
  rmarl::ApplySecurityFlags(&t.security);  // Flags given win over the file.
  if (t.learner.empty()) t.learner = "127.0.0.1:50052";
  return t;
}

// The channel settings of rmarlctl's calls: default limits, and TLS and the token from the
// target's security (an admin credential where the servers check roles). Empty, with the
// error printed after `who`, when a flag names a bad file.
std::optional<rmarl::RpcOptions> CtlRpcOptions(const char* who, const Target& target) {
  const rmarl::v1::SecurityConfig& security = target.security;
  absl::StatusOr<rmarl::ClientSecurity> client = rmarl::ClientSecurityFrom(security);
  if (!client.ok()) {
    std::fprintf(stderr, "%s: %s\n", who, client.status().ToString().c_str());
    return std::nullopt;
  }
  rmarl::RpcOptions options;
  options.security = *std::move(client);
  return options;
}

std::unique_ptr<rmarl::v1::LearnerService::Stub> LearnerStub(const Target& target,
                                                             const rmarl::RpcOptions& options) {
  return rmarl::v1::LearnerService::NewStub(rmarl::MakeChannel(target.learner, options));
}

// The target, or nullopt with the error printed after `who`.
std::optional<Target> TargetOrReport(const char* who) {
  absl::StatusOr<Target> t = ResolveTarget();
  if (!t.ok()) {
    std::fprintf(stderr, "%s: %s\n", who, std::string(t.status().message()).c_str());
    return std::nullopt;
  }
  return *std::move(t);
}

// A failed call's message, with the transport hint (plaintext against TLS and so on).
std::string Explained(const grpc::Status& rpc, const rmarl::RpcOptions& options) {
  return std::string(
      rmarl::WithTransportHint(rmarl::FromGrpcStatus(rpc), options.security).message());
}

}  // namespace

int HealthCommand() {
  if (!(absl::GetFlag(FLAGS_timeout_s) > 0)) {
    std::fprintf(stderr, "rmarlctl health: --timeout_s must be > 0\n");
    return 2;
  }
  const std::optional<Target> target = TargetOrReport("rmarlctl health");
  if (!target) return 2;
  const std::optional<rmarl::RpcOptions> rpc_options = CtlRpcOptions("rmarlctl health", *target);
  if (!rpc_options) return 2;
  auto stub = LearnerStub(*target, *rpc_options);
  grpc::ClientContext context;
  context.set_deadline(
      absl::ToChronoTime(absl::Now() + absl::Seconds(absl::GetFlag(FLAGS_timeout_s))));
  rmarl::v1::TrainingStatus status;
  const grpc::Status rpc = stub->GetStatus(&context, rmarl::v1::StatusRequest(), &status);
  if (!rpc.ok()) {
    std::fprintf(stderr, "rmarlctl health: the learner at %s did not answer: %s\n",
                 target->learner.c_str(),
                 Printable(Explained(rpc, *rpc_options)).c_str());
    return 1;
  }
  if (!status.healthy()) {
    std::fprintf(stderr, "rmarlctl health: %s\n", Printable(status.health_reason()).c_str());
    return 1;
  }
  std::printf("ok: %llu updates, %llu env steps\n",
              static_cast<unsigned long long>(status.updates()),
              static_cast<unsigned long long>(status.env_steps()));
  return 0;
}

int StatusCommand() {
  if (!(absl::GetFlag(FLAGS_interval_s) > 0) || !(absl::GetFlag(FLAGS_timeout_s) > 0)) {
    std::fprintf(stderr, "rmarlctl: --interval_s and --timeout_s must be > 0\n");
    return 2;
  }
  const std::optional<Target> target = TargetOrReport("rmarlctl");
  if (!target) return 2;
  const std::optional<rmarl::RpcOptions> rpc_options = CtlRpcOptions("rmarlctl", *target);
  if (!rpc_options) return 2;
  auto stub = LearnerStub(*target, *rpc_options);
  const std::string replay_address = target->replay;
  std::unique_ptr<rmarl::replay::ReplayClient> replay;
  if (!replay_address.empty())
    replay = std::make_unique<rmarl::replay::ReplayClient>(replay_address, *rpc_options);
  const absl::Duration timeout = absl::Seconds(absl::GetFlag(FLAGS_timeout_s));
  for (;;) {
    grpc::ClientContext context;
    context.set_deadline(absl::ToChronoTime(absl::Now() + timeout));
    rmarl::v1::TrainingStatus status;
    const grpc::Status rpc = stub->GetStatus(&context, rmarl::v1::StatusRequest(), &status);
    if (!rpc.ok()) {
      std::fprintf(stderr, "rmarlctl: the learner at %s did not answer: %s\n",
                   target->learner.c_str(), Explained(rpc, *rpc_options).c_str());
      return 1;
    }
    rmarl::v1::ReplayInfo info = status.replay();
    std::string note = " (as the learner sees it)";
    if (replay != nullptr) {
      absl::StatusOr<rmarl::v1::ReplayInfo> direct = replay->Info(timeout);
      if (!direct.ok()) {
        std::fprintf(stderr, "rmarlctl: the replay server at %s did not answer: %s\n",
                     replay_address.c_str(), std::string(direct.status().message()).c_str());
        return 1;
      }
      info = *direct;
      note = "";
    }
    if (absl::GetFlag(FLAGS_json)) {
      google::protobuf::util::JsonPrintOptions options;
      options.preserve_proto_field_names = true;
      options.always_print_primitive_fields = true;
      std::string status_json, replay_json;
      (void)google::protobuf::util::MessageToJsonString(status, &status_json, options);
      (void)google::protobuf::util::MessageToJsonString(info, &replay_json, options);
      std::printf("{\"status\":%s,\"replay\":%s}\n", status_json.c_str(), replay_json.c_str());
    } else {
      if (absl::GetFlag(FLAGS_watch) && isatty(1)) std::printf("\033[H\033[2J");
      std::printf("%s", Table(status, info, note).c_str());
    }
    std::fflush(stdout);
    if (!absl::GetFlag(FLAGS_watch)) return 0;
    absl::SleepFor(absl::Seconds(absl::GetFlag(FLAGS_interval_s)));
  }
}

}  // namespace rmarl::tools
