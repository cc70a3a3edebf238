// ReplayServiceImpl: the gRPC face of a Table (a thin adapter: validation of wire messages,
// then Table calls). Synchronous gRPC API: every stream gets a server thread, which may block
// in the rate limiter up to the configured timeout; this maps the limiter's waits onto gRPC
// without callback juggling, and a handful of actor streams is the scale we serve.
// Thread-safe (the Table is).
#ifndef RMARL_REPLAY_SERVICE_H_
#define RMARL_REPLAY_SERVICE_H_

#include <atomic>
#include <functional>

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "replay/table.h"
#include "rmarl/v1/config.pb.h"
#include "obs/prometheus.h"
#include "rpc/security.h"
#include "rpc/stream_guard.h"
#include "rmarl/v1/replay.grpc.pb.h"

namespace rmarl::replay {

// The service's hard limits (the config's `limits`; errors name those fields).
struct ServiceLimits {
  int64_t max_sample_rows = 16'384;
  int64_t max_sample_bytes = int64_t{32} << 20;
  int64_t max_timeout_ms = 60'000;
  int max_streams_per_method = 64;
  int64_t max_inflight_bytes = int64_t{1} << 30;
  absl::Duration stream_idle_timeout = absl::Seconds(300);
  double max_abs_value = 1e6;
  int max_streams_per_caller = 0;  // Per method and credential; 0: no cap.
  absl::Duration max_stream_lifetime = absl::InfiniteDuration();  // Of a Sample stream.

  static ServiceLimits FromConfig(const v1::LimitsConfig& limits);
};

class ReplayServiceImpl final : public v1::ReplayService::Service {
 public:
  using CheckpointFn = std::function<absl::StatusOr<v1::CheckpointInfo>()>;
  using InfoFn = std::function<void(v1::ReplayInfo*)>;

  // `table` must outlive the service. `checkpoint` writes a checkpoint (the Checkpoint RPC);
  // `extra_info` adds server-level fields (last checkpoint, uptime) to Info.
  // `auth` (null: open, every caller admin) must outlive the service: actors may Insert and
  // read the schema (Info answers them with it alone), the learner may Sample,
  // UpdatePriorities and Info, admin everything.
  ReplayServiceImpl(Table* table, absl::Duration default_timeout, CheckpointFn checkpoint,
                    InfoFn extra_info, ServiceLimits limits = ServiceLimits(),
                    const Authorizer* auth = nullptr);

  grpc::Status Insert(grpc::ServerContext* context,
                      grpc::ServerReaderWriter<v1::InsertAck, v1::InsertRequest>* stream) override;
  grpc::Status Sample(grpc::ServerContext* context, const v1::SampleRequest* request,
                      grpc::ServerWriter<v1::SampleBatch>* writer) override;
  grpc::Status Info(grpc::ServerContext* context, const v1::InfoRequest* request,
                    v1::ReplayInfo* response) override;
  grpc::Status UpdatePriorities(grpc::ServerContext* context,
                                const v1::UpdatePrioritiesRequest* request,
                                v1::UpdatePrioritiesResponse* response) override;
  grpc::Status Checkpoint(grpc::ServerContext* context, const v1::CheckpointRequest* request,
                          v1::CheckpointInfo* response) override;

  // Answers one InsertRequest (exposed for tests without a network). A chunk under an actor
  // id that is not the caller's own is refused (PERMISSION_DENIED). `caller` is required:
  // the authenticated caller of the stream (an open-mode server's is an unnamed admin).
  v1::InsertAck HandleInsert(const v1::InsertRequest& request, absl::Time deadline,
                             const Caller& caller);

  // Observed as the service runs, for /metrics: the wait for each batch a Sample stream
  // sends (the limiter's wait included), and the transitions of each inserted chunk.
  const obs::Histogram& sample_batch_seconds() const { return sample_batch_seconds_; }
  const obs::Histogram& chunk_transitions() const { return chunk_transitions_; }

  int open_sample_streams() const { return sample_streams_.open(); }
  int open_insert_streams() const { return insert_streams_.open(); }
  // Streams ended for idleness (limits.stream_idle_timeout_s), for tests and Info.
  uint64_t idle_streams_cancelled() const { return idle_.cancelled(); }

 private:
  absl::Time Deadline(const grpc::ServerContext* context, int64_t timeout_ms) const;
  // InvalidArgument naming the limit or field when a SampleRequest asks too much.
  absl::Status CheckSampleRequest(const v1::SampleRequest& request) const;
  // Every value finite and within +-max_abs_value; done and time_limit 0 or 1.
  absl::Status CheckValues(const ColumnsView& chunk) const;

  Table* table_;
  obs::Histogram sample_batch_seconds_{obs::Histogram::Exponential(0.0001, 2, 16)};
  obs::Histogram chunk_transitions_{obs::Histogram::Exponential(1, 2, 14)};
  absl::Duration default_timeout_;
  CheckpointFn checkpoint_;
  InfoFn extra_info_;
  const ServiceLimits limits_;
  const int64_t row_bytes_;  // One sampled transition.
  StreamLimiter insert_streams_, sample_streams_;
  ByteBudget inflight_;
  IdleWatch idle_;
  LogLimiter rejected_log_;  // Per peer host: rejected chunks.
  const Authorizer open_auth_;  // Used when none is given.
  const Authorizer* auth_;
};

}  // namespace rmarl::replay

#endif  // RMARL_REPLAY_SERVICE_H_
