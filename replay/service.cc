#include "replay/service.h"

#include "absl/strings/str_cat.h"
#include "codec/columnar.h"
#include "rpc/grpc_status.h"
#include "rpc/retry.h"
#include "base/logging.h"
#include "replay/batch_prefetcher.h"

namespace rmarl::replay {

ReplayServiceImpl::ReplayServiceImpl(Table* table, absl::Duration default_timeout,
                                     CheckpointFn checkpoint, InfoFn extra_info)
    : table_(table),
      default_timeout_(default_timeout),
      checkpoint_(std::move(checkpoint)),
      extra_info_(std::move(extra_info)) {}

absl::Time ReplayServiceImpl::Deadline(const grpc::ServerContext* context,
                                       int64_t timeout_ms) const {
  const absl::Time own =
      absl::Now() + (timeout_ms > 0 ? absl::Milliseconds(timeout_ms) : default_timeout_);
  const absl::Time client = absl::FromChrono(context->deadline());
  return std::min(own, client);
}

v1::InsertAck ReplayServiceImpl::HandleInsert(const v1::InsertRequest& request,
                                              absl::Time deadline) {
  const v1::TransitionChunk& chunk = request.chunk();
  v1::InsertAck ack;
  ack.set_actor_id(chunk.actor_id());
  ack.set_incarnation(chunk.incarnation());
  ack.set_sequence(chunk.sequence());
  absl::Status status = CheckSchema(table_->options().schema, chunk.schema(), "chunk.schema");
  absl::StatusOr<ColumnsView> view;
  if (status.ok()) {
    view = ViewColumns(table_->options().schema, chunk.columns(),
                       table_->options().max_chunk_transitions);
    if (!view.ok())
      status = absl::Status(view.status().code(), absl::StrCat("chunk.", view.status().message()));
  }
  if (status.ok()) {
    const ChunkKey key{chunk.actor_id(), chunk.incarnation(), chunk.sequence()};
    absl::StatusOr<InsertResult> result =
        table_->Insert(key, request.accept_gap(), *view, deadline);
    if (result.ok()) {
      ack.set_duplicate(result->duplicate);
      ack.set_next_expected_sequence(result->next_expected_sequence);
    } else {
      status = result.status();
      ack.set_next_expected_sequence(table_->NextExpectedSequence(key.actor_id, key.incarnation));
    }
  } else {
    table_->CountRejected();
  }
  ack.mutable_status()->set_code(static_cast<int>(status.code()));
  ack.mutable_status()->set_message(std::string(status.message()));
  return ack;
}

grpc::Status ReplayServiceImpl::Insert(
    grpc::ServerContext* context,
    grpc::ServerReaderWriter<v1::InsertAck, v1::InsertRequest>* stream) {
  v1::InsertRequest request;
  while (stream->Read(&request)) {
    const v1::InsertAck ack = HandleInsert(request, Deadline(context, 0));
    const auto code = static_cast<absl::StatusCode>(ack.status().code());
    if (code != absl::StatusCode::kOk && RetryFor(code) != Retry::kNow) {
      GetLogger("replay")->warn("insert from actor {} sequence {} rejected: {}", ack.actor_id(),
                                ack.sequence(), ack.status().message());
    }
    if (!stream->Write(ack)) break;
    if (context->IsCancelled()) break;
  }
  return grpc::Status::OK;
}

grpc::Status ReplayServiceImpl::Sample(grpc::ServerContext* context,
                                       const v1::SampleRequest* request,
                                       grpc::ServerWriter<v1::SampleBatch>* writer) {
  const int64_t capacity = table_->options().capacity;
  if (request->batch_size() < 1 || request->batch_size() > capacity) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                        absl::StrCat("batch_size: must be in [1, capacity = ", capacity, "], got ",
                                     request->batch_size()));
  }
  if (request->num_batches() < 0 || request->timeout_ms() < 0) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, request->num_batches() < 0
                                                                ? "num_batches: must be >= 0"
                                                                : "timeout_ms: must be >= 0");
  }
  const int64_t timeout_ms = request->timeout_ms();
  BatchPrefetcher prefetcher(table_, request->batch_size(), request->num_batches(),
                             [this, context, timeout_ms] { return Deadline(context, timeout_ms); });
  for (int64_t sent = 0; request->num_batches() == 0 || sent < request->num_batches(); ++sent) {
    if (context->IsCancelled()) return grpc::Status::CANCELLED;
    absl::StatusOr<const v1::SampleBatch*> batch =
        prefetcher.Next([context] { return context->IsCancelled(); });
    if (!batch.ok()) return ToGrpcStatus(batch.status());
    if (!writer->Write(**batch)) return grpc::Status::CANCELLED;
  }
  return grpc::Status::OK;
}

grpc::Status ReplayServiceImpl::Info(grpc::ServerContext*, const v1::InfoRequest*,
                                     v1::ReplayInfo* response) {
  table_->FillInfo(response);
  if (extra_info_) extra_info_(response);
  return grpc::Status::OK;
}

grpc::Status ReplayServiceImpl::UpdatePriorities(grpc::ServerContext*,
                                                 const v1::UpdatePrioritiesRequest* request,
                                                 v1::UpdatePrioritiesResponse* response) {
  absl::StatusOr<UpdatePrioritiesResult> r = table_->UpdatePriorities(
      std::vector<uint64_t>(request->keys().begin(), request->keys().end()),
      std::vector<double>(request->priorities().begin(), request->priorities().end()));
  if (!r.ok()) return ToGrpcStatus(r.status());
  response->set_updated(r->updated);
  response->set_stale(r->stale);
  return grpc::Status::OK;
}

grpc::Status ReplayServiceImpl::Checkpoint(grpc::ServerContext*, const v1::CheckpointRequest*,
                                           v1::CheckpointInfo* response) {
  absl::StatusOr<v1::CheckpointInfo> info = checkpoint_();
  if (!info.ok()) return ToGrpcStatus(info.status());
  *response = *info;
  return grpc::Status::OK;
}

}  // namespace rmarl::replay
