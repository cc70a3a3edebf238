// AgentPool: a fixed set of threads that run one round's per-agent tasks and return when all
// are done (learner.parallel_agents). Task k always runs on thread k % threads, so which thread
// does what never changes between rounds. No LibTorch here; a thread_init hook (run once on
// each thread before its first task) sets the threads' intra-op parallelism.
#ifndef RMARL_LEARNER_AGENT_POOL_H_
#define RMARL_LEARNER_AGENT_POOL_H_

#include <cstdint>
#include <functional>
#include <thread>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"

namespace rmarl::learner {

class AgentPool {
 public:
  // threads >= 1.
  AgentPool(int threads, std::function<void()> thread_init);
  ~AgentPool();
  AgentPool(const AgentPool&) = delete;
  AgentPool& operator=(const AgentPool&) = delete;

  // Runs task(k) for every k in [0, n) and returns when all have returned. One Run at a time
  // (the caller serializes rounds); task must not throw.
  void Run(int n, const std::function<void(int)>& task);
  int threads() const { return num_threads_; }

 private:
  void Loop(int t);

  absl::Mutex mu_;
  const std::function<void(int)>* task_ ABSL_GUARDED_BY(mu_) = nullptr;
  int n_ ABSL_GUARDED_BY(mu_) = 0;
  uint64_t round_ ABSL_GUARDED_BY(mu_) = 0;  // Bumped by every Run.
  int running_ ABSL_GUARDED_BY(mu_) = 0;     // Threads still in the current round.
  bool stop_ ABSL_GUARDED_BY(mu_) = false;
  const int num_threads_;  // Set before any thread starts (they read it).
  const std::function<void()> thread_init_;
  std::vector<std::thread> threads_;
};

}  // namespace rmarl::learner

#endif  // RMARL_LEARNER_AGENT_POOL_H_
