#include "learner/learner_server.h"

#include <ATen/Parallel.h>
#include <torch/torch.h>

#include <condition_variable>
#include <deque>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/synchronization/mutex.h"
#include "base/backoff.h"
#include "codec/columnar.h"
#include "config/config.h"
#include "base/atomic_max.h"
#include "base/file_util.h"
#include "base/logging.h"
#include "rpc/grpc_status.h"
#include "rpc/retry.h"
#include "base/status_macros.h"
#include "envs/scenario.h"
#include "grpcpp/security/server_credentials.h"
#include "grpcpp/server_builder.h"
#include "learner/batch.h"
#include "learner/multi_agent_ddpg.h"
#include "learner/service.h"
#include "replay/client.h"
#include "rmarl/v1/checkpoint.pb.h"

namespace rmarl::learner {
namespace {

constexpr char kStateFile[] = "learner_state.pb";
constexpr char kAlgorithmFile[] = "algorithm.ckpt";

}  // namespace

struct LearnerServer::State {
  LearnerServerOptions options;
  std::string replay_address, run_dir, run_id;
  v1::Schema schema;
  int num_agents = 0;
  int64_t batch_size = 0;
  std::unique_ptr<MultiAgentDdpg> algo;
  WeightBoard weights;
  std::unique_ptr<StatusBoard> board;
  std::unique_ptr<LearnerServiceImpl> service;
  std::unique_ptr<grpc::Server> server;
  std::unique_ptr<replay::ReplayClient> replay;
  int port = 0;
  bool resumed = false;
  absl::Time started = absl::Now();
  std::atomic<uint64_t> updates{0}, env_steps{0}, version{0};
  std::atomic<bool> finished{false};

  absl::Mutex info_mu;
  std::string last_checkpoint ABSL_GUARDED_BY(info_mu);
  struct Sample {
    absl::Time t;
    uint64_t updates, env_steps;
  };
  std::deque<Sample> rate_window ABSL_GUARDED_BY(info_mu);

  // Prefetch: round batches from the Sample stream.
  absl::Mutex queue_mu;
  std::deque<std::shared_ptr<v1::SampleBatch>> queue ABSL_GUARDED_BY(queue_mu);
  bool stopping ABSL_GUARDED_BY(queue_mu) = false;
  grpc::ClientContext* sample_context ABSL_GUARDED_BY(queue_mu) = nullptr;
  std::thread prefetcher;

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
    const std::string algo_path = run_dir + "/" + kAlgorithmFile;
    RMARL_RETURN_IF_ERROR(algo->Save(algo_path));
    v1::LearnerState state;
    state.set_run_id(run_id);
    state.set_weights_version(version.load());
    state.set_updates(updates.load());
    state.set_env_steps(env_steps.load());
    state.set_unix_time_ms(absl::ToUnixMillis(absl::Now()));
    state.set_algorithm_checkpoint(kAlgorithmFile);
    RMARL_RETURN_IF_ERROR(
        WriteFileAtomically(run_dir + "/" + kStateFile, state.SerializeAsString()));
    absl::MutexLock lock(&info_mu);
    last_checkpoint =
        absl::StrCat(algo_path, " at ", updates.load(), " updates (",
                     absl::FormatTime("%Y-%m-%dT%H:%M:%SZ", absl::Now(), absl::UTCTimeZone()), ")");
    return absl::OkStatus();
  }

  absl::Status Resume() {
    const std::string path = run_dir + "/" + kStateFile;
    if (!std::filesystem::exists(path)) return absl::OkStatus();
    std::ifstream in(path, std::ios::binary);
    v1::LearnerState state;
    if (!state.ParseFromIstream(&in)) {
      return absl::DataLossError(absl::StrCat(path, ": does not parse (corrupt); move it and ",
                                              kAlgorithmFile, " aside to start fresh"));
    }
    RMARL_RETURN_IF_ERROR(algo->Load(run_dir + "/" + state.algorithm_checkpoint()));
    run_id = state.run_id();
    updates = static_cast<uint64_t>(algo->updates());
    env_steps = state.env_steps();
    // Between two checkpoints the learner publishes at most this many versions (twice, for a
    // crash between writing the algorithm and the state file): start past all of them.
    const v1::LearnerConfig& l = options.config.learner();
    const uint64_t per_checkpoint =
        (l.checkpoint_every_updates() + l.publish_every_updates() - 1) / l.publish_every_updates();
    version = state.weights_version() + 2 * per_checkpoint;
    resumed = true;
    absl::MutexLock lock(&info_mu);
    last_checkpoint =
        absl::StrCat(run_dir, "/", kAlgorithmFile, " (resumed at ", updates.load(), " updates)");
    return absl::OkStatus();
  }

  void Prefetch() {
    auto stub = v1::ReplayService::NewStub(replay::MakeChannel(replay_address));
    Backoff backoff(absl::Milliseconds(50), absl::Seconds(2));
    auto log = GetLogger("learner");
    for (;;) {
      grpc::ClientContext context;
      {
        absl::MutexLock lock(&queue_mu);
        if (stopping) return;
        sample_context = &context;
      }
      // One round per call: gRPC's stream buffering would otherwise hold tens of rounds
      // that the rate limiter already counts as sampled, and the schedule would drift by as
      // many. With this the learner is at most three rounds ahead of its updates (the queue
      // of two and the call in flight); a call costs ~0.2 ms against a ~10 ms update.
      v1::SampleRequest request;
      request.set_batch_size(static_cast<int32_t>(num_agents * batch_size));
      request.set_num_batches(1);
      std::unique_ptr<grpc::ClientReader<v1::SampleBatch>> reader = stub->Sample(&context, request);
      auto batch = std::make_shared<v1::SampleBatch>();
      while (reader->Read(batch.get())) {
        backoff.Reset();
        AtomicMax<uint64_t>(&env_steps, batch->table_inserts());
        absl::MutexLock lock(&queue_mu);
        auto room = [this]() ABSL_SHARED_LOCKS_REQUIRED(queue_mu) {
          return stopping || queue.size() < 2;
        };
        queue_mu.Await(absl::Condition(&room));
        if (stopping) break;
        queue.push_back(std::move(batch));
        batch = std::make_shared<v1::SampleBatch>();
      }
      const grpc::Status status = reader->Finish();
      absl::MutexLock lock(&queue_mu);
      sample_context = nullptr;
      if (stopping) return;
      if (status.ok()) continue;  // The round was delivered: ask for the next.
      if (RetryFor(FromGrpcStatus(status).code()) == Retry::kNow) {
        continue;  // The limiter held a batch past its timeout (actors slow or away): again.
      }
      log->info("sample stream from {} ended: {}; reconnecting", replay_address,
                status.error_message());
      auto stopped = [this]() ABSL_SHARED_LOCKS_REQUIRED(queue_mu) { return stopping; };
      queue_mu.AwaitWithTimeout(absl::Condition(&stopped), backoff.Next());
    }
  }

  std::shared_ptr<v1::SampleBatch> Pop(absl::Duration timeout) {
    absl::MutexLock lock(&queue_mu);
    auto ready = [this]()
                     ABSL_SHARED_LOCKS_REQUIRED(queue_mu) { return stopping || !queue.empty(); };
    queue_mu.AwaitWithTimeout(absl::Condition(&ready), timeout);
    if (queue.empty()) return nullptr;
    std::shared_ptr<v1::SampleBatch> b = std::move(queue.front());
    queue.pop_front();
    return b;
  }

  void StopPrefetch() {
    {
      absl::MutexLock lock(&queue_mu);
      stopping = true;
      if (sample_context != nullptr) sample_context->TryCancel();
    }
    if (prefetcher.joinable()) prefetcher.join();
  }

  // Called about once a second by the training loop: the rates cover the last 10 s.
  void SampleRates() {
    absl::MutexLock lock(&info_mu);
    const absl::Time now = absl::Now();
    if (!rate_window.empty() && now - rate_window.back().t < absl::Seconds(1)) return;
    rate_window.push_back({now, updates.load(), env_steps.load()});
    while (rate_window.size() > 2 && now - rate_window[1].t >= absl::Seconds(10)) {
      rate_window.pop_front();
    }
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
    absl::MutexLock lock(&info_mu);
    s->set_last_checkpoint(last_checkpoint);
    if (rate_window.size() >= 2) {
      const Sample& a = rate_window.front();
      const Sample& b = rate_window.back();
      const double dt = std::max(1e-9, absl::ToDoubleSeconds(b.t - a.t));
      s->set_updates_per_s(static_cast<double>(b.updates - a.updates) / dt);
      s->set_env_steps_per_s(static_cast<double>(b.env_steps - a.env_steps) / dt);
    }
  }
};

LearnerServer::LearnerServer(std::unique_ptr<State> state) : s_(std::move(state)) {}

LearnerServer::~LearnerServer() {
  s_->StopPrefetch();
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
  s->board = std::make_unique<StatusBoard>(c, adversary, info.metric_names);

  // The replay server must hold this config's transitions.
  s->replay = std::make_unique<replay::ReplayClient>(s->replay_address);
  Backoff backoff(absl::Milliseconds(100), absl::Seconds(2));
  const absl::Time give_up = absl::Now() + options.startup_timeout;
  for (;;) {
    absl::StatusOr<v1::ReplayInfo> replay_info = s->replay->Info(absl::Seconds(2));
    if (replay_info.ok()) {
      if (absl::Status m = CheckSchema(s->schema, replay_info->schema(), "replay.schema");
          !m.ok()) {
        return absl::FailedPreconditionError(
            absl::StrCat("the replay server at ", s->replay_address,
                         " holds another scenario than this config: ", m.message()));
      }
      break;
    }
    if (absl::Now() > give_up || (options.stop != nullptr && options.stop->load())) {
      return absl::UnavailableError(
          absl::StrCat("replay server at ", s->replay_address,
                       " did not answer: ", replay_info.status().message()));
    }
    absl::SleepFor(backoff.Next());
  }

  RMARL_RETURN_IF_ERROR(s->Resume());
  RMARL_RETURN_IF_ERROR(WriteFileAtomically(s->run_dir + "/config.textproto", ConfigToText(c)));
  s->Publish();

  State* raw = s.get();
  s->service = std::make_unique<LearnerServiceImpl>(
      &s->weights, s->board.get(), [raw](v1::TrainingStatus* st) { raw->FillStatus(st); });
  grpc::ServerBuilder builder;
  builder.SetMaxReceiveMessageSize(64 << 20);
  builder.SetMaxSendMessageSize(-1);
  builder.AddListeningPort(options.listen, grpc::InsecureServerCredentials(), &s->port);
  builder.RegisterService(s->service.get());
  s->server = builder.BuildAndStart();
  if (s->server == nullptr || s->port == 0) {
    return absl::UnavailableError(absl::StrCat("--listen ", options.listen, ": cannot bind"));
  }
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
  const v1::ExperimentConfig& c = s.options.config;
  const uint64_t max_steps = static_cast<uint64_t>(c.learner().max_env_steps());
  const std::vector<ColumnSpec> specs = ColumnsOf(s.schema);
  s.prefetcher = std::thread([&s] { s.Prefetch(); });
  absl::Time last_log = absl::Now();
  uint64_t last_log_updates = s.updates.load(), last_log_steps = s.env_steps.load();
  absl::Status error;
  while (!(s.options.stop != nullptr && s.options.stop->load())) {
    if (s.env_steps.load() >= max_steps) {
      s.finished = true;
      break;
    }
    if (absl::Now() - last_log >= s.options.log_every) {
      v1::TrainingStatus st;
      s.board->Fill(s.version.load(), &st);
      const double dt = absl::ToDoubleSeconds(absl::Now() - last_log);
      std::string line = absl::StrFormat(
          "%d updates | %d/%d env steps | %.1f upd/s | %.0f steps/s | version %d | actors %d "
          "live of %d",
          s.updates.load(), s.env_steps.load(), max_steps,
          (s.updates.load() - last_log_updates) / dt, (s.env_steps.load() - last_log_steps) / dt,
          s.version.load(), st.live_actors(), st.actors_size());
      for (const v1::TeamStatus& t : st.teams()) {
        absl::StrAppendFormat(&line, " | %s true %.2f noisy %.2f", t.team(), t.mean_true_return(),
                              t.mean_noisy_return());
      }
      log->info("{}", line);
      last_log = absl::Now();
      last_log_updates = s.updates.load();
      last_log_steps = s.env_steps.load();
    }
    s.SampleRates();
    std::shared_ptr<v1::SampleBatch> round = s.Pop(absl::Milliseconds(200));
    if (round == nullptr) continue;
    if (absl::Status m = CheckSchema(s.schema, round->schema(), "sample.schema"); !m.ok()) {
      error =
          absl::DataLossError(absl::StrCat("replay sent a batch of another schema: ", m.message()));
      break;
    }
    const std::vector<const v1::Tensor*> tensors = TensorsOf(round->columns());
    const int64_t rows = s.num_agents * s.batch_size;
    bool sizes_ok = tensors.size() == specs.size();
    for (size_t col = 0; sizes_ok && col < specs.size(); ++col) {
      sizes_ok =
          tensors[col]->data().size() == static_cast<size_t>(rows) * specs[col].width * sizeof(float);
    }
    if (!sizes_ok) {
      error = absl::DataLossError(
          absl::StrCat("replay sent a batch whose columns are not ", rows, " rows of this schema"));
      break;
    }
    std::vector<Batch> batches;
    for (int k = 0; k < s.num_agents; ++k) {  // Agent k learns from rows [k B, (k+1) B).
      std::vector<float*> columns;
      for (size_t col = 0; col < specs.size(); ++col) {
        columns.push_back(
            const_cast<float*>(reinterpret_cast<const float*>(tensors[col]->data().data())) +
                          k * s.batch_size * specs[col].width);
      }
      batches.push_back(BatchFromColumns(specs, s.batch_size, columns));
    }
    s.algo->Update(batches);
    const uint64_t u = ++s.updates;
    if (u % static_cast<uint64_t>(c.learner().publish_every_updates()) == 0) s.Publish();
    if (u % static_cast<uint64_t>(c.learner().checkpoint_every_updates()) == 0) {
      if (absl::Status cs = s.Checkpoint(); !cs.ok()) {
        log->error("checkpoint failed (training goes on): {}", cs.ToString());
      }
    }
  }
  s.StopPrefetch();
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
