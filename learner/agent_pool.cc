#include "learner/agent_pool.h"

#include <utility>

namespace rmarl::learner {

AgentPool::AgentPool(int threads, std::function<void()> thread_init)
    : num_threads_(threads), thread_init_(std::move(thread_init)) {
  threads_.reserve(threads);
  for (int t = 0; t < threads; ++t) threads_.emplace_back([this] { Loop(); });
}

AgentPool::~AgentPool() {
  {
    absl::MutexLock lock(&mu_);
    stop_ = true;
  }
  for (std::thread& t : threads_) t.join();
}

void AgentPool::Run(int n, const std::function<void(int)>& task, absl::Span<const int> after) {
  absl::MutexLock lock(&mu_);
  task_ = &task;
  after_.assign(n, -1);
  for (int k = 0; k < n && k < static_cast<int>(after.size()); ++k) after_[k] = after[k];
  started_.assign(n, 0);
  done_.assign(n, 0);
  unstarted_ = unfinished_ = n;
  auto finished = [this]() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) { return unfinished_ == 0; };
  mu_.Await(absl::Condition(&finished));
  task_ = nullptr;
}

int AgentPool::NextReady() const {
  for (size_t k = 0; k < started_.size(); ++k) {
    if (!started_[k] && (after_[k] < 0 || done_[after_[k]])) return static_cast<int>(k);
  }
  return -1;
}

void AgentPool::Loop() {
  if (thread_init_) thread_init_();
  mu_.Lock();
  for (;;) {
    // Work is there when some task is ready; a task that is not started but not ready either
    // waits for a running one, whose end wakes this thread again.
    auto work = [this]() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) {
      return stop_ || (unstarted_ > 0 && NextReady() >= 0);
    };
    mu_.Await(absl::Condition(&work));
    if (stop_) break;
    const int k = NextReady();
    started_[k] = 1;
    --unstarted_;
    const std::function<void(int)>* task = task_;
    mu_.Unlock();
    (*task)(k);
    mu_.Lock();
    done_[k] = 1;
    --unfinished_;
  }
  mu_.Unlock();
}

}  // namespace rmarl::learner
