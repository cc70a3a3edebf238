#include "replay/service.h"

#include "absl/strings/str_cat.h"
#include "codec/columnar.h"
#include "rpc/grpc_status.h"
#include "rpc/retry.h"
#include "base/client_text.h"
#include "base/logging.h"
#include "replay/batch_prefetcher.h"

namespace rmarl::replay {

ServiceLimits ServiceLimits::FromConfig(const v1::LimitsConfig& l) {
  ServiceLimits s;
  s.max_sample_rows = l.max_sample_rows();
  s.max_sample_bytes = l.max_sample_bytes();
  s.max_timeout_ms = l.max_timeout_ms();
  s.max_streams_per_method = l.max_streams_per_method();
  s.max_inflight_bytes = l.max_inflight_bytes();
  s.stream_idle_timeout = absl::Seconds(l.stream_idle_timeout_s());
  s.max_abs_value = l.max_abs_value();
  s.max_streams_per_caller = l.max_streams_per_caller();
  s.max_stream_lifetime = absl::Seconds(l.max_stream_lifetime_s());
  return s;
}

ReplayServiceImpl::ReplayServiceImpl(Table* table, absl::Duration default_timeout,
                                     CheckpointFn checkpoint, InfoFn extra_info,
                                     ServiceLimits limits, const Authorizer* auth)
    : table_(table),
      default_timeout_(default_timeout),
      checkpoint_(std::move(checkpoint)),
      extra_info_(std::move(extra_info)),
      limits_(limits),
      row_bytes_(BytesPerTransition(table->options().schema)),
      insert_streams_("Insert", limits.max_streams_per_method, "limits.max_streams_per_method",
                      limits.max_streams_per_caller),
      sample_streams_("Sample", limits.max_streams_per_method, "limits.max_streams_per_method",
                      limits.max_streams_per_caller),
      inflight_(limits.max_inflight_bytes, "limits.max_inflight_bytes"),
      idle_(limits.stream_idle_timeout),
      auth_(auth != nullptr ? auth : &open_auth_) {}


absl::Status ReplayServiceImpl::CheckSampleRequest(const v1::SampleRequest& r) const {
  const int64_t capacity = table_->options().capacity;
  if (r.batch_size() < 1 || r.batch_size() > capacity) {
    return absl::InvalidArgumentError(absl::StrCat("batch_size: must be in [1, capacity = ",
                                                   capacity, "], got ", r.batch_size()));
  }
  if (r.batch_size() > limits_.max_sample_rows) {
    return absl::InvalidArgumentError(absl::StrCat("batch_size: ", r.batch_size(),
                                                   " rows exceed limits.max_sample_rows (",
                                                   limits_.max_sample_rows, ")"));
  }
  if (r.batch_size() * row_bytes_ > limits_.max_sample_bytes) {
    return absl::InvalidArgumentError(absl::StrCat(
        "batch_size: ", r.batch_size(), " rows of ", row_bytes_, " bytes exceed ",
        "limits.max_sample_bytes (", limits_.max_sample_bytes, ")"));
  }
  if (r.num_batches() < 0) return absl::InvalidArgumentError("num_batches: must be >= 0");
  if (r.timeout_ms() < 0) return absl::InvalidArgumentError("timeout_ms: must be >= 0");
  if (r.timeout_ms() > limits_.max_timeout_ms) {
    return absl::InvalidArgumentError(absl::StrCat("timeout_ms: ", r.timeout_ms(),
                                                   " exceeds limits.max_timeout_ms (",
                                                   limits_.max_timeout_ms, ")"));
  }
  return absl::OkStatus();
}

namespace {

// True when every value is in [lo, hi]; false for NaN, as every comparison with NaN is. No
// early exit, so the loop vectorizes: this runs over every inserted value.
bool AllWithin(const float* v, int64_t n, double lo, double hi) {
  bool ok = true;
  for (int64_t k = 0; k < n; ++k) ok &= (v[k] >= lo) & (v[k] <= hi);
  return ok;
}

bool AllZeroOrOne(const float* v, int64_t n) {
  bool ok = true;
  for (int64_t k = 0; k < n; ++k) ok &= (v[k] == 0.0f) | (v[k] == 1.0f);
  return ok;
}

}  // namespace

absl::Status ReplayServiceImpl::CheckValues(const ColumnsView& chunk) const {
  const std::vector<ColumnSpec>& specs = table_->columns();
  const ColumnLayout layout = *ColumnLayout::OfColumns(specs.size());
  const double bound = limits_.max_abs_value;
  const v1::Schema& schema = table_->options().schema;
  for (size_t c = 0; c < specs.size(); ++c) {
    const bool flag = static_cast<int>(c) == layout.done() ||
                      static_cast<int>(c) == layout.time_limit();
    // A CONTINUOUS agent's actions lie in its Box(0, 1).
    bool box = false;
    for (int i = 0; i < schema.agents_size() && !box; ++i) {
      box = static_cast<int>(c) == layout.action(i) &&
            schema.agents(i).action_space() == v1::CONTINUOUS;
    }
    const double lo = box ? 0.0 : -bound, hi = box ? 1.0 : bound;
    const int64_t n = chunk.rows * specs[c].width;
    const float* v = reinterpret_cast<const float*>(chunk.columns[c]);
    if (flag ? AllZeroOrOne(v, n) : AllWithin(v, n, lo, hi)) continue;
    for (int64_t k = 0; k < n; ++k) {  // A bad value: find the first, to name it.
      const float x = v[k];
      if (flag ? (x == 0.0f || x == 1.0f) : (x >= lo && x <= hi)) continue;
      return absl::InvalidArgumentError(absl::StrCat(
          "chunk.columns.", specs[c].name, "[", k / specs[c].width, "]: ", x,
          flag  ? " is not 0 or 1"
          : box ? " is outside the CONTINUOUS action box [0, 1]"
                : absl::StrCat(" is outside +-limits.max_abs_value (", bound, ")")));
    }
  }
  return absl::OkStatus();
}

absl::Time ReplayServiceImpl::Deadline(const grpc::ServerContext* context,
                                       int64_t timeout_ms) const {
  const absl::Time own =
      absl::Now() + (timeout_ms > 0 ? absl::Milliseconds(timeout_ms) : default_timeout_);
  const absl::Time client = absl::FromChrono(context->deadline());
  return std::min(own, client);
}

v1::InsertAck ReplayServiceImpl::HandleInsert(const v1::InsertRequest& request,
                                              absl::Time deadline, const Caller& caller) {
  const v1::TransitionChunk& chunk = request.chunk();
  v1::InsertAck ack;
  ack.set_actor_id(chunk.actor_id());
  ack.set_incarnation(chunk.incarnation());
  ack.set_sequence(chunk.sequence());
  absl::Status status = auth_->CheckActorId(caller, chunk.actor_id());
  if (status.ok()) status = CheckSchema(table_->options().schema, chunk.schema(), "chunk.schema");
  absl::StatusOr<ColumnsView> view;
  if (status.ok()) {
    view = ViewColumns(table_->options().schema, chunk.columns(),
                       table_->options().max_chunk_transitions);
    if (!view.ok()) {
      status = absl::Status(view.status().code(), absl::StrCat("chunk.", view.status().message()));
    } else {
      status = CheckValues(*view);
    }
  }
  if (status.ok()) {
    const ChunkKey key{chunk.actor_id(), chunk.incarnation(), chunk.sequence()};
    absl::StatusOr<InsertResult> result =
        table_->Insert(key, request.accept_gap(), *view, deadline);
    if (result.ok()) {
      if (!result->duplicate) chunk_transitions_.Observe(static_cast<double>(view->rows));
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
  absl::StatusOr<Caller> caller = auth_->Check(context, Roles(Role::kActor), "Insert");
  if (!caller.ok()) return ToGrpcStatus(caller.status());
  absl::StatusOr<std::unique_ptr<StreamLimiter::Slot>> slot =
      insert_streams_.Acquire(StreamKey(*caller, context->peer()));
  if (!slot.ok()) return ToGrpcStatus(slot.status());
  const std::unique_ptr<IdleWatch::Entry> watch = idle_.Watch(context);
  const std::string peer_host = PeerHost(context->peer());
  v1::InsertRequest request;
  while (stream->Read(&request)) {
    watch->Touch();
    const v1::InsertAck ack = HandleInsert(request, Deadline(context, 0), *caller);
    const auto code = static_cast<absl::StatusCode>(ack.status().code());
    int64_t held = 0;
    // The message may quote what the client sent: escaped and bounded, and the lines of one
    // peer limited, so that a client can neither forge log lines nor fill the disk.
    if (code != absl::StatusCode::kOk && RetryFor(code) != Retry::kNow &&
        rejected_log_.Allow(peer_host, absl::Now(), &held)) {
      GetLogger("replay")->warn("insert from actor {} sequence {} ({}) rejected: {}{}",
                                ack.actor_id(), ack.sequence(), ClientText(peer_host),
                                ClientText(ack.status().message(), 4 * kClientTextBytes),
                                held > 0 ? absl::StrCat(" (", held, " more not logged)") : "");
    }
    if (!stream->Write(ack)) break;
    if (context->IsCancelled()) break;
  }
  return grpc::Status::OK;
}

grpc::Status ReplayServiceImpl::Sample(grpc::ServerContext* context,
                                       const v1::SampleRequest* request,
                                       grpc::ServerWriter<v1::SampleBatch>* writer) {
  absl::StatusOr<Caller> caller = auth_->Check(context, Roles(Role::kLearner), "Sample");
  if (!caller.ok()) return ToGrpcStatus(caller.status());
  if (absl::Status s = CheckSampleRequest(*request); !s.ok()) return ToGrpcStatus(s);
  // The prefetcher's two batch slots, reserved for the stream's life (before the stream
  // counts as open, so an open stream always holds its bytes).
  absl::StatusOr<std::unique_ptr<ByteBudget::Reservation>> bytes =
      inflight_.Reserve(2 * request->batch_size() * row_bytes_);
  if (!bytes.ok()) return ToGrpcStatus(bytes.status());
  absl::StatusOr<std::unique_ptr<StreamLimiter::Slot>> slot =
      sample_streams_.Acquire(StreamKey(*caller, context->peer()));
  if (!slot.ok()) return ToGrpcStatus(slot.status());
  const int64_t timeout_ms = request->timeout_ms();
  BatchPrefetcher prefetcher(table_, request->batch_size(), request->num_batches(),
                             [this, context, timeout_ms] { return Deadline(context, timeout_ms); });
  // An endless stream (num_batches 0) ends with OK after limits.max_stream_lifetime_s; the
  // client asks again.
  const absl::Time end = absl::Now() + limits_.max_stream_lifetime;
  for (int64_t sent = 0; request->num_batches() == 0 || sent < request->num_batches(); ++sent) {
    if (context->IsCancelled()) return grpc::Status::CANCELLED;
    if (absl::Now() >= end) break;
    const absl::Time wait_start = absl::Now();
    absl::StatusOr<const v1::SampleBatch*> batch =
        prefetcher.Next([context] { return context->IsCancelled(); });
    if (!batch.ok()) return ToGrpcStatus(batch.status());
    sample_batch_seconds_.Observe(absl::ToDoubleSeconds(absl::Now() - wait_start));
    if (!writer->Write(**batch)) return grpc::Status::CANCELLED;
  }
  return grpc::Status::OK;
}

grpc::Status ReplayServiceImpl::Info(grpc::ServerContext* context, const v1::InfoRequest*,
                                     v1::ReplayInfo* response) {
  absl::StatusOr<Caller> caller =
      auth_->Check(context, Roles(Role::kActor, Role::kLearner, Role::kMonitor), "Info");
  if (!caller.ok()) return ToGrpcStatus(caller.status());
  if (caller->role == Role::kActor) {  // What an actor needs to write the right columns.
    *response->mutable_schema() = table_->options().schema;
    return grpc::Status::OK;
  }
  table_->FillInfo(response);
  if (extra_info_) extra_info_(response);
  response->set_unauthenticated_calls(auth_->unauthenticated());
  response->set_permission_denied_calls(auth_->permission_denied());
  return grpc::Status::OK;
}

grpc::Status ReplayServiceImpl::UpdatePriorities(grpc::ServerContext* context,
                                                 const v1::UpdatePrioritiesRequest* request,
                                                 v1::UpdatePrioritiesResponse* response) {
  if (absl::StatusOr<Caller> c = auth_->Check(context, Roles(Role::kLearner), "UpdatePriorities");
      !c.ok()) {
    return ToGrpcStatus(c.status());
  }
  absl::StatusOr<UpdatePrioritiesResult> r = table_->UpdatePriorities(
      std::vector<uint64_t>(request->keys().begin(), request->keys().end()),
      std::vector<double>(request->priorities().begin(), request->priorities().end()));
  if (!r.ok()) return ToGrpcStatus(r.status());
  response->set_updated(r->updated);
  response->set_stale(r->stale);
  return grpc::Status::OK;
}

grpc::Status ReplayServiceImpl::Checkpoint(grpc::ServerContext* context,
                                           const v1::CheckpointRequest*,
                                           v1::CheckpointInfo* response) {
  if (absl::StatusOr<Caller> c = auth_->Check(context, Roles(Role::kAdmin), "Checkpoint"); !c.ok()) {
    return ToGrpcStatus(c.status());
  }
  absl::StatusOr<v1::CheckpointInfo> info = checkpoint_();
  if (!info.ok()) return ToGrpcStatus(info.status());
  *response = *info;
  return grpc::Status::OK;
}

}  // namespace rmarl::replay
