#include "replay/batch_prefetcher.h"

#include <exception>

#include "absl/strings/str_cat.h"
#include "base/status_macros.h"
#include "codec/columnar.h"

namespace rmarl::replay {

BatchPrefetcher::BatchPrefetcher(Table* table, int64_t batch_size, int64_t count,
                                 std::function<absl::Time()> deadline)
    : table_(table), batch_size_(batch_size), count_(count), deadline_(std::move(deadline)) {
  thread_ = std::thread([this] { Run(); });
}

BatchPrefetcher::~BatchPrefetcher() {
  cancelled_ = true;
  {
    absl::MutexLock lock(&mu_);  // Wakes Run() if it waits for a free slot.
  }
  table_->Wake();  // Wakes a draw blocked in the rate limiter.
  thread_.join();
}

void BatchPrefetcher::Run() {
  for (int64_t i = 0; count_ == 0 || i < count_; ++i) {
    {
      absl::MutexLock lock(&mu_);
      auto slot_free = [this]() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) {
        return cancelled_.load() || produced_ - released_ < 2;
      };
      mu_.Await(absl::Condition(&slot_free));
      if (cancelled_) return;
    }
    v1::SampleBatch& batch = slots_[i % 2];
    // Memory for a batch only once the limiter admits it: a stream blocked in the limiter
    // holds none (a slot is allocated once and then reused).
    const absl::Time deadline = deadline_();
    absl::StatusOr<std::pair<uint64_t, int64_t>> drawn =
        [&]() -> absl::StatusOr<std::pair<uint64_t, int64_t>> {
      RMARL_RETURN_IF_ERROR(table_->AwaitSampleable(batch_size_, deadline, &cancelled_));
      try {  // An exception here must end this stream, not the process.
        *batch.mutable_schema() = table_->options().schema;
        const std::vector<char*> dest =
            AllocateColumns(table_->options().schema, batch_size_, batch.mutable_columns());
        return table_->Sample(batch_size_, deadline, dest, &cancelled_, &keys_);
      } catch (const std::exception& e) {
        return absl::ResourceExhaustedError(
            absl::StrCat("sample: cannot prepare a batch of ", batch_size_, " rows: ", e.what()));
      }
    }();
    absl::MutexLock lock(&mu_);
    if (!drawn.ok()) {
      error_ = drawn.status();
      failed_ = true;
      ++produced_;
      return;
    }
    batch.set_table_inserts(drawn->first);
    batch.set_table_size(drawn->second);
    batch.mutable_keys()->Assign(keys_.keys.begin(), keys_.keys.end());
    batch.mutable_probabilities()->Assign(keys_.probabilities.begin(), keys_.probabilities.end());
    ++produced_;
  }
}

absl::StatusOr<const v1::SampleBatch*> BatchPrefetcher::Next(
    const std::function<bool()>& cancelled) {
  absl::MutexLock lock(&mu_);
  released_ = consumed_;  // The previous batch has been written.
  auto ready = [this]() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) { return produced_ > consumed_; };
  while (!mu_.AwaitWithTimeout(absl::Condition(&ready), absl::Milliseconds(20))) {
    if (cancelled()) return absl::CancelledError("sample: the client cancelled the stream");
  }
  if (failed_ && consumed_ + 1 == produced_) return error_;
  return &slots_[consumed_++ % 2];
}

}  // namespace rmarl::replay
