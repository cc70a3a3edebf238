#include "replay/server.h"

#include <filesystem>
#include <map>

#include "absl/strings/str_cat.h"
#include "codec/columnar.h"
#include "config/config.h"
#include "base/file_util.h"
#include "base/logging.h"
#include "base/status_macros.h"
#include "grpcpp/security/server_credentials.h"
#include "grpcpp/server_builder.h"
#include "replay/checkpoint.h"
#include "replay/metrics.h"
#include "rpc/channel.h"
#include "rpc/http_security.h"

namespace rmarl::replay {

absl::StatusOr<TableOptions> TableOptionsFromConfig(const v1::ExperimentConfig& config) {
  TableOptions t;
  RMARL_ASSIGN_OR_RETURN(t.schema, SchemaFor(config));
  t.capacity = config.replay().capacity();
  t.max_chunk_transitions = config.replay().max_chunk_transitions();
  t.max_sequence_gap = config.limits().max_sequence_gap();
  t.max_actors = config.limits().max_replay_actors();
  t.actor_expiry = absl::Seconds(config.limits().replay_actor_expiry_s());
  const v1::RateLimiterConfig limiter = EffectiveRateLimiter(config);
  t.rate_limiter.samples_per_insert = limiter.samples_per_insert();
  t.rate_limiter.min_size_to_sample = limiter.min_size_to_sample();
  t.rate_limiter.error_buffer = limiter.error_buffer();
  t.seed = config.seed();
  // Also checked by the config loader; repeated for configs built in code.
  if (!v1::ReplaySampler_IsValid(config.replay().sampler())) {
    return absl::InvalidArgumentError(
        absl::StrCat("replay.sampler: must be SAMPLER_UNIFORM or SAMPLER_PRIORITIZED, got ",
                     static_cast<int>(config.replay().sampler())));
  }
  if (config.replay().sampler() == v1::SAMPLER_PRIORITIZED) {
    const double exponent = config.replay().priority_exponent();
    if (!(exponent > 0 && exponent <= 1)) {
      return absl::InvalidArgumentError(
          absl::StrCat("replay.priority_exponent: must be in (0, 1] with replay.sampler = "
                       "SAMPLER_PRIORITIZED, got ",
                       exponent));
    }
    t.make_sampler = [exponent](int64_t capacity) -> std::unique_ptr<Sampler> {
      return std::make_unique<PrioritizedSampler>(capacity, exponent);
    };
  }
  RMARL_RETURN_IF_ERROR(t.Validate());
  return t;
}

absl::StatusOr<std::unique_ptr<ReplayServer>> ReplayServer::Start(
    const ReplayServerOptions& options) {
  auto server = std::unique_ptr<ReplayServer>(new ReplayServer());
  server->dir_ = options.checkpoint_dir.empty()
                     ? absl::StrCat(options.config.checkpoint().dir(), "/replay")
                     : options.checkpoint_dir;
  RMARL_ASSIGN_OR_RETURN(TableOptions table_options, TableOptionsFromConfig(options.config));
  RMARL_ASSIGN_OR_RETURN(server->table_, Table::Create(table_options));
  server->checkpoint_hook_ = options.checkpoint_hook;
  RMARL_RETURN_IF_ERROR(server->Restore(options.fresh));
  ReplayServer* self = server.get();
  RMARL_ASSIGN_OR_RETURN(std::shared_ptr<grpc::ServerCredentials> credentials,
                         ServerCredentialsFor(options.config.security(), options.listen));
  RMARL_ASSIGN_OR_RETURN(server->auth_, Authorizer::Create(options.config.security()));
  server->service_ = std::make_unique<ReplayServiceImpl>(
      server->table_.get(), absl::Milliseconds(options.config.replay().rate_limiter().timeout_ms()),
      [self] { return self->Checkpoint(); },
      [self](v1::ReplayInfo* info) {
        absl::MutexLock lock(&self->info_mu_);
        *info->mutable_last_checkpoint() = self->last_checkpoint_;
        info->set_uptime_ms(absl::ToInt64Milliseconds(absl::Now() - self->started_));
        info->set_restored(self->restored_);
      },
      ServiceLimits::FromConfig(options.config.limits()), server->auth_.get());
  const int64_t chunk_bytes =
      options.config.replay().max_chunk_transitions() * BytesPerTransition(table_options.schema);
  if (chunk_bytes + (1 << 20) > options.config.limits().max_message_bytes()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "replay.max_chunk_transitions: a chunk of ", chunk_bytes, " bytes does not fit in ",
        "limits.max_message_bytes (", options.config.limits().max_message_bytes(), ")"));
  }
  grpc::ServerBuilder builder;
  builder.AddListeningPort(options.listen, credentials, &server->port_);
  ConfigureServer(RpcOptionsFor(options.config.limits()), &builder);
  builder.RegisterService(server->service_.get());
  server->server_ = builder.BuildAndStart();
  if (server->server_ == nullptr || server->port_ == 0) {
    return absl::UnavailableError(
        absl::StrCat("--listen: cannot listen on '", options.listen, "'"));
  }
  if (!options.http_listen.empty()) {
    RMARL_ASSIGN_OR_RETURN(obs::HttpServerOptions http,
                           HttpServerOptionsFor(options.config.security(), options.http_listen,
                                                "--http_listen", server->auth_.get()));
    std::map<std::string, obs::HttpHandler> routes;
    routes["/metrics"] = [self](const obs::HttpRequestInfo& request) {
      v1::ReplayInfo info;
      self->table_->FillInfo(&info);
      {
        absl::MutexLock lock(&self->info_mu_);
        *info.mutable_last_checkpoint() = self->last_checkpoint_;
      }
      info.set_uptime_ms(absl::ToInt64Milliseconds(absl::Now() - self->started_));
      info.set_unauthenticated_calls(self->auth_->unauthenticated());
      info.set_permission_denied_calls(self->auth_->permission_denied());
      return obs::HttpResponse{200, obs::Exposition::kContentType,
                               ReplayMetricsText(info, *self->service_) +
                                   obs::HttpServerMetricsText(request.server)};
    };
    RMARL_ASSIGN_OR_RETURN(server->http_, obs::HttpServer::Start(http, std::move(routes)));
    GetLogger("replay")->info("/metrics on {}://{}/metrics (port {})", server->http_->tls() ? "https" : "http",
                              options.http_listen, server->http_->port());
  }
  server->serving_ = true;
  const int64_t interval = options.config.replay().checkpoint_interval_s();
  if (interval > 0) {
    server->checkpointer_ =
        std::thread([self, interval] { self->CheckpointLoop(absl::Seconds(interval)); });
  }
  GetLogger("replay")->info("serving {} (capacity {}, {} bytes per transition) on port {}{}; {}",
                            table_options.schema.scenario(), table_options.capacity,
                            BytesPerTransition(table_options.schema), server->port_,
                            server->restored_ ? ", restored from checkpoint" : "",
                            SecuritySummary(options.config.security()));
  return server;
}

absl::Status ReplayServer::Restore(bool fresh) {
  const std::string path = absl::StrCat(dir_, "/", kCheckpointFile);
  std::error_code ec;
  const bool exists = std::filesystem::exists(path, ec);
  if (ec) {  // EIO, EACCES...: starting empty would overwrite a good checkpoint later.
    return absl::InternalError(absl::StrCat("checkpoint ", path, ": cannot stat (", ec.message(),
                                            "); refusing to start empty"));
  }
  if (!exists) return absl::OkStatus();
  if (fresh) {
    const std::string aside = absl::StrCat(path, ".discarded-", absl::ToUnixMillis(absl::Now()));
    std::filesystem::rename(path, aside, ec);
    if (ec)
      return absl::InternalError(absl::StrCat("--fresh: cannot move ", path, ": ", ec.message()));
    // The move must be durable before anything new is written under the old name: else a
    // crash could bring the discarded checkpoint back.
    RMARL_RETURN_IF_ERROR(SyncDirectory(dir_));
    GetLogger("replay")->warn("--fresh: starting empty; the old checkpoint is kept as {}", aside);
    return absl::OkStatus();
  }
  const absl::Time start = absl::Now();
  absl::Status s = RestoreCheckpoint(path, table_.get());
  if (!s.ok()) {
    return absl::Status(s.code(), absl::StrCat(s.message(),
                                               " (refusing to start; --fresh starts empty and "
                                               "keeps the file aside)"));
  }
  restored_ = true;
  GetLogger("replay")->info("restored {} transitions from {} in {} ms", table_->size(), path,
                            absl::ToInt64Milliseconds(absl::Now() - start));
  return absl::OkStatus();
}

void ReplayServer::CheckpointLoop(absl::Duration interval) {
  while (!stop_.WaitForNotificationWithTimeout(interval)) {
    absl::StatusOr<v1::CheckpointInfo> info = Checkpoint();
    if (!info.ok())
      GetLogger("replay")->error("periodic checkpoint failed: {}", info.status().ToString());
  }
}

absl::StatusOr<v1::CheckpointInfo> ReplayServer::Checkpoint() { return RunCheckpoint(true); }

absl::StatusOr<v1::CheckpointInfo> ReplayServer::RunCheckpoint(bool may_join) {
  {
    absl::MutexLock lock(&coalesce_mu_);
    if (may_join && running_) {  // A storm of calls costs one write: they share the running one.
      const uint64_t generation = generation_;
      ++joiners_;
      auto done = [&]() ABSL_SHARED_LOCKS_REQUIRED(coalesce_mu_) {
        return generation_ != generation;
      };
      coalesce_mu_.Await(absl::Condition(&done));
      --joiners_;
      return last_result_;
    }
  }
  absl::MutexLock lock(&checkpoint_mu_);
  {
    absl::MutexLock c(&coalesce_mu_);
    running_ = true;
  }
  if (checkpoint_hook_) checkpoint_hook_();
  absl::StatusOr<v1::CheckpointInfo> result = WriteCheckpoint(*table_, dir_);
  {
    absl::MutexLock c(&coalesce_mu_);
    running_ = false;
    ++generation_;
    ++written_;
    last_result_ = result;
  }
  RMARL_ASSIGN_OR_RETURN(v1::CheckpointInfo info, result);
  {
    absl::MutexLock info_lock(&info_mu_);
    last_checkpoint_ = info;
  }
  GetLogger("replay")->info("checkpoint: {} transitions, {} MB in {} ms (longest table lock {} us)",
                            info.transitions(), info.bytes() >> 20, info.duration_ms(),
                            info.max_lock_hold_us());
  return info;
}

ReplayServer::CheckpointCounts ReplayServer::checkpoint_counts() const {
  absl::MutexLock lock(&coalesce_mu_);
  return {written_, joiners_};
}

absl::Status ReplayServer::Shutdown() {
  {
    absl::MutexLock lock(&shutdown_mu_);
    if (shut_down_) return absl::OkStatus();
    shut_down_ = true;
  }
  // A server that never started serving (e.g. its checkpoint did not restore) must not
  // overwrite the checkpoint on disk with its empty table.
  if (!serving_) return absl::OkStatus();
  http_.reset();  // No scrape reads the table while it closes.
  stop_.Notify();
  if (checkpointer_.joinable()) checkpointer_.join();
  table_->Close();  // Releases every handler blocked in the rate limiter.
  // Handlers finish within milliseconds once the table is closed; the deadline only bounds
  // how long idle client connections may hold the shutdown up. A chunk stored but not yet
  // acked when its stream is cancelled is resent by its writer and dropped as a duplicate.
  server_->Shutdown(std::chrono::system_clock::now() + std::chrono::milliseconds(250));
  server_->Wait();
  // A fresh one (never joined to one already running): it must hold every acked chunk.
  absl::StatusOr<v1::CheckpointInfo> final_checkpoint = RunCheckpoint(false);
  return final_checkpoint.status();
}

ReplayServer::~ReplayServer() {
  if (absl::Status s = Shutdown(); !s.ok()) {
    GetLogger("replay")->error("final checkpoint failed: {}", s.ToString());
  }
}

}  // namespace rmarl::replay
