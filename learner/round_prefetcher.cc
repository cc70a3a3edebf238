#include "learner/round_prefetcher.h"

#include <utility>

#include "base/backoff.h"
#include "base/logging.h"
#include "rmarl/v1/replay.grpc.pb.h"
#include "rpc/grpc_status.h"
#include "rpc/retry.h"

namespace rmarl::learner {

RoundPrefetcher::RoundPrefetcher(RoundPrefetcherOptions options,
                                 std::function<void(uint64_t)> on_round)
    : options_(std::move(options)), on_round_(std::move(on_round)) {}

RoundPrefetcher::~RoundPrefetcher() { Stop(); }

void RoundPrefetcher::Start() {
  absl::MutexLock lock(&mu_);
  if (thread_.joinable() || stopping_) return;
  thread_ = std::thread([this] { Run(); });
}

void RoundPrefetcher::Run() {
  auto stub = v1::ReplayService::NewStub(MakeChannel(options_.replay_address, options_.rpc));
  Backoff backoff(options_.min_backoff, options_.max_backoff);
  auto log = GetLogger("learner");
  auto stopped = [this]() ABSL_SHARED_LOCKS_REQUIRED(mu_) { return stopping_; };
  auto room = [this]() ABSL_SHARED_LOCKS_REQUIRED(mu_) {
    return stopping_ || queue_.size() < options_.queue_depth;
  };
  for (;;) {
    grpc::ClientContext context;
    context.set_deadline(absl::ToChronoTime(absl::Now() + options_.call_timeout));
    {
      absl::MutexLock lock(&mu_);
      if (stopping_) return;
      context_ = &context;
    }
    // One round per call: gRPC's stream buffering would otherwise hold tens of rounds that
    // the rate limiter already counts as sampled. A call costs ~0.2 ms against a ~10 ms update.
    v1::SampleRequest request;
    request.set_batch_size(static_cast<int32_t>(options_.rows_per_round));
    request.set_num_batches(1);
    const absl::Time call_start = absl::Now();
    std::unique_ptr<grpc::ClientReader<v1::SampleBatch>> reader = stub->Sample(&context, request);
    auto batch = std::make_shared<v1::SampleBatch>();
    while (reader->Read(batch.get())) {
      backoff.Reset();
      if (options_.sample_seconds != nullptr)
        options_.sample_seconds->Observe(absl::ToDoubleSeconds(absl::Now() - call_start));
      if (on_round_) on_round_(batch->table_inserts());
      absl::MutexLock lock(&mu_);
      mu_.Await(absl::Condition(&room));
      if (stopping_) break;
      queue_.push_back(std::move(batch));
      batch = std::make_shared<v1::SampleBatch>();
    }
    const grpc::Status status = reader->Finish();
    absl::MutexLock lock(&mu_);
    context_ = nullptr;
    if (stopping_) return;
    if (status.ok()) continue;  // The round was delivered: ask for the next.
    ++failed_calls_;
    if (RetryFor(FromGrpcStatus(status).code()) == Retry::kNow) {
      continue;  // The limiter held the call past its timeout (actors slow or away): again.
    }
    ++reconnects_;
    log->info("sample stream from {} ended: {}; reconnecting", options_.replay_address,
              status.error_message());
    mu_.AwaitWithTimeout(absl::Condition(&stopped), backoff.Next());
  }
}

std::shared_ptr<v1::SampleBatch> RoundPrefetcher::Pop(absl::Duration timeout) {
  absl::MutexLock lock(&mu_);
  auto ready = [this]() ABSL_SHARED_LOCKS_REQUIRED(mu_) { return stopping_ || !queue_.empty(); };
  mu_.AwaitWithTimeout(absl::Condition(&ready), timeout);
  if (stopping_ || queue_.empty()) return nullptr;
  std::shared_ptr<v1::SampleBatch> b = std::move(queue_.front());
  queue_.pop_front();
  return b;
}

void RoundPrefetcher::Stop() {
  {
    absl::MutexLock lock(&mu_);
    stopping_ = true;
    queue_.clear();
    if (context_ != nullptr) context_->TryCancel();
  }
  if (thread_.joinable()) thread_.join();
}

uint64_t RoundPrefetcher::failed_calls() const {
  absl::MutexLock lock(&mu_);
  return failed_calls_;
}

uint64_t RoundPrefetcher::reconnects() const {
  absl::MutexLock lock(&mu_);
  return reconnects_;
}

}  // namespace rmarl::learner
