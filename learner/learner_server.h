// LearnerServer (rmarl-learner): the central learner of the distributed service.
//
// Start: builds the algorithm from the config (the replay server's schema must match it),
// resumes from run_dir/learner_state.pb + algorithm.ckpt if present, publishes its current
// policies as a new weights version and serves LearnerService. Run: a prefetch thread draws
// round batches from ReplayService.Sample (or from the table of a replay server hosted in this
// process, options.local_replay), one call per round and at most three rounds ahead
// of the updates (one batch of batch_size per agent and critic step, drawn as one batch of
// RoundBatches * batch_size rows: the same uniform draw with replacement), so the rate limiter
// paces updates as the reference schedule does; the loop updates, publishes weights every
// publish_every_updates, checkpoints every checkpoint_every_updates, logs progress, and ends when
// the replay server has seen learner.max_env_steps transitions or stop is set (a final checkpoint
// then). Versions continue across restarts: a resumed learner starts past any version it can have
// published after its checkpoint.
#ifndef RMARL_LEARNER_LEARNER_SERVER_H_
#define RMARL_LEARNER_LEARNER_SERVER_H_

#include <atomic>
#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "replay/table.h"
#include "rmarl/v1/config.pb.h"

namespace rmarl::learner {

struct LearnerServerOptions {
  v1::ExperimentConfig config;
  std::string listen = "127.0.0.1:50052";  // Port 0: any free port (see port()).
  std::string replay_address;              // Empty: config.addresses.replay.
  std::string run_dir;                     // Empty: config.checkpoint.dir + "/learner".
  absl::Duration startup_timeout = absl::Seconds(120);  // For the replay server.
  absl::Duration log_every = absl::Seconds(10);
  // HOST:PORT of /metrics, the dashboard (/) and /api/status; empty: not served. Plaintext on
  // loopback; elsewhere HTTPS with the config's certificate (client certificate or bearer
  // token, role admin, as the RPC ports check them).
  std::string http_listen;
  const std::atomic<bool>* stop = nullptr;
  // A replay server hosted in this process (it must outlive the learner): rounds are drawn
  // from its table directly instead of over the Sample RPC. replay_address must still name
  // it (the learner reads its Info there).
  replay::Table* local_replay = nullptr;
};

struct LearnerRunResult {
  uint64_t updates = 0;
  uint64_t env_steps = 0;
  uint64_t weights_version = 0;
  bool finished = false;  // max_env_steps reached (else stopped).
};

class LearnerServer {
 public:
  static absl::StatusOr<std::unique_ptr<LearnerServer>> Start(const LearnerServerOptions& options);
  ~LearnerServer();

  int port() const;
  int http_port() const;  // 0 when not served.
  bool resumed() const;
  absl::StatusOr<LearnerRunResult> Run();

 private:
  struct State;
  explicit LearnerServer(std::unique_ptr<State> state);
  std::unique_ptr<State> s_;
};

}  // namespace rmarl::learner

#endif  // RMARL_LEARNER_LEARNER_SERVER_H_
