#include "learner/learner_server.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <thread>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/synchronization/notification.h"
#include "base/atomic_max.h"
#include "base/backoff.h"
#include "base/file_util.h"
#include "base/logging.h"
#include "base/status_macros.h"
#include "codec/columnar.h"
#include "config/config.h"
#include "envs/scenario.h"
#include "grpcpp/security/server_credentials.h"
#include "grpcpp/server_builder.h"
#include "learner/batch.h"
#include "learner/checkpointer.h"
#include "learner/policy_writer.h"
#include "learner/dashboard.h"
#include "learner/learner_metrics.h"
#include "learner/learner_service.h"
#include "learner/multi_agent_ddpg.h"
#include "learner/progress_meter.h"
#include "learner/round_prefetcher.h"
#include "models/weights.h"
#include "obs/http_server.h"
#include "replay/client.h"
#include "rpc/channel.h"
#include "rpc/http_security.h"

namespace rmarl::learner {
namespace {

// Which statistic of an update is not finite ("critic_loss of agent 1"), or empty.
std::string NonFinite(const UpdateStats& s) {
  for (const auto& [name, values] :
       {std::pair{"critic_loss", &s.critic_loss}, std::pair{"actor_loss", &s.actor_loss},
        std::pair{"q_mean", &s.q_mean}, std::pair{"nature_loss", &s.nature_loss}}) {
    for (size_t i = 0; i < values->size(); ++i) {
      if (!std::isfinite((*values)[i])) return absl::StrCat(name, " of agent ", i);
    }
  }
  return "";
}

// "HOST" of "HOST:PORT" (brackets kept for IPv6).
std::string HostOf(const std::string& address) {
  const size_t colon = address.rfind(':');
  return colon == std::string::npos ? address : address.substr(0, colon);
}

}  // namespace

// The wiring: each concern lives in its own class (RoundPrefetcher, Checkpointer,
// ProgressMeter, WeightBoard, StatusBoard, LearnerServiceImpl); State holds them and the
// counters they share.
struct LearnerServer::State {
  LearnerServerOptions options;
  std::string replay_address, run_dir, run_id;
  v1::Schema schema;
  std::vector<ColumnSpec> specs;
  int num_agents = 0;
  int round_batches = 0;  // One per agent and critic step (RoundBatches).
  int64_t batch_size = 0;
  std::unique_ptr<MultiAgentDdpg> algo;
  std::unique_ptr<Checkpointer> checkpointer;
  ProgressMeter meter;
  WeightBoard weights;
  std::unique_ptr<StatusBoard> board;
  envs::ScenarioInfo info;                    // The game's agents (the policy export's header).
  std::vector<std::string> metric_names;      // The scenario's episode metrics.
  std::unique_ptr<obs::MetricsLog> metrics;   // run_dir/metrics.csv, .jsonl, TensorBoard events.
  LearnerHistograms histograms;
  StatusHistory history;
  // Records the dashboard's history every 2 s off the training thread (FullStatus calls the
  // replay server's Info, which must not stall updates).
  std::thread history_thread;
  absl::Notification history_stop;
  std::string chart_js;                        // Debian's Chart.js, read once at start.
  std::unique_ptr<obs::HttpServer> http;
  std::unique_ptr<Authorizer> auth;  // Outlives the service and the server.
  std::unique_ptr<LearnerServiceImpl> service;
  std::unique_ptr<grpc::Server> server;
  std::unique_ptr<replay::ReplayClient> replay;
  RpcOptions client_rpc;  // To the replay server: limits, TLS and the learner's token.
  std::unique_ptr<RoundPrefetcher> prefetcher;
  int port = 0;
  bool resumed = false;
  absl::Time started = absl::Now();
  std::atomic<uint64_t> updates{0}, env_steps{0}, version{0};
  std::atomic<bool> finished{false};
  // Divergence guard: updates whose losses were not all finite. While the last one was bad,
  // nothing is published or checkpointed; max_bad_updates in a row stop the learner.
  std::atomic<uint64_t> bad_updates{0};
  int consecutive_bad = 0;  // Training thread only.
  std::unique_ptr<LossWindow> losses;  // The good updates' statistics, for status and metrics.
  std::atomic<bool> diverged{false};
  std::atomic<int64_t> last_update_us{absl::ToUnixMicros(absl::Now())};

  bool stop_requested() const { return options.stop != nullptr && options.stop->load(); }

  // False (and nothing published) when a policy weight is not finite.
  bool Publish() {
    auto w = std::make_shared<v1::Weights>();
    w->set_version(version.load() + 1);
    algo->ExportPolicies(w->mutable_tensors());
    if (!models::AllFinite(w->tensors())) return false;
    w->set_created_unix_ms(absl::ToUnixMillis(absl::Now()));
    w->set_published_unix_us(absl::ToUnixMicros(absl::Now()));
    version = w->version();
    weights.Publish(std::move(w));
    return true;
  }

  // The training state, then the policy export beside it (what evaluation reads).
  absl::Status Checkpoint() {
    RMARL_RETURN_IF_ERROR(
        checkpointer->Save({run_id, version.load(), updates.load(), env_steps.load()}));
    return WritePolicyExport(*algo, options.config, info, env_steps.load(), "rmarl-learner",
                             run_dir);
  }

  absl::Status Resume() {
    RMARL_ASSIGN_OR_RETURN(std::optional<v1::LearnerState> state, checkpointer->Resume());
    if (!state.has_value()) return absl::OkStatus();
    run_id = state->run_id();
    updates = state->updates();
    env_steps = state->env_steps();
    const v1::LearnerConfig& l = options.config.learner();
    version = FirstVersionAfterResume(state->weights_version(), l.checkpoint_every_updates(),
                                      l.publish_every_updates());
    resumed = true;
    return absl::OkStatus();
  }

  // The replay server must answer and hold this config's transitions.
  absl::Status WaitForReplay() {
    Backoff backoff(absl::Milliseconds(100), absl::Seconds(2));
    const absl::Time give_up = absl::Now() + options.startup_timeout;
    for (;;) {
      absl::StatusOr<v1::ReplayInfo> info = replay->Info(absl::Seconds(2));
      if (info.ok()) {
        if (absl::Status m = CheckSchema(schema, info->schema(), "replay.schema"); !m.ok()) {
          return absl::FailedPreconditionError(
              absl::StrCat("the replay server at ", replay_address,
                           " holds another scenario than this config: ", m.message()));
        }
        return absl::OkStatus();
      }
      if (absl::Now() > give_up || stop_requested()) {
        return absl::UnavailableError(absl::StrCat("replay server at ", replay_address,
                                                   " did not answer: ", info.status().message()));
      }
      absl::SleepFor(backoff.Next());
    }
  }

  absl::Status Serve() {
    RMARL_ASSIGN_OR_RETURN(std::shared_ptr<grpc::ServerCredentials> credentials,
                           ServerCredentialsFor(options.config.security(), options.listen));
    service = std::make_unique<LearnerServiceImpl>(
        &weights, board.get(), [this](v1::TrainingStatus* st) { FillStatus(st); },
        options.config.limits().max_streams_per_method(), auth.get(),
        options.config.limits().max_streams_per_caller(),
        absl::Seconds(options.config.limits().max_stream_lifetime_s()));
    grpc::ServerBuilder builder;
    builder.AddListeningPort(options.listen, credentials, &port);
    ConfigureServer(RpcOptionsFor(options.config.limits()), &builder);
    builder.RegisterService(service.get());
    service->set_swap_latency_histogram(&histograms.weight_swap_seconds);
    server = builder.BuildAndStart();
    if (server == nullptr || port == 0) {
      return absl::UnavailableError(absl::StrCat("--listen ", options.listen, ": cannot bind"));
    }
    return ServeHttp();
  }

  // The status GetStatus answers, for /metrics and /api/status.
  v1::TrainingStatus FullStatus() {
    v1::TrainingStatus st;
    FillStatus(&st);
    board->Fill(st.weights_version(), &st);
    st.set_unauthenticated_calls(auth->unauthenticated());
    st.set_permission_denied_calls(auth->permission_denied());
    return st;
  }

  absl::Status ServeHttp() {
    if (options.http_listen.empty()) return absl::OkStatus();
    // The page and its library hold no data: served without a credential (the page asks
    // for the token, which then goes with each /api/status request).
    RMARL_ASSIGN_OR_RETURN(obs::HttpServerOptions o,
                           HttpServerOptionsFor(options.config.security(), options.http_listen,
                                                "--http_listen", auth.get(),
                                                {"/", "/static/chart.js"}));
    std::ifstream in(kChartJsPath, std::ios::binary);
    if (in) chart_js.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    std::map<std::string, obs::HttpHandler> routes;
    routes["/metrics"] = [this](const obs::HttpRequestInfo& request) {
      return obs::HttpResponse{200, obs::Exposition::kContentType,
                               LearnerMetricsText(FullStatus(), histograms) +
                                   obs::HttpServerMetricsText(request.server)};
    };
    routes["/api/status"] = [this](const obs::HttpRequestInfo& r) {
      uint64_t after = 0;
      if (const auto it = r.params.find("after"); it != r.params.end() &&
                                                  !absl::SimpleAtoi(it->second, &after)) {
        return obs::HttpResponse{400, "text/plain; charset=utf-8",
                                 "after: want the number of a history point (history_next)\n"};
      }
      return obs::HttpResponse{200, "application/json", history.Json(FullStatus(), after)};
    };
    routes["/"] = [](const obs::HttpRequestInfo&) {
      return obs::HttpResponse{200, "text/html; charset=utf-8", kDashboardHtml};
    };
    routes["/static/chart.js"] = [this](const obs::HttpRequestInfo&) {
      if (chart_js.empty()) {
        return obs::HttpResponse{404, "text/plain",
                                 absl::StrCat(kChartJsPath, " is missing: install libjs-chart.js\n")};
      }
      return obs::HttpResponse{200, "application/javascript", chart_js};
    };
    RMARL_ASSIGN_OR_RETURN(http, obs::HttpServer::Start(o, std::move(routes)));
    GetLogger("learner")->info("dashboard and /metrics on {}://{}:{}/", http->tls() ? "https" : "http",
                               HostOf(options.http_listen), http->port());
    return absl::OkStatus();
  }

  // One update from a sampled round; DataLoss when the replay sent something else.
  absl::Status Train(const v1::SampleBatch& round) {
    if (absl::Status m = CheckSchema(schema, round.schema(), "sample.schema"); !m.ok()) {
      return absl::DataLossError(
          absl::StrCat("replay sent a batch of another schema: ", m.message()));
    }
    absl::StatusOr<std::vector<Batch>> batches =
        SplitRound(specs, round.columns(), round_batches, batch_size);
    if (!batches.ok()) {
      return absl::DataLossError(
          absl::StrCat("replay sent a round that is not ", round_batches, " x ", batch_size,
                       " rows of this schema: ", batches.status().message()));
    }
    const UpdateStats stats = algo->Update(*batches);
    const uint64_t u = ++updates;
    last_update_us = absl::ToUnixMicros(absl::Now());
    if (std::string bad = NonFinite(stats); !bad.empty()) return OnBadUpdate(u, bad);
    consecutive_bad = 0;
    losses->Add(stats);
    const v1::LearnerConfig& l = options.config.learner();
    if (u % static_cast<uint64_t>(l.publish_every_updates()) == 0 && !Publish()) {
      return OnBadUpdate(u, "a policy weight");
    }
    if (u % static_cast<uint64_t>(l.checkpoint_every_updates()) == 0) {
      if (absl::Status cs = Checkpoint(); !cs.ok()) {
        GetLogger("learner")->error("checkpoint failed (training goes on): {}", cs.ToString());
      }
    }
    return absl::OkStatus();
  }

  // Nothing of update `u` is published or checkpointed; after limits.max_bad_updates in a
  // row the learner stops, leaving the last good checkpoint on disk.
  absl::Status OnBadUpdate(uint64_t u, const std::string& what) {
    ++bad_updates;
    const int limit = options.config.limits().max_bad_updates();
    GetLogger("learner")->warn("update {}: {} is not finite ({} bad in a row, limit {})", u,
                               what, consecutive_bad + 1, limit);
    if (++consecutive_bad < limit) return absl::OkStatus();
    diverged = true;
    return absl::FailedPreconditionError(absl::StrCat(
        "training diverged: ", consecutive_bad, " updates in a row (limits.max_bad_updates) "
        "with a non-finite ", what, " at update ", u, "; nothing of them was published or "
        "checkpointed; the last good checkpoint is ", checkpointer->last_checkpoint()));
  }

  // Unhealthy when diverged, or when no update came for limits.stall_timeout_s although the
  // replay server holds enough to sample (a stalled learner, not a slow start).
  void SetHealth(const v1::ReplayInfo* info, v1::TrainingStatus* s) {
    const absl::Duration since =
        absl::Now() - absl::FromUnixMicros(last_update_us.load());
    const absl::Duration stall = absl::Seconds(options.config.limits().stall_timeout_s());
    const int64_t min_size = EffectiveRateLimiter(options.config).min_size_to_sample();
    std::string reason;
    if (diverged.load()) {
      reason = "training diverged (non-finite updates)";
    } else if (!finished.load() && since > stall && info != nullptr && info->size() >= min_size) {
      reason = absl::StrCat("no update for ", absl::FormatDuration(since), " while the replay ",
                            "server holds ", info->size(), " transitions (limits.stall_timeout_s ",
                            options.config.limits().stall_timeout_s(), ")");
    }
    s->set_healthy(reason.empty());
    s->set_health_reason(reason);
  }

  void FillStatus(v1::TrainingStatus* s) {
    s->set_run_id(run_id);
    *s->mutable_config() = options.config;
    s->set_uptime_ms(absl::ToInt64Milliseconds(absl::Now() - started));
    // The losses first: an update counts itself before it enters the window, so the
    // updates read after the window are never fewer than the updates it holds.
    losses->Fill(s->mutable_losses());
    s->set_updates(updates.load());
    s->set_weights_version(version.load());
    s->set_max_env_steps(static_cast<uint64_t>(options.config.learner().max_env_steps()));
    s->set_finished(finished.load());
    s->set_replay_address(replay_address);
    absl::StatusOr<v1::ReplayInfo> info = replay->Info(absl::Seconds(1));
    if (info.ok()) {
      AtomicMax<uint64_t>(&env_steps, info->total_inserts());
      *s->mutable_replay() = *info;
    } else {
      s->set_replay_error(std::string(info.status().message()));
    }
    s->set_env_steps(env_steps.load());
    s->set_last_checkpoint(checkpointer->last_checkpoint());
    s->set_last_checkpoint_error(checkpointer->last_error());
    s->set_checkpoint_failures(checkpointer->failures());
    s->set_bad_updates(bad_updates.load());
    SetHealth(info.ok() ? &*info : nullptr, s);
    if (std::optional<Rates> r = meter.rates(); r.has_value()) {
      s->set_updates_per_s(r->updates_per_s);
      s->set_env_steps_per_s(r->env_steps_per_s);
    }
  }
};

LearnerServer::LearnerServer(std::unique_ptr<State> state) : s_(std::move(state)) {}

LearnerServer::~LearnerServer() {
  if (s_->prefetcher) s_->prefetcher->Stop();
  if (!s_->history_stop.HasBeenNotified()) s_->history_stop.Notify();
  if (s_->history_thread.joinable()) s_->history_thread.join();
  s_->weights.Close();
  if (s_->server) s_->server->Shutdown(absl::ToChronoTime(absl::Now() + absl::Seconds(2)));
}

int LearnerServer::port() const { return s_->port; }
int LearnerServer::http_port() const { return s_->http ? s_->http->port() : 0; }
bool LearnerServer::resumed() const { return s_->resumed; }

absl::StatusOr<std::unique_ptr<LearnerServer>> LearnerServer::Start(
    const LearnerServerOptions& options) {
  auto s = std::make_unique<State>();
  s->options = options;
  const v1::ExperimentConfig& c = options.config;
  s->replay_address =
      options.replay_address.empty() ? c.addresses().replay() : options.replay_address;
  s->run_dir = options.run_dir.empty() ? c.checkpoint().dir() + "/learner" : options.run_dir;
  s->run_id = absl::StrCat(c.run_name().empty() ? "run" : c.run_name(), "-",
                           absl::FormatTime("%Y%m%dT%H%M%SZ", absl::Now(), absl::UTCTimeZone()));
  // Security first: a bad file or a plaintext remote listen fails before any work.
  RMARL_ASSIGN_OR_RETURN(ClientSecurity client_security, ClientSecurityFrom(c.security()));
  RMARL_RETURN_IF_ERROR(CheckTokenTransport(s->replay_address, client_security));
  s->client_rpc = RpcOptionsFor(c.limits(), std::move(client_security));
  RMARL_ASSIGN_OR_RETURN(s->auth, Authorizer::Create(c.security()));
  RMARL_RETURN_IF_ERROR(ServerCredentialsFor(c.security(), options.listen).status());
  std::error_code ec;
  std::filesystem::create_directories(s->run_dir, ec);
  if (ec) return absl::InternalError(absl::StrCat("--run_dir ", s->run_dir, ": ", ec.message()));

  // A built-in scenario's shape, or an external game's from the config (env.external).
  RMARL_ASSIGN_OR_RETURN(s->info, GameInfoFor(c.env()));
  const envs::ScenarioInfo& info = s->info;
  RMARL_ASSIGN_OR_RETURN(s->schema, SchemaFor(c));
  s->specs = ColumnsOf(s->schema);
  s->num_agents = info.num_agents();
  s->losses = std::make_unique<LossWindow>(s->num_agents);
  s->batch_size = c.algorithm().batch_size();
  s->round_batches = RoundBatches(c);
  std::vector<int64_t> dims;
  std::vector<bool> adversary;
  for (const envs::AgentInfo& a : info.agents) {
    dims.push_back(a.obs_dim);
    adversary.push_back(a.adversary);
  }
  RMARL_ASSIGN_OR_RETURN(s->algo,
                         MultiAgentDdpg::Create(DdpgOptions::FromConfig(c, dims, adversary)));
  MultiAgentDdpg* algo = s->algo.get();
  s->checkpointer = std::make_unique<Checkpointer>(
      s->run_dir, [algo](const std::string& path) { return algo->Save(path); },
      [algo](const std::string& path) -> absl::StatusOr<uint64_t> {
        RMARL_RETURN_IF_ERROR(algo->Load(path));
        return static_cast<uint64_t>(algo->updates());
      });
  s->board = std::make_unique<StatusBoard>(c, adversary, info.metric_names);
  s->metric_names = info.metric_names;
  s->replay = std::make_unique<replay::ReplayClient>(s->replay_address, s->client_rpc);
  RMARL_RETURN_IF_ERROR(s->WaitForReplay());
  RMARL_RETURN_IF_ERROR(s->Resume());
  RMARL_RETURN_IF_ERROR(WriteFileAtomically(s->run_dir + "/config.textproto", ConfigToText(c)));
  // A resumed learner continues its curve in metrics.csv (same columns); events go to a new file.
  RMARL_ASSIGN_OR_RETURN(s->metrics, obs::MetricsLog::Open(s->run_dir,
                                                          TrainingMetricColumns(info.metric_names, s->num_agents),
                                                          /*append=*/s->resumed));
  if (!s->Publish()) {
    return absl::DataLossError(absl::StrCat("the policies resumed from ", s->run_dir,
                                            " hold a non-finite weight"));
  }
  RMARL_RETURN_IF_ERROR(s->Serve());
  GetLogger("learner")->info(
      "learner {} serving on port {} (replay {}, run dir {}, {}weights version {}); {}", s->run_id,
      s->port, s->replay_address, s->run_dir,
      s->resumed ? absl::StrCat("resumed at ", s->updates.load(), " updates, ") : "",
      s->version.load(), SecuritySummary(c.security()));
  return std::unique_ptr<LearnerServer>(new LearnerServer(std::move(s)));
}

absl::StatusOr<LearnerRunResult> LearnerServer::Run() {
  State& s = *s_;
  auto log = GetLogger("learner");
  const uint64_t max_steps = static_cast<uint64_t>(s.options.config.learner().max_env_steps());
  RoundPrefetcherOptions feed{s.replay_address, s.round_batches * s.batch_size};
  const v1::ExperimentConfig& c = s.options.config;
  feed.call_timeout = absl::Milliseconds(EffectiveRateLimiter(c).timeout_ms() +
                                         c.limits().rpc_deadline_ms());
  feed.rpc = s.client_rpc;
  feed.sample_seconds = &s.histograms.sample_seconds;
  feed.local_table = s.options.local_replay;
  s.prefetcher = std::make_unique<RoundPrefetcher>(
      feed, [&s](uint64_t inserts) { AtomicMax<uint64_t>(&s.env_steps, inserts); });
  s.prefetcher->Start();
  absl::Time last_log = absl::Now();
  if (s.http != nullptr) {
    s.history_thread = std::thread([&s] {
      do {
        s.history.Record(s.FullStatus());
      } while (!s.history_stop.WaitForNotificationWithTimeout(absl::Seconds(2)));
    });
  }
  uint64_t last_log_updates = s.updates.load(), last_log_steps = s.env_steps.load();
  // A metrics row per progress line and one at the end (a failed write is logged, not fatal).
  auto write_metrics = [&s, &log](v1::TrainingStatus& board, const Rates& rates) {
    s.losses->Fill(board.mutable_losses());  // Before the count, as in FillStatus.
    board.set_updates(s.updates.load());
    board.set_env_steps(s.env_steps.load());
    const absl::Status m = s.metrics->Append(
        static_cast<int64_t>(s.env_steps.load()),
        TrainingMetricRow(board, absl::ToDoubleSeconds(absl::Now() - s.started), rates,
                          s.metric_names, s.num_agents));
    if (!m.ok()) log->warn("metrics not written: {}", m.ToString());
  };
  absl::Status error;
  while (!s.stop_requested()) {
    if (s.env_steps.load() >= max_steps) {
      s.finished = true;
      break;
    }
    if (absl::Now() - last_log >= s.options.log_every) {
      v1::TrainingStatus board;
      s.board->Fill(s.version.load(), &board);
      const double dt = absl::ToDoubleSeconds(absl::Now() - last_log);
      const Rates since{(s.updates.load() - last_log_updates) / dt,
                        (s.env_steps.load() - last_log_steps) / dt};
      log->info("{}", ProgressLine(s.updates.load(), s.env_steps.load(), max_steps,
                                   s.version.load(), since, board));
      write_metrics(board, since);
      last_log = absl::Now();
      last_log_updates = s.updates.load();
      last_log_steps = s.env_steps.load();
    }
    s.meter.Sample(absl::Now(), s.updates.load(), s.env_steps.load());
    std::shared_ptr<v1::SampleBatch> round = s.prefetcher->Pop(absl::Milliseconds(200));
    if (round == nullptr) continue;
    if (error = s.Train(*round); !error.ok()) break;
  }
  s.prefetcher->Stop();
  s.history_stop.Notify();
  if (s.history_thread.joinable()) s.history_thread.join();
  {
    v1::TrainingStatus board;
    s.board->Fill(s.version.load(), &board);
    const double dt = std::max(1e-9, absl::ToDoubleSeconds(absl::Now() - last_log));
    write_metrics(board, Rates{(s.updates.load() - last_log_updates) / dt,
                               (s.env_steps.load() - last_log_steps) / dt});
  }
  RMARL_RETURN_IF_ERROR(error);
  RMARL_RETURN_IF_ERROR(s.Checkpoint());
  LearnerRunResult r;
  r.updates = s.updates.load();
  r.env_steps = s.env_steps.load();
  r.weights_version = s.version.load();
  r.finished = s.finished.load();
  log->info("learner {}: {} at {} updates, {} env steps, weights version {}; checkpoint in {}",
            s.run_id, r.finished ? "finished" : "stopped", r.updates, r.env_steps,
            r.weights_version, s.run_dir);
  return r;
}

}  // namespace rmarl::learner
