// ReplayServer: a Table served over gRPC, restored from and checkpointed to disk.
//
// Start restores dir/replay.ckpt if present (a corrupt or mismatched file is an error, never
// ignored; `fresh` moves it aside as replay.ckpt.discarded-<unix_ms> and starts empty), then
// listens and checkpoints every checkpoint_interval_s. Shutdown is graceful: blocked calls are
// released, the gRPC server stops, and a final checkpoint holds every acked transition.
// Thread-safe.
#ifndef RMARL_REPLAY_SERVER_H_
#define RMARL_REPLAY_SERVER_H_

#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "absl/status/statusor.h"
#include "absl/synchronization/mutex.h"
#include "absl/synchronization/notification.h"
#include "grpcpp/server.h"
#include "obs/http_server.h"
#include "replay/service.h"
#include "replay/table.h"
#include "rmarl/v1/config.pb.h"

namespace rmarl::replay {

struct ReplayServerOptions {
  v1::ExperimentConfig config;
  std::string listen = "127.0.0.1:50051";  // Port 0 picks a free port (see port()).
  std::string checkpoint_dir;              // Empty: config.checkpoint.dir + "/replay".
  bool fresh = false;
  // HOST:PORT of /metrics (Prometheus); empty: not served. Plaintext on loopback, else HTTPS
  // with the config's certificate; callers need role admin (rpc/http_security.h).
  std::string http_listen;
  // Tests only: runs inside every checkpoint write, before the table is read.
  std::function<void()> checkpoint_hook;
};

// The table options a config implies (schema of its scenario, capacity, limiter, seed).
absl::StatusOr<TableOptions> TableOptionsFromConfig(const v1::ExperimentConfig& config);

class ReplayServer {
 public:
  static absl::StatusOr<std::unique_ptr<ReplayServer>> Start(const ReplayServerOptions& options);
  ~ReplayServer();

  int port() const { return port_; }
  int http_port() const { return http_ ? http_->port() : 0; }
  bool restored() const { return restored_; }
  Table& table() { return *table_; }
  ReplayServiceImpl& service() { return *service_; }

  // Writes a checkpoint now (serialized with the periodic and final ones). A call while one
  // is being written waits for that one and returns its result (a storm of Checkpoint RPCs
  // costs one write, not one each).
  absl::StatusOr<v1::CheckpointInfo> Checkpoint() ABSL_LOCKS_EXCLUDED(coalesce_mu_);
  // Checkpoints written so far, and calls now waiting on a running one (for tests).
  struct CheckpointCounts {
    uint64_t written = 0;
    int joiners = 0;
  };
  CheckpointCounts checkpoint_counts() const ABSL_LOCKS_EXCLUDED(coalesce_mu_);

  // Graceful stop; idempotent. Returns the final checkpoint's status.
  absl::Status Shutdown();

 private:
  ReplayServer() = default;
  absl::Status Restore(bool fresh);
  absl::StatusOr<v1::CheckpointInfo> RunCheckpoint(bool may_join) ABSL_LOCKS_EXCLUDED(coalesce_mu_);
  void CheckpointLoop(absl::Duration interval);

  std::string dir_;
  std::unique_ptr<Table> table_;
  std::unique_ptr<Authorizer> auth_;
  std::unique_ptr<ReplayServiceImpl> service_;
  std::unique_ptr<grpc::Server> server_;
  std::unique_ptr<obs::HttpServer> http_;
  int port_ = 0;
  bool restored_ = false;
  bool serving_ = false;  // Start completed: Shutdown may checkpoint.
  absl::Time started_ = absl::Now();
  absl::Notification stop_;
  std::thread checkpointer_;
  absl::Mutex checkpoint_mu_;  // Serializes checkpoints (held while one is written).
  mutable absl::Mutex coalesce_mu_;  // Who is writing, and the last result (never held long).
  bool running_ ABSL_GUARDED_BY(coalesce_mu_) = false;
  uint64_t generation_ ABSL_GUARDED_BY(coalesce_mu_) = 0;
  uint64_t written_ ABSL_GUARDED_BY(coalesce_mu_) = 0;
  int joiners_ ABSL_GUARDED_BY(coalesce_mu_) = 0;
  absl::StatusOr<v1::CheckpointInfo> last_result_ ABSL_GUARDED_BY(coalesce_mu_) =
      absl::UnavailableError("no checkpoint yet");
  std::function<void()> checkpoint_hook_;
  absl::Mutex info_mu_;        // Never held for long: Info must answer during a checkpoint.
  v1::CheckpointInfo last_checkpoint_ ABSL_GUARDED_BY(info_mu_);
  absl::Mutex shutdown_mu_;
  bool shut_down_ ABSL_GUARDED_BY(shutdown_mu_) = false;
};

}  // namespace rmarl::replay

#endif  // RMARL_REPLAY_SERVER_H_
