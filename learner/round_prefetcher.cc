#include "learner/round_prefetcher.h"

#include <exception>
#include <utility>

#include "absl/strings/str_cat.h"
#include "base/backoff.h"
#include "base/logging.h"
#include "codec/columnar.h"
#include "rmarl/v1/replay.grpc.pb.h"
#include "rpc/grpc_status.h"
#include "rpc/retry.h"

namespace rmarl::learner {

struct RoundPrefetcher::Pool {
  // Enough for the queue (2 by default), the round being drawn and the learner's current one.
  static constexpr size_t kMaxFree = 4;
  // Room reserved up front: the deleter that returns a round must not allocate (or throw).
  Pool() {
    absl::MutexLock lock(&mu);
    free.reserve(kMaxFree);
  }
  absl::Mutex mu;
  std::vector<std::unique_ptr<v1::SampleBatch>> free ABSL_GUARDED_BY(mu);
};

RoundPrefetcher::RoundPrefetcher(RoundPrefetcherOptions options,
                                 std::function<void(uint64_t)> on_round)
    : options_(std::move(options)),
      on_round_(std::move(on_round)),
      pool_(std::make_shared<Pool>()) {}

std::shared_ptr<v1::SampleBatch> RoundPrefetcher::NewRound() {
  std::unique_ptr<v1::SampleBatch> round;
  {
    absl::MutexLock lock(&pool_->mu);
    if (!pool_->free.empty()) {
      round = std::move(pool_->free.back());
      pool_->free.pop_back();
    }
  }
  if (round == nullptr) round = std::make_unique<v1::SampleBatch>();
  // The deleter holds the pool, so a round may outlive the prefetcher.
  return std::shared_ptr<v1::SampleBatch>(round.release(), [pool = pool_](v1::SampleBatch* r) {
    std::unique_ptr<v1::SampleBatch> owned(r);
    absl::MutexLock lock(&pool->mu);
    if (pool->free.size() < Pool::kMaxFree) pool->free.push_back(std::move(owned));
  });
}

bool RoundPrefetcher::Push(std::shared_ptr<v1::SampleBatch> round) {
  absl::MutexLock lock(&mu_);
  auto room = [this]() ABSL_SHARED_LOCKS_REQUIRED(mu_) {
    return stopping_ || queue_.size() < options_.queue_depth;
  };
  mu_.Await(absl::Condition(&room));
  if (stopping_) return false;
  queue_.push_back(std::move(round));
  return true;
}

bool RoundPrefetcher::Deliver(std::shared_ptr<v1::SampleBatch> round, absl::Time start,
                              Backoff& backoff) {
  backoff.Reset();
  if (options_.sample_seconds != nullptr)
    options_.sample_seconds->Observe(absl::ToDoubleSeconds(absl::Now() - start));
  if (on_round_) on_round_(round->table_inserts());
  return Push(std::move(round));
}

void RoundPrefetcher::AfterFailure(const absl::Status& status, const std::string& what,
                                   Backoff& backoff) {
  ++failed_calls_;
  // The limiter held the draw past its timeout (actors slow or away): again at once.
  if (RetryFor(status.code()) == Retry::kNow) return;
  ++reconnects_;  // Replay away or shutting down, or worse: log, back off, try again.
  GetLogger("learner")->info("{}: {}; retrying", what, status.ToString());
  auto stopped = [this]() ABSL_SHARED_LOCKS_REQUIRED(mu_) { return stopping_; };
  mu_.AwaitWithTimeout(absl::Condition(&stopped), backoff.Next());
}

RoundPrefetcher::~RoundPrefetcher() { Stop(); }

void RoundPrefetcher::Start() {
  absl::MutexLock lock(&mu_);
  if (thread_.joinable() || stopping_) return;
  thread_ = std::thread([this] { options_.local_table != nullptr ? RunLocal() : Run(); });
}

void RoundPrefetcher::Run() {
  auto stub = v1::ReplayService::NewStub(MakeChannel(options_.replay_address, options_.rpc));
  Backoff backoff(options_.min_backoff, options_.max_backoff);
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
    // A recycled round: parsing into it reuses its buffers.
    std::shared_ptr<v1::SampleBatch> batch = NewRound();
    while (reader->Read(batch.get())) {
      if (!Deliver(std::move(batch), call_start, backoff)) break;
      batch = NewRound();
    }
    const grpc::Status status = reader->Finish();
    absl::MutexLock lock(&mu_);
    context_ = nullptr;
    if (stopping_) return;
    if (status.ok()) continue;  // The round was delivered: ask for the next.
    AfterFailure(FromGrpcStatus(status),
                 absl::StrCat("sample stream from ", options_.replay_address, " ended"), backoff);
  }
}

void RoundPrefetcher::RunLocal() {
  replay::Table& table = *options_.local_table;
  const v1::Schema& schema = table.options().schema;
  const int64_t rows = options_.rows_per_round;
  Backoff backoff(options_.min_backoff, options_.max_backoff);
  replay::SampledKeys keys;
  for (;;) {
    {
      absl::MutexLock lock(&mu_);
      if (stopping_) return;
    }
    std::shared_ptr<v1::SampleBatch> round = NewRound();
    const absl::Time start = absl::Now();
    const absl::Time deadline = start + options_.call_timeout;
    // As the Sample RPC draws: memory for a round only once the limiter admits it.
    absl::Status status = table.AwaitSampleable(rows, deadline, &cancel_local_);
    if (status.ok()) {
      try {  // An exception here must not end the process.
        *round->mutable_schema() = schema;
        const std::vector<char*> dest = AllocateColumns(schema, rows, round->mutable_columns());
        absl::StatusOr<std::pair<uint64_t, int64_t>> drawn =
            table.Sample(rows, deadline, dest, &cancel_local_, &keys);
        if (drawn.ok()) {
          round->set_table_inserts(drawn->first);
          round->set_table_size(drawn->second);
          round->mutable_keys()->Assign(keys.keys.begin(), keys.keys.end());
          round->mutable_probabilities()->Assign(keys.probabilities.begin(),
                                                 keys.probabilities.end());
        }
        status = drawn.status();
      } catch (const std::exception& e) {
        status = absl::ResourceExhaustedError(
            absl::StrCat("sample: cannot prepare a round of ", rows, " rows: ", e.what()));
      }
    }
    if (status.ok()) {
      if (!Deliver(std::move(round), start, backoff)) return;
      continue;
    }
    absl::MutexLock lock(&mu_);
    if (stopping_) return;
    AfterFailure(status, "sampling the local replay table failed", backoff);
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
  if (options_.local_table != nullptr) {
    cancel_local_ = true;
    options_.local_table->Wake();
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
