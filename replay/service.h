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
#include "rmarl/v1/replay.grpc.pb.h"

namespace rmarl::replay {

class ReplayServiceImpl final : public v1::ReplayService::Service {
 public:
  using CheckpointFn = std::function<absl::StatusOr<v1::CheckpointInfo>()>;
  using InfoFn = std::function<void(v1::ReplayInfo*)>;

  // `table` must outlive the service. `checkpoint` writes a checkpoint (the Checkpoint RPC);
  // `extra_info` adds server-level fields (last checkpoint, uptime) to Info.
  ReplayServiceImpl(Table* table, absl::Duration default_timeout, CheckpointFn checkpoint,
                    InfoFn extra_info);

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

  // Answers one InsertRequest (exposed for tests without a network).
  v1::InsertAck HandleInsert(const v1::InsertRequest& request, absl::Time deadline);

 private:
  absl::Time Deadline(const grpc::ServerContext* context, int64_t timeout_ms) const;

  Table* table_;
  absl::Duration default_timeout_;
  CheckpointFn checkpoint_;
  InfoFn extra_info_;
};

}  // namespace rmarl::replay

#endif  // RMARL_REPLAY_SERVICE_H_
