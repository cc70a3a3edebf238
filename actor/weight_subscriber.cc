#include "actor/weight_subscriber.h"

#include <utility>

#include "base/backoff.h"
#include "base/logging.h"
#include "rpc/grpc_status.h"
#include "rpc/retry.h"
#include "rpc/channel.h"

namespace rmarl::actor {

WeightSubscriber::WeightSubscriber(std::string learner_address, uint64_t actor_id,
                                   absl::Duration stream_lifetime, RpcOptions rpc)
    : address_(std::move(learner_address)),
      actor_id_(actor_id),
      stream_lifetime_(stream_lifetime),
      rpc_(rpc) {
  thread_ = std::thread([this] { Run(); });
}

WeightSubscriber::~WeightSubscriber() {
  {
    absl::MutexLock lock(&mu_);
    stop_ = true;
    if (context_ != nullptr) context_->TryCancel();
  }
  thread_.join();
}

std::shared_ptr<const v1::Weights> WeightSubscriber::Newer(uint64_t version) const {
  absl::MutexLock lock(&mu_);
  if (latest_ == nullptr || latest_->version() <= version) return nullptr;
  return latest_;
}

bool WeightSubscriber::WaitForFirst(absl::Duration timeout) const {
  absl::MutexLock lock(&mu_);
  auto have = [this]() ABSL_SHARED_LOCKS_REQUIRED(mu_) { return latest_ != nullptr || stop_; };
  return mu_.AwaitWithTimeout(absl::Condition(&have), timeout) && latest_ != nullptr;
}

uint64_t WeightSubscriber::latest_version() const {
  absl::MutexLock lock(&mu_);
  return latest_ == nullptr ? 0 : latest_->version();
}

bool WeightSubscriber::connected() const {
  absl::MutexLock lock(&mu_);
  return connected_;
}

void WeightSubscriber::Run() {
  std::shared_ptr<grpc::Channel> channel = MakeChannel(address_, rpc_);
  auto stub = v1::LearnerService::NewStub(channel);
  Backoff backoff(absl::Milliseconds(50), absl::Seconds(5));
  auto log = GetLogger("actor");
  for (;;) {
    grpc::ClientContext context;
    context.set_deadline(absl::ToChronoTime(absl::Now() + stream_lifetime_));
    v1::WatchRequest request;
    request.set_actor_id(actor_id_);
    {
      absl::MutexLock lock(&mu_);
      if (stop_) return;
      context_ = &context;
      request.set_after_version(latest_ == nullptr ? 0 : latest_->version());
    }
    std::unique_ptr<grpc::ClientReader<v1::Weights>> reader = stub->WatchWeights(&context, request);
    auto weights = std::make_shared<v1::Weights>();
    while (reader->Read(weights.get())) {
      absl::MutexLock lock(&mu_);
      connected_ = true;
      backoff.Reset();
      if (latest_ == nullptr || weights->version() > latest_->version()) latest_ = weights;
      weights = std::make_shared<v1::Weights>();
    }
    const grpc::Status status = reader->Finish();
    {
      absl::MutexLock lock(&mu_);
      context_ = nullptr;
      connected_ = false;
      if (stop_) return;
    }
    if (RetryFor(FromGrpcStatus(status).code()) != Retry::kNow) {  // Not a lifetime end.
      log->debug("weights stream from {} ended: {}", address_, status.error_message());
    }
    // The backoff, watching the channel: a plain sleep would stall its reconnection.
    SleepWatchingChannel(*channel, absl::Now() + backoff.Next(), [this] {
      absl::MutexLock lock(&mu_);
      return stop_;
    });
  }
}

}  // namespace rmarl::actor
