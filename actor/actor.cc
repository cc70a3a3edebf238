#include "actor/actor.h"

#include <cstring>
#include <memory>
#include <vector>

#include "absl/random/random.h"
#include "absl/strings/str_cat.h"
#include "actor/actor_metrics.h"
#include "actor/episode_reporter.h"
#include "actor/game_batch.h"
#include "actor/policy.h"
#include "actor/weight_subscriber.h"
#include "base/backoff.h"
#include "base/file_util.h"
#include "codec/chunk_builder.h"
#include "codec/columnar.h"
#include "config/config.h"
#include "base/logging.h"
#include "base/status_macros.h"
#include "base/rng.h"
#include "envs/vector_env.h"
#include "obs/http_server.h"
#include "replay/client.h"
#include "rpc/http_security.h"

namespace rmarl::actor {
namespace {

int64_t NowMicros() { return absl::ToUnixMicros(absl::Now()); }

// The replay server's schema, waiting (with backoff) for it to answer.
absl::StatusOr<v1::Schema> ServerSchema(const ActorOptions& o) {
  replay::ReplayClient client(o.replay_address, RpcOptionsFor(o.config.limits(), o.security));
  Backoff backoff(absl::Milliseconds(100), absl::Seconds(2));
  const absl::Time give_up = absl::Now() + o.startup_timeout;
  for (;;) {
    absl::StatusOr<v1::ReplayInfo> info = client.Info(absl::Seconds(2));
    if (info.ok()) return info->schema();
    if (absl::Now() > give_up || (o.stop != nullptr && o.stop->load())) {
      return absl::UnavailableError(
          absl::StrCat("replay server at ", o.replay_address, " did not answer within ",
                       absl::FormatDuration(o.startup_timeout), ": ", info.status().message()));
    }
    absl::SleepFor(backoff.Next());
  }
}

// The loop's four parts: Create (env, schema check against the server, policy, writer,
// weight subscriber, reporter), Step (one batched step of every game into the chunk, finished
// episodes to the reporter), WriteChunk (a full chunk to the writer, swapping weights while
// the replay server applies back-pressure) and Finish (flush, counters).
class ActorLoop {
 public:
  static absl::StatusOr<std::unique_ptr<ActorLoop>> Create(const ActorOptions& o);
  absl::StatusOr<ActorResult> Run();

 private:
  ActorLoop(const ActorOptions& o, int k, uint64_t seed, std::unique_ptr<GameBatch> games);

  bool stopping() const { return o_.stop != nullptr && o_.stop->load(); }
  absl::Status Init();
  absl::Status StartHttp();
  void TakeFirstWeights();
  void Swap(const std::shared_ptr<const v1::Weights>& w, bool measure);
  absl::Status Step();
  void ReportEpisodes();
  absl::Status WriteChunk();
  absl::StatusOr<ActorResult> Finish(absl::Status status);

  const ActorOptions& o_;
  const int k_;  // Games per actor.
  const uint64_t seed_;
  const uint64_t incarnation_;
  std::unique_ptr<GameBatch> vec_;
  const envs::ScenarioInfo& info_;
  const v1::Schema schema_;
  const int n_;  // Agents.
  std::shared_ptr<spdlog::logger> log_ = GetLogger("actor");
  std::unique_ptr<Policy> policy_;
  std::unique_ptr<Writer> writer_;
  std::unique_ptr<WeightSubscriber> weights_;
  std::unique_ptr<EpisodeReporter> reporter_;
  ChunkBuilder chunk_;
  int64_t steps_per_chunk_ = 1;
  bool game_error_ = false;
  absl::Time run_start_;  // Step failed on the games' output (not on the network).
  std::vector<std::vector<float>> obs_, actions_;
  std::vector<float> done_, time_limit_;
  absl::Time last_backpressure_log_ = absl::InfinitePast();
  bool lost_on_stop_ = false;  // A chunk could not be queued within the flush bound at stop.
  absl::Time stop_deadline_ = absl::InfiniteFuture();
  // What the stop does (the chunk in hand, the last partial one, the flush) shares one bound:
  // flush_timeout from the first of them.
  absl::Time StopDeadline() {
    if (stop_deadline_ == absl::InfiniteFuture()) stop_deadline_ = absl::Now() + o_.flush_timeout;
    return stop_deadline_;
  }
  ActorResult r_;
  ActorCounters counters_;  // r_'s figures for the HTTP threads, and the histograms.
  std::unique_ptr<Authorizer> http_auth_;
  std::unique_ptr<obs::HttpServer> http_;  // Last: stopped before anything it reads goes.
};

ActorLoop::ActorLoop(const ActorOptions& o, int k, uint64_t seed,
                     std::unique_ptr<GameBatch> vec)
    : o_(o),
      k_(k),
      seed_(seed),
      incarnation_(absl::Uniform<uint64_t>(absl::BitGen(), 1, ~uint64_t{0})),
      vec_(std::move(vec)),
      info_(vec_->info()),
      schema_(*SchemaFor(o.config)),
      n_(info_.num_agents()),
      chunk_(schema_, k),
      obs_(n_),
      done_(k),
      time_limit_(k) {}

absl::StatusOr<std::unique_ptr<ActorLoop>> ActorLoop::Create(const ActorOptions& o) {
  const v1::ExperimentConfig& c = o.config;
  // Before anything connects: a token goes only over TLS or to loopback.
  RMARL_RETURN_IF_ERROR(CheckTokenTransport(o.replay_address, o.security));
  RMARL_RETURN_IF_ERROR(CheckTokenTransport(o.learner_address, o.security));
  const int k = o.num_envs > 0 ? o.num_envs : c.actors().envs_per_actor();
  const uint64_t seed = o.seed != 0 ? o.seed : DeriveSeed(c.seed(), 1000 + o.actor_id);
  std::unique_ptr<GameBatch> vec;
  if (o.make_games) {
    RMARL_ASSIGN_OR_RETURN(vec, o.make_games(k, seed));
  } else if (IsExternalGame(c)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "env.scenario: '", c.env().scenario(),
        "' is an external game (env.external): its actors are Python ones (rmarl.Actor)"));
  } else {
    RMARL_ASSIGN_OR_RETURN(std::unique_ptr<envs::VectorEnv> built,
                           envs::VectorEnv::Create(c.env().scenario(), k, seed, EnvOptionsFor(c)));
    vec = WrapVectorEnv(std::move(built));
  }
  // The games' shape must be the config's (an external game's spaces against env.external).
  RMARL_ASSIGN_OR_RETURN(const v1::Schema want, SchemaFor(c));
  if (vec->num_envs() != k) {
    return absl::InternalError(absl::StrCat("the games: ", vec->num_envs(), " games for --envs ", k));
  }
  v1::Schema got = SchemaOf(vec->info());
  for (int i = 0; i < got.agents_size() && i < want.agents_size(); ++i) {
    got.mutable_agents(i)->set_action_space(want.agents(i).action_space());
  }
  RMARL_RETURN_IF_ERROR(CheckSchema(want, got, "games"));
  std::unique_ptr<ActorLoop> loop(new ActorLoop(o, k, seed, std::move(vec)));
  RMARL_RETURN_IF_ERROR(loop->Init());
  return loop;
}

absl::Status ActorLoop::Init() {
  const v1::ExperimentConfig& c = o_.config;
  steps_per_chunk_ = std::max<int64_t>(1, c.actors().chunk_transitions() / k_);
  if (steps_per_chunk_ * k_ > c.replay().max_chunk_transitions()) {
    return absl::InvalidArgumentError(
        absl::StrCat("--envs: ", k_, " envs per step exceed replay.max_chunk_transitions ",
                     c.replay().max_chunk_transitions()));
  }
  RMARL_ASSIGN_OR_RETURN(v1::Schema server_schema, ServerSchema(o_));
  if (absl::Status s = CheckSchema(server_schema, schema_, "config.env (scenario schema)");
      !s.ok()) {
    return absl::FailedPreconditionError(absl::StrCat(
        "this actor's config does not match the replay server at ", o_.replay_address, ": ",
        s.message(), " (the server holds ", server_schema.scenario(), ")"));
  }
  PolicyOptions policy_options;
  for (const envs::AgentInfo& a : info_.agents) {
    policy_options.obs_dims.push_back(a.obs_dim);
    policy_options.action_parts.push_back(a.part_dims());
  }
  for (const v1::AgentSchema& a : schema_.agents()) {
    policy_options.continuous.push_back(a.action_space() == v1::CONTINUOUS);
  }
  policy_options.noise_scale = c.algorithm().exploration().noise_scale();
  policy_options.hidden = c.algorithm().hidden_units();
  policy_options.glorot_init = c.algorithm().preset() != "robust-marl-pytorch";
  policy_options.seed = seed_;
  policy_ = std::make_unique<Policy>(policy_options);

  const RpcOptions rpc = RpcOptionsFor(c.limits(), o_.security);
  WriterOptions writer_options;
  writer_options.rpc = rpc;
  writer_options.address = o_.replay_address;
  writer_options.actor_id = o_.actor_id;
  writer_options.incarnation = incarnation_;
  writer_options.max_unacked_chunks = c.actors().max_unacked_chunks();
  writer_options.ack_timeout =
      std::max(absl::Seconds(30), 3 * absl::Milliseconds(c.replay().rate_limiter().timeout_ms()));
  writer_ = std::make_unique<Writer>(writer_options);
  weights_ = std::make_unique<WeightSubscriber>(o_.learner_address, o_.actor_id,
                                                absl::Minutes(30), rpc);
  reporter_ = std::make_unique<EpisodeReporter>(
      o_.learner_address, o_.actor_id, incarnation_, absl::Seconds(1), 10'000,
      static_cast<size_t>(std::max(1, c.limits().max_episodes_per_report())), rpc);
  if (!o_.http_listen.empty()) RMARL_RETURN_IF_ERROR(StartHttp());
  TakeFirstWeights();
  log_->info("actor {} (incarnation {:x}): {} x {} on replay {} / learner {}, policy version {}",
             o_.actor_id, incarnation_, k_, info_.name, o_.replay_address, o_.learner_address,
             policy_->version());
  return absl::OkStatus();
}

absl::Status ActorLoop::StartHttp() {
  const v1::SecurityConfig& sec = o_.config.security();
  // An actor holds no tokens file as a rule: off loopback HttpServerOptionsFor refuses to
  // serve unless the monitor role is checkable (tokens_file, or client certificates against
  // tls_ca) or allow_unauthenticated says otherwise.
  RMARL_ASSIGN_OR_RETURN(http_auth_, Authorizer::Create(sec));
  RMARL_ASSIGN_OR_RETURN(obs::HttpServerOptions http,
                         HttpServerOptionsFor(sec, o_.http_listen, "--http_listen",
                                              http_auth_.get()));
  std::map<std::string, obs::HttpHandler> routes;
  routes["/metrics"] = [this](const obs::HttpRequestInfo& request) {
    ActorSnapshot snap;
    snap.actor_id = o_.actor_id;
    snap.num_envs = k_;
    snap.writer = writer_->stats();
    snap.latest_version = weights_->latest_version();
    snap.weights_connected = weights_->connected();
    return obs::HttpResponse{200, obs::Exposition::kContentType,
                             ActorMetricsText(counters_, snap) +
                                 obs::HttpServerMetricsText(request.server)};
  };
  RMARL_ASSIGN_OR_RETURN(http_, obs::HttpServer::Start(http, std::move(routes)));
  log_->info("actor {}: /metrics on {}://{}/metrics (port {})", o_.actor_id,
             http_->tls() ? "https" : "http", o_.http_listen, http_->port());
  if (!o_.http_port_file.empty()) {
    RMARL_RETURN_IF_ERROR(
        WriteFileAtomically(o_.http_port_file, absl::StrCat(http_->port(), "\n")));
  }
  return absl::OkStatus();
}

void ActorLoop::TakeFirstWeights() {
  if (weights_->WaitForFirst(o_.first_weights_wait)) {
    // Latency is measured for swaps while running, not for the weights found at start-up.
    Swap(weights_->Newer(0), /*measure=*/false);
    return;
  }
  log_->warn(
      "actor {}: no weights from the learner at {} within {}; acting with initial weights "
      "(version 0) until they come",
      o_.actor_id, o_.learner_address, absl::FormatDuration(o_.first_weights_wait));
}

void ActorLoop::Swap(const std::shared_ptr<const v1::Weights>& w, bool measure) {
  if (w->version() <= policy_->version()) return;  // Versions never go backwards.
  if (absl::Status s = policy_->Load(*w); !s.ok()) {
    log_->error("actor {}: keeping version {}: {}", o_.actor_id, policy_->version(),
                std::string(s.message()));
    return;
  }
  ++r_.weight_swaps;
  counters_.weight_swaps = r_.weight_swaps;
  counters_.policy_version = policy_->version();
  if (measure && w->published_unix_us() > 0) {
    const int64_t latency = NowMicros() - w->published_unix_us();
    reporter_->AddSwapLatency(latency);
    if (latency > 100'000) {
      log_->debug("actor {}: version {} swapped {} ms after its publication", o_.actor_id,
                  w->version(), latency / 1000);
    }
  }
}

absl::Status ActorLoop::Step() {
  const absl::Time start = absl::Now();
  std::vector<absl::Span<const float>> obs_spans;
  for (int i = 0; i < n_; ++i) {
    obs_[i].assign(vec_->obs(i).begin(), vec_->obs(i).end());
    obs_spans.emplace_back(obs_[i]);
  }
  const v1::ExplorationConfig& x = o_.config.algorithm().exploration();
  policy_->set_noise_scale(ExplorationSigma(x, static_cast<int64_t>(r_.env_steps)));
  policy_->Act(obs_spans, k_, &actions_);
  std::vector<absl::Span<const float>> action_spans(actions_.begin(), actions_.end());
  RMARL_RETURN_IF_ERROR(vec_->Step(action_spans));
  counters_.step_seconds.Observe(absl::ToDoubleSeconds(absl::Now() - start));
  // The oracle diagnostic stores the true reward (algorithm.oracle_true_reward, of the teams
  // algorithm.oracle_team names).
  StepColumns step(n_);
  for (int i = 0; i < n_; ++i) {
    const bool oracle = StoresTrueReward(o_.config.algorithm(), vec_->info().agents[i].adversary);
    step.obs[i] = obs_[i].data();
    const absl::Span<const float> played = vec_->played(i);
    step.action[i] = played.empty() ? actions_[i].data() : played.data();
    step.reward[i] = (oracle ? vec_->rewards(i) : vec_->noisy_rewards(i)).data();
    step.next_obs[i] = vec_->next_obs(i).data();
  }
  for (int e = 0; e < k_; ++e) {
    done_[e] = vec_->dones()[e];
    time_limit_[e] = vec_->time_limits()[e];
  }
  step.done = done_.data();
  step.time_limit = time_limit_.data();
  chunk_.AppendStep(step);
  r_.env_steps += k_;
  ReportEpisodes();
  return absl::OkStatus();
}

void ActorLoop::ReportEpisodes() {
  for (const envs::EpisodeSummary& e : vec_->TakeFinishedEpisodes()) {
    v1::EpisodeSummary s;
    s.set_policy_version(policy_->version());
    s.set_steps(e.steps);
    for (double x : e.true_return) s.add_true_return(x);
    for (double x : e.noisy_return) s.add_noisy_return(x);
    for (size_t m = 0; m < e.metrics.size(); ++m) {
      (*s.mutable_metrics())[info_.metric_names[m]] = e.metrics[m];
    }
    reporter_->Add(std::move(s));
    ++r_.episodes;
  }
  reporter_->SetProgress(r_.env_steps, policy_->version());
  counters_.env_steps = r_.env_steps;
  counters_.episodes = r_.episodes;
}

absl::Status ActorLoop::WriteChunk() {
  counters_.chunk_transitions.Observe(static_cast<double>(chunk_.rows()));
  v1::TransitionChunk ch = chunk_.Take(policy_->version());
  for (bool waited = false;; waited = true) {
    absl::Status s = writer_->Write(&ch, absl::Now() + absl::Milliseconds(2));
    if (s.ok() || !absl::IsDeadlineExceeded(s)) return s;
    if (!waited) ++counters_.backpressure_waits;
    if (stopping()) {
      // The chunk in hand gets the flush's bound, as the last partial one does in Finish:
      // dropping it would lose transitions already counted as made.
      if (!writer_->Write(&ch, StopDeadline()).ok()) lost_on_stop_ = true;
      return absl::CancelledError("stopping");
    }
    // Waiting for the replay server is between steps too: take new weights now.
    if (std::shared_ptr<const v1::Weights> w = weights_->Newer(policy_->version())) {
      Swap(w, /*measure=*/true);
    }
    if (absl::Now() - last_backpressure_log_ > absl::Seconds(10)) {
      log_->info("actor {}: waiting for the replay server ({})", o_.actor_id,
                 std::string(s.message()));
      last_backpressure_log_ = absl::Now();
    }
  }
}

absl::StatusOr<ActorResult> ActorLoop::Run() {
  run_start_ = absl::Now();
  absl::Status status;
  while (!stopping() &&
         (o_.max_env_steps == 0 || static_cast<int64_t>(r_.env_steps) < o_.max_env_steps)) {
    if (weights_->Newer(policy_->version()) != nullptr) {
      // Every chunk holds transitions of one version: close the current one first. Writing it
      // may wait for the replay server, and swap meanwhile: ask again after.
      if (chunk_.rows() > 0) {
        if (status = WriteChunk(); !status.ok()) break;
      }
      if (std::shared_ptr<const v1::Weights> w = weights_->Newer(policy_->version())) {
        Swap(w, /*measure=*/true);
      }
    }
    if (status = Step(); !status.ok()) {
      // A game's bad output: nothing of that step was stored; what was is flushed below.
      game_error_ = true;
      break;
    }
    if (chunk_.rows() >= steps_per_chunk_ * k_) {
      if (status = WriteChunk(); !status.ok()) break;
    }
  }
  return Finish(status);
}

absl::StatusOr<ActorResult> ActorLoop::Finish(absl::Status status) {
  if (!status.ok() && !absl::IsCancelled(status) && !game_error_) return status;
  if (chunk_.rows() > 0) {
    v1::TransitionChunk last = chunk_.Take(policy_->version());
    if (!writer_->Write(&last, StopDeadline()).ok()) lost_on_stop_ = true;
  }
  const absl::Status flushed = writer_->Flush(StopDeadline());
  r_.flushed = flushed.ok() && !lost_on_stop_;
  if (!flushed.ok()) {
    log_->warn("actor {}: on exit: {}", o_.actor_id, std::string(flushed.message()));
  }
  r_.writer = writer_->stats();
  r_.policy_version = policy_->version();
  r_.loop_seconds = absl::ToDoubleSeconds(absl::Now() - run_start_);
  if (game_error_) return status;  // After the flush: the steps before it are kept.
  if (!flushed.ok() && !absl::IsDeadlineExceeded(flushed)) return flushed;
  return r_;
}

}  // namespace

absl::StatusOr<ActorResult> RunActor(const ActorOptions& o) {
  RMARL_ASSIGN_OR_RETURN(std::unique_ptr<ActorLoop> loop, ActorLoop::Create(o));
  return loop->Run();
}

}  // namespace rmarl::actor
