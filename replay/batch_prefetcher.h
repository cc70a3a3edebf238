// BatchPrefetcher: draws the next sample batch on its own thread while the current one is
// being written to the network, so a Sample stream costs max(draw, send) per batch instead of
// their sum. Two batch buffers alternate; at most one batch is drawn ahead (it counts as
// sampled for the rate limiter even if the stream ends before it is sent). Not thread-safe:
// one consumer (the RPC handler); the destructor cancels a draw blocked in the limiter and
// joins the thread.
#ifndef RMARL_REPLAY_BATCH_PREFETCHER_H_
#define RMARL_REPLAY_BATCH_PREFETCHER_H_

#include <atomic>
#include <functional>
#include <thread>

#include "absl/status/statusor.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "replay/table.h"
#include "rmarl/v1/replay.pb.h"

namespace rmarl::replay {

class BatchPrefetcher {
 public:
  // Draws `count` batches (0: until destroyed) of `batch_size`; `deadline()` gives each draw's
  // deadline when it starts.
  BatchPrefetcher(Table* table, int64_t batch_size, int64_t count,
                  std::function<absl::Time()> deadline);
  ~BatchPrefetcher();

  // The next batch (valid until the next call), or the error that ended drawing; Cancelled
  // as soon as `cancelled()` (polled every few milliseconds while waiting) returns true.
  absl::StatusOr<const v1::SampleBatch*> Next(const std::function<bool()>& cancelled);

 private:
  void Run();

  Table* table_;
  const int64_t batch_size_;
  const int64_t count_;
  std::function<absl::Time()> deadline_;
  std::atomic<bool> cancelled_{false};
  v1::SampleBatch slots_[2];
  SampledKeys keys_;  // Run()'s scratch (empty with the uniform sampler).
  absl::Mutex mu_;
  int64_t produced_ ABSL_GUARDED_BY(mu_) = 0;  // Batches drawn (or the failed draw).
  int64_t released_ ABSL_GUARDED_BY(mu_) = 0;  // Batches the consumer is done with.
  absl::Status error_ ABSL_GUARDED_BY(mu_);
  bool failed_ ABSL_GUARDED_BY(mu_) = false;
  int64_t consumed_ = 0;  // Consumer side only.
  std::thread thread_;
};

}  // namespace rmarl::replay

#endif  // RMARL_REPLAY_BATCH_PREFETCHER_H_
