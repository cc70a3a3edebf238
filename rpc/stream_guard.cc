#include "rpc/stream_guard.h"

#include <utility>

#include "absl/strings/str_cat.h"

namespace rmarl {

StreamLimiter::StreamLimiter(std::string what, int max_streams, std::string limit_name,
                             int max_per_caller)
    : what_(std::move(what)),
      limit_name_(std::move(limit_name)),
      max_(max_streams),
      max_per_caller_(max_per_caller) {}

absl::StatusOr<std::unique_ptr<StreamLimiter::Slot>> StreamLimiter::Acquire(
    absl::string_view caller) {
  const bool capped = max_per_caller_ > 0 && !caller.empty();
  if (capped) {
    absl::MutexLock lock(&mu_);
    int& mine = by_caller_[caller];
    if (mine >= max_per_caller_) {
      return absl::ResourceExhaustedError(absl::StrCat(
          "limits.max_streams_per_caller: '", caller, "' holds ", mine, " ", what_,
          " streams already (", max_per_caller_, " per caller); close one or try again later"));
    }
    ++mine;
  }
  if (open_.fetch_add(1) >= max_) {
    open_.fetch_sub(1);
    if (capped) ReleaseCaller(std::string(caller));
    return absl::ResourceExhaustedError(
        absl::StrCat(limit_name_, ": ", max_, " ", what_, " streams are open; try again later"));
  }
  return std::make_unique<Slot>(this, capped ? std::string(caller) : std::string());
}

void StreamLimiter::Release(const std::string& key) {
  open_.fetch_sub(1);
  ReleaseCaller(key);
}

void StreamLimiter::ReleaseCaller(const std::string& key) {
  if (key.empty()) return;
  absl::MutexLock lock(&mu_);
  auto it = by_caller_.find(key);
  if (it != by_caller_.end() && --it->second <= 0) by_caller_.erase(it);
}

int StreamLimiter::open_by(absl::string_view caller) const {
  absl::MutexLock lock(&mu_);
  auto it = by_caller_.find(caller);
  return it == by_caller_.end() ? 0 : it->second;
}

ByteBudget::ByteBudget(int64_t max_bytes, std::string limit_name)
    : max_(max_bytes), limit_name_(std::move(limit_name)) {}

absl::StatusOr<std::unique_ptr<ByteBudget::Reservation>> ByteBudget::Reserve(int64_t bytes) {
  const int64_t before = used_.fetch_add(bytes);
  if (before + bytes > max_) {
    used_.fetch_sub(bytes);
    return absl::ResourceExhaustedError(
        absl::StrCat(limit_name_, ": ", bytes, " more bytes would exceed the server's ", max_,
                     " (", before, " in flight); try again later"));
  }
  return std::make_unique<Reservation>(this, bytes);
}

IdleWatch::IdleWatch(absl::Duration idle, absl::Duration poll) : idle_(idle), poll_(poll) {
  thread_ = std::thread([this] { Run(); });
}

IdleWatch::~IdleWatch() {
  {
    absl::MutexLock lock(&mu_);
    stop_ = true;
  }
  thread_.join();
}

std::unique_ptr<IdleWatch::Entry> IdleWatch::Watch(grpc::ServerContextBase* context) {
  absl::MutexLock lock(&mu_);
  const uint64_t id = next_id_++;
  watched_[id] = Watched{context, absl::Now()};
  return std::make_unique<Entry>(this, id);
}

void IdleWatch::Touch(uint64_t id) {
  absl::MutexLock lock(&mu_);
  auto it = watched_.find(id);
  if (it != watched_.end()) it->second.last = absl::Now();
}

void IdleWatch::Forget(uint64_t id) {
  absl::MutexLock lock(&mu_);
  watched_.erase(id);
}

uint64_t IdleWatch::cancelled() const {
  absl::MutexLock lock(&mu_);
  return cancelled_;
}

void IdleWatch::Run() {
  absl::MutexLock lock(&mu_);
  auto stopped = [this]() ABSL_SHARED_LOCKS_REQUIRED(mu_) { return stop_; };
  while (!mu_.AwaitWithTimeout(absl::Condition(&stopped), poll_)) {
    const absl::Time now = absl::Now();
    for (auto& [id, w] : watched_) {
      if (w.context != nullptr && now - w.last > idle_) {
        w.context->TryCancel();  // The handler's Read returns false; it ends the stream.
        w.context = nullptr;     // Once.
        ++cancelled_;
      }
    }
  }
}

}  // namespace rmarl
