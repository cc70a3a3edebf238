#include "learner/agent_pool.h"

#include <utility>

namespace rmarl::learner {

AgentPool::AgentPool(int threads, std::function<void()> thread_init)
    : num_threads_(threads), thread_init_(std::move(thread_init)) {
  threads_.reserve(threads);
  for (int t = 0; t < threads; ++t) threads_.emplace_back([this, t] { Loop(t); });
}

AgentPool::~AgentPool() {
  {
    absl::MutexLock lock(&mu_);
    stop_ = true;
  }
  for (std::thread& t : threads_) t.join();
}

void AgentPool::Run(int n, const std::function<void(int)>& task) {
  absl::MutexLock lock(&mu_);
  task_ = &task;
  n_ = n;
  running_ = threads();
  ++round_;
  auto done = [this]() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) { return running_ == 0; };
  mu_.Await(absl::Condition(&done));
  task_ = nullptr;
}

void AgentPool::Loop(int t) {
  if (thread_init_) thread_init_();
  const int stride = threads();
  uint64_t seen = 0;
  for (;;) {
    const std::function<void(int)>* task;
    int n;
    {
      absl::MutexLock lock(&mu_);
      auto ready = [this, &seen]() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) {
        return stop_ || round_ != seen;
      };
      mu_.Await(absl::Condition(&ready));
      if (stop_) return;
      seen = round_;
      task = task_;
      n = n_;
    }
    for (int k = t; k < n; k += stride) (*task)(k);
    absl::MutexLock lock(&mu_);
    --running_;
  }
}

}  // namespace rmarl::learner
