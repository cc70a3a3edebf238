#include "learner/learner_server.h"

#include <filesystem>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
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
#include "learner/learner_service.h"
#include "learner/multi_agent_ddpg.h"
#include "learner/progress_meter.h"
#include "learner/round_prefetcher.h"
#include "replay/client.h"

namespace rmarl::learner {

// The wiring: each concern lives in its own class (RoundPrefetcher, Checkpointer,
// ProgressMeter, WeightBoard, StatusBoard, LearnerServiceImpl); State holds them and the
// counters they share.
struct LearnerServer::State {
  LearnerServerOptions options;
  std::string replay_address, run_dir, run_id;
  v1::Schema schema;
  std::vector<ColumnSpec> specs;
  int num_agents = 0;
  int64_t batch_size = 0;
  std::unique_ptr<MultiAgentDdpg> algo;
  std::unique_ptr<Checkpointer> checkpointer;
  ProgressMeter meter;
  WeightBoard weights;
  std::unique_ptr<StatusBoard> board;
  std::unique_ptr<LearnerServiceImpl> service;
  std::unique_ptr<grpc::Server> server;
  std::unique_ptr<replay::ReplayClient> replay;
  std::unique_ptr<RoundPrefetcher> prefetcher;
  int port = 0;
  bool resumed = false;
  absl::Time started = absl::Now();
  std::atomic<uint64_t> updates{0}, env_steps{0}, version{0};
  std::atomic<bool> finished{false};

  bool stop_requested() const { return options.stop != nullptr && options.stop->load(); }

  void Publish() {
    auto w = std::make_shared<v1::Weights>();
    w->set_version(version.load() + 1);
    algo->ExportPolicies(w->mutable_tensors());
    w->set_created_unix_ms(absl::ToUnixMillis(absl::Now()));
    w->set_published_unix_us(absl::ToUnixMicros(absl::Now()));
    version = w->version();
    weights.Publish(std::move(w));
  }

  absl::Status Checkpoint() {
    return checkpointer->Save({run_id, version.load(), updates.load(), env_steps.load()});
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
    service = std::make_unique<LearnerServiceImpl>(
        &weights, board.get(), [this](v1::TrainingStatus* st) { FillStatus(st); });
    grpc::ServerBuilder builder;
    builder.SetMaxReceiveMessageSize(64 << 20);
    builder.SetMaxSendMessageSize(-1);
    builder.AddListeningPort(options.listen, grpc::InsecureServerCredentials(), &port);
    builder.RegisterService(service.get());
    server = builder.BuildAndStart();
    if (server == nullptr || port == 0) {
      return absl::UnavailableError(absl::StrCat("--listen ", options.listen, ": cannot bind"));
    }
    return absl::OkStatus();
  }

  // One update from a sampled round; DataLoss when the replay sent something else.
  absl::Status Train(const v1::SampleBatch& round) {
    if (absl::Status m = CheckSchema(schema, round.schema(), "sample.schema"); !m.ok()) {
      return absl::DataLossError(
          absl::StrCat("replay sent a batch of another schema: ", m.message()));
    }
    absl::StatusOr<std::vector<Batch>> batches =
        SplitRound(specs, round.columns(), num_agents, batch_size);
    if (!batches.ok()) {
      return absl::DataLossError(absl::StrCat("replay sent a round that is not ", num_agents,
                                              " x ", batch_size, " rows of this schema: ",
                                              batches.status().message()));
    }
    algo->Update(*batches);
    const uint64_t u = ++updates;
    const v1::LearnerConfig& l = options.config.learner();
    if (u % static_cast<uint64_t>(l.publish_every_updates()) == 0) Publish();
    if (u % static_cast<uint64_t>(l.checkpoint_every_updates()) == 0) {
      if (absl::Status cs = Checkpoint(); !cs.ok()) {
        GetLogger("learner")->error("checkpoint failed (training goes on): {}", cs.ToString());
      }
    }
    return absl::OkStatus();
  }

  void FillStatus(v1::TrainingStatus* s) {
    s->set_run_id(run_id);
    *s->mutable_config() = options.config;
    s->set_uptime_ms(absl::ToInt64Milliseconds(absl::Now() - started));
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
    if (std::optional<Rates> r = meter.rates(); r.has_value()) {
      s->set_updates_per_s(r->updates_per_s);
      s->set_env_steps_per_s(r->env_steps_per_s);
    }
  }
};

LearnerServer::LearnerServer(std::unique_ptr<State> state) : s_(std::move(state)) {}

LearnerServer::~LearnerServer() {
  if (s_->prefetcher) s_->prefetcher->Stop();
  s_->weights.Close();
  if (s_->server) s_->server->Shutdown(absl::ToChronoTime(absl::Now() + absl::Seconds(2)));
}

int LearnerServer::port() const { return s_->port; }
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
  std::error_code ec;
  std::filesystem::create_directories(s->run_dir, ec);
  if (ec) return absl::InternalError(absl::StrCat("--run_dir ", s->run_dir, ": ", ec.message()));

  RMARL_ASSIGN_OR_RETURN(std::unique_ptr<envs::Scenario> scenario,
                         envs::CreateScenario(c.env().scenario()));
  const envs::ScenarioInfo& info = scenario->info();
  s->schema = SchemaOf(info);
  s->specs = ColumnsOf(s->schema);
  s->num_agents = info.num_agents();
  s->batch_size = c.algorithm().batch_size();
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
  s->replay = std::make_unique<replay::ReplayClient>(s->replay_address);
  RMARL_RETURN_IF_ERROR(s->WaitForReplay());
  RMARL_RETURN_IF_ERROR(s->Resume());
  RMARL_RETURN_IF_ERROR(WriteFileAtomically(s->run_dir + "/config.textproto", ConfigToText(c)));
  s->Publish();
  RMARL_RETURN_IF_ERROR(s->Serve());
  GetLogger("learner")->info(
      "learner {} serving on port {} (replay {}, run dir {}, {}weights version {})", s->run_id,
      s->port, s->replay_address, s->run_dir,
      s->resumed ? absl::StrCat("resumed at ", s->updates.load(), " updates, ") : "",
      s->version.load());
  return std::unique_ptr<LearnerServer>(new LearnerServer(std::move(s)));
}

absl::StatusOr<LearnerRunResult> LearnerServer::Run() {
  State& s = *s_;
  auto log = GetLogger("learner");
  const uint64_t max_steps = static_cast<uint64_t>(s.options.config.learner().max_env_steps());
  s.prefetcher = std::make_unique<RoundPrefetcher>(
      RoundPrefetcherOptions{s.replay_address, s.num_agents * s.batch_size},
      [&s](uint64_t inserts) { AtomicMax<uint64_t>(&s.env_steps, inserts); });
  s.prefetcher->Start();
  absl::Time last_log = absl::Now();
  uint64_t last_log_updates = s.updates.load(), last_log_steps = s.env_steps.load();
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
