#include "actor/writer.h"

#include <utility>

#include "absl/strings/str_cat.h"
#include "actor/ack_policy.h"
#include "base/backoff.h"
#include "base/logging.h"
#include "rpc/channel.h"

namespace rmarl::actor {

Writer::Writer(WriterOptions options) : options_(std::move(options)) {
  thread_ = std::thread([this] { Run(); });
}

Writer::~Writer() {
  {
    absl::MutexLock lock(&mu_);
    stop_ = true;
    if (context_ != nullptr) context_->TryCancel();
  }
  thread_.join();
}

absl::Status Writer::Write(v1::TransitionChunk* chunk, absl::Time deadline) {
  absl::MutexLock lock(&mu_);
  auto room = [this]() ABSL_SHARED_LOCKS_REQUIRED(mu_) {
    return !error_.ok() || stop_ || static_cast<int>(queue_.size()) < options_.max_unacked_chunks;
  };
  if (!mu_.AwaitWithDeadline(absl::Condition(&room), deadline)) {
    return absl::DeadlineExceededError(absl::StrCat("writer: ", queue_.size(),
                                                    " chunks unacked by the replay server at ",
                                                    options_.address, " (backpressure)"));
  }
  if (!error_.ok()) return error_;
  if (stop_) return absl::CancelledError("writer: stopped");
  chunk->set_actor_id(options_.actor_id);
  chunk->set_incarnation(options_.incarnation);
  chunk->set_sequence(next_sequence_++);
  auto request = std::make_shared<v1::InsertRequest>();
  *request->mutable_chunk() = std::move(*chunk);
  queue_.push_back(Pending{std::move(request), false, absl::InfinitePast()});
  return absl::OkStatus();
}

absl::Status Writer::Flush(absl::Time deadline) {
  absl::MutexLock lock(&mu_);
  auto drained = [this]() ABSL_SHARED_LOCKS_REQUIRED(mu_) {
    return queue_.empty() || !error_.ok() || stop_;
  };
  if (!mu_.AwaitWithDeadline(absl::Condition(&drained), deadline)) {
    return absl::DeadlineExceededError(
        absl::StrCat("writer: ", queue_.size(), " chunks still unacked by ", options_.address));
  }
  return error_;
}

WriterStats Writer::stats() const {
  absl::MutexLock lock(&mu_);
  WriterStats s = stats_;
  s.unacked = static_cast<int>(queue_.size());
  return s;
}

uint64_t Writer::next_sequence() const {
  absl::MutexLock lock(&mu_);
  return next_sequence_;
}

void Writer::Run() {
  auto channel = MakeChannel(options_.address, options_.rpc);
  auto stub = v1::ReplayService::NewStub(channel);
  Backoff backoff(options_.backoff_initial, options_.backoff_max);
  bool first = true;
  for (;;) {
    {
      absl::MutexLock lock(&mu_);
      // Idle until there is something to send (no stream is held open for nothing).
      auto work = [this]() ABSL_SHARED_LOCKS_REQUIRED(mu_) {
        return stop_ || !error_.ok() || !queue_.empty();
      };
      mu_.Await(absl::Condition(&work));
      if (stop_ || !error_.ok()) return;
      if (!first) ++stats_.reconnects;
    }
    first = false;
    const bool progressed = Session(*stub);
    absl::Time until;
    {
      absl::MutexLock lock(&mu_);
      if (stop_ || !error_.ok()) return;
      if (progressed) backoff.Reset();
      until = absl::Now() + backoff.Next();
    }
    // The backoff, watching the channel: a plain sleep would stall its reconnection.
    SleepWatchingChannel(*channel, until, [this] {
      absl::MutexLock lock(&mu_);
      return stop_;
    });
  }
}

bool Writer::Session(v1::ReplayService::Stub& stub) {
  grpc::ClientContext context;
  context.set_deadline(absl::ToChronoTime(absl::Now() + options_.stream_lifetime));
  {
    absl::MutexLock lock(&mu_);
    context_ = &context;
    in_flight_ = 0;
    stream_broken_ = false;
    if (stop_) context.TryCancel();
  }
  std::unique_ptr<InsertStream> stream = stub.Insert(&context);
  bool progressed = false;
  std::thread reader([&] { ReadAcks(*stream, &context, &progressed); });
  SendPending(*stream);
  context.TryCancel();
  reader.join();
  const grpc::Status status = stream->Finish();
  absl::MutexLock lock(&mu_);
  context_ = nullptr;
  in_flight_ = 0;
  stats_.connected = false;
  if (!stop_ && error_.ok() && !status.ok() && status.error_code() != grpc::StatusCode::CANCELLED) {
    GetLogger("actor")->info("writer: insert stream to {} ended: {}; reconnecting",
                             options_.address, status.error_message());
  }
  return progressed;
}

void Writer::ReadAcks(InsertStream& stream, grpc::ClientContext* context, bool* progressed) {
  v1::InsertAck ack;
  while (stream.Read(&ack)) {
    absl::MutexLock lock(&mu_);
    if (!HandleAck(ack, progressed)) break;
  }
  absl::MutexLock lock(&mu_);
  stream_broken_ = true;
  context->TryCancel();
}

bool Writer::HandleAck(const v1::InsertAck& ack, bool* progressed) {
  auto log = GetLogger("actor");
  if (in_flight_ == 0 || ack.sequence() != queue_.front().request->chunk().sequence()) {
    log->error("writer: ack for sequence {} out of order; reconnecting", ack.sequence());
    return false;
  }
  const v1::TransitionChunk& front = queue_.front().request->chunk();
  switch (ClassifyAck(ack)) {
    case AckAction::kStored:
      *progressed = true;
      if (queue_.front().request->accept_gap()) ++stats_.gaps_accepted;
      ++stats_.chunks_acked;
      stats_.transitions_acked += static_cast<uint64_t>(
          front.columns().done().shape_size() > 0 ? front.columns().done().shape(0) : 0);
      if (ack.duplicate()) ++stats_.duplicates;
      queue_.pop_front();
      --in_flight_;
      accept_gap_ = false;
      return true;
    case AckAction::kResendWithGap:
      // The server lost chunks it had acked: they are gone; continue after the gap.
      log->warn(
          "writer: replay server expects sequence {}, oldest unacked is {} ({}); resending "
          "with accept_gap",
          ack.next_expected_sequence(), ack.sequence(), ack.status().message());
      accept_gap_ = true;
      *progressed = true;
      return false;
    case AckAction::kResendNow:
      log->debug("writer: chunk {} held by the rate limiter past its timeout; resending",
                 ack.sequence());
      return false;
    case AckAction::kResendAfterReconnect:
      log->info("writer: chunk {} not stored ({}); resending after reconnecting", ack.sequence(),
                ack.status().message());
      return false;
    case AckAction::kFail:
      break;
  }
  error_ = absl::Status(static_cast<absl::StatusCode>(ack.status().code()),
                        absl::StrCat("replay server refused chunk ", ack.sequence(), ": ",
                                     ack.status().message()));
  log->error("writer: {}", error_.ToString());
  return false;
}

void Writer::SendPending(InsertStream& stream) {
  for (;;) {
    std::shared_ptr<v1::InsertRequest> request;
    {
      absl::MutexLock lock(&mu_);
      auto ready = [this]() ABSL_SHARED_LOCKS_REQUIRED(mu_) {
        return stop_ || stream_broken_ || !error_.ok() || in_flight_ < queue_.size();
      };
      mu_.AwaitWithTimeout(absl::Condition(&ready), absl::Seconds(1));
      if (stop_ || stream_broken_ || !error_.ok()) return;
      if (in_flight_ > 0 && absl::Now() - queue_.front().sent_at > options_.ack_timeout) {
        GetLogger("actor")->warn("writer: no ack for chunk {} in {}; reconnecting",
                                 queue_.front().request->chunk().sequence(),
                                 absl::FormatDuration(options_.ack_timeout));
        return;
      }
      if (in_flight_ >= queue_.size()) continue;
      Pending& p = queue_[in_flight_];
      p.request->set_accept_gap(in_flight_ == 0 && accept_gap_);
      if (p.sent_before) ++stats_.resent;
      p.sent_before = true;
      p.sent_at = absl::Now();
      ++in_flight_;
      request = p.request;
      stats_.connected = true;
    }
    if (!stream.Write(*request)) return;
  }
}

}  // namespace rmarl::actor
