// RoundPrefetcher: the learner's feed. A thread draws update rounds from ReplayService.Sample,
// one call per round (rows_per_round rows: one batch of batch_size per agent) and keeps at most
// queue_depth of them waiting, so the learner is at most queue_depth + 1 rounds ahead of its
// updates (the queue and the call in flight). Every round the rate limiter grants counts as
// sampled, so a deeper queue would let the sample/insert schedule drift by as many rounds.
//
// A stream the limiter ends on its timeout (actors slow or away) is asked again at once; any
// other error (replay down, restarting) is logged and retried with capped exponential backoff.
// Stop() cancels the call in flight and joins; Pop() then returns null. Thread-safe.
//
// With `local_table` set (a replay server hosted in the learner's own process), rounds are drawn
// from that table directly, under the same rate limiter and the same bound, with no RPC, no
// serialization and no socket: the one copy left is the table's gather into the round, as in
// the single-process trainer. Rounds are recycled: a round's buffers return to a small pool when
// the learner drops it, so a steady run allocates none.
#ifndef RMARL_LEARNER_ROUND_PREFETCHER_H_
#define RMARL_LEARNER_ROUND_PREFETCHER_H_

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "base/backoff.h"
#include "obs/prometheus.h"
#include "grpcpp/client_context.h"
#include "rmarl/v1/replay.pb.h"
#include "replay/table.h"
#include "rpc/channel.h"

namespace rmarl::learner {

struct RoundPrefetcherOptions {
  std::string replay_address;
  int64_t rows_per_round = 0;
  size_t queue_depth = 2;
  absl::Duration min_backoff = absl::Milliseconds(50);
  absl::Duration max_backoff = absl::Seconds(2);
  // Deadline of each Sample call: the limiter's wait plus limits.rpc_deadline_ms. With the
  // channel's keepalive, a half-open connection ends the call instead of hanging it.
  absl::Duration call_timeout = absl::Seconds(40);
  RpcOptions rpc{};
  // When set: each call's latency, from the call to its round (the limiter's wait included).
  obs::Histogram* sample_seconds = nullptr;
  // When set (it must outlive the prefetcher): draw from this table in-process;
  // replay_address is then unused.
  replay::Table* local_table = nullptr;
};

class RoundPrefetcher {
 public:
  // `on_round(table_inserts)` runs on the prefetch thread for every round received (the
  // learner keeps its env-step count from it).
  RoundPrefetcher(RoundPrefetcherOptions options, std::function<void(uint64_t)> on_round);
  ~RoundPrefetcher();  // Stop().

  void Start() ABSL_LOCKS_EXCLUDED(mu_);
  // The oldest waiting round, or null when none arrives within `timeout` (or after Stop()).
  std::shared_ptr<v1::SampleBatch> Pop(absl::Duration timeout) ABSL_LOCKS_EXCLUDED(mu_);
  // Idempotent. Rounds still queued are dropped.
  void Stop() ABSL_LOCKS_EXCLUDED(mu_);
  // Sample calls that ended in an error other than the limiter's timeout (for tests, logs).
  uint64_t reconnects() const ABSL_LOCKS_EXCLUDED(mu_);
  // Sample calls that ended in any error (a deadline too: a half-open connection).
  uint64_t failed_calls() const ABSL_LOCKS_EXCLUDED(mu_);

 private:
  struct Pool;  // Rounds the learner has dropped, kept for their buffers.

  void Run() ABSL_LOCKS_EXCLUDED(mu_);
  void RunLocal() ABSL_LOCKS_EXCLUDED(mu_);
  // An empty round from the pool (or a new one); it returns to the pool when dropped.
  std::shared_ptr<v1::SampleBatch> NewRound();
  // Waits for room in the queue and queues `round`; false once stopping.
  bool Push(std::shared_ptr<v1::SampleBatch> round) ABSL_LOCKS_EXCLUDED(mu_);
  // A round drawn since `start`: resets the backoff, observes the latency, reports the table's
  // inserts and queues it (Push).
  bool Deliver(std::shared_ptr<v1::SampleBatch> round, absl::Time start, Backoff& backoff)
      ABSL_LOCKS_EXCLUDED(mu_);
  // Counts a failed draw; unless it was the limiter's timeout, logs `what` and backs off.
  void AfterFailure(const absl::Status& status, const std::string& what, Backoff& backoff)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);

  const RoundPrefetcherOptions options_;
  const std::function<void(uint64_t)> on_round_;
  mutable absl::Mutex mu_;
  std::deque<std::shared_ptr<v1::SampleBatch>> queue_ ABSL_GUARDED_BY(mu_);
  bool stopping_ ABSL_GUARDED_BY(mu_) = false;
  grpc::ClientContext* context_ ABSL_GUARDED_BY(mu_) = nullptr;  // The call in flight.
  uint64_t reconnects_ ABSL_GUARDED_BY(mu_) = 0;
  uint64_t failed_calls_ ABSL_GUARDED_BY(mu_) = 0;
  std::atomic<bool> cancel_local_{false};  // Ends a local draw blocked in the limiter.
  std::shared_ptr<Pool> pool_;
  std::thread thread_;
};

}  // namespace rmarl::learner

#endif  // RMARL_LEARNER_ROUND_PREFETCHER_H_
