// AgentPool: a fixed set of threads that run one round's tasks (learner.parallel_agents) and
// return when all are done. Tasks may wait for one other task; a free thread takes the
// lowest-numbered task that is ready, so the order of numbers is the order of priority. No
// LibTorch here; a thread_init hook (run once on each thread before its first task) sets the
// threads' intra-op parallelism.
#ifndef RMARL_LEARNER_AGENT_POOL_H_
#define RMARL_LEARNER_AGENT_POOL_H_

#include <cstdint>
#include <functional>
#include <thread>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"
#include "absl/types/span.h"

namespace rmarl::learner {

class AgentPool {
 public:
  // threads >= 1.
  AgentPool(int threads, std::function<void()> thread_init);
  ~AgentPool();
  AgentPool(const AgentPool&) = delete;
  AgentPool& operator=(const AgentPool&) = delete;

  // Runs task(k) for every k in [0, n) on the pool's threads (never on the caller's) and
  // returns when all have returned. With `after` (n entries), task k starts only once task
  // after[k] has returned (-1: no wait; after[k] < k). One Run at a time; task must not throw.
  void Run(int n, const std::function<void(int)>& task, absl::Span<const int> after = {});
  int threads() const { return num_threads_; }

 private:
  void Loop();
  // The lowest-numbered task not started whose dependency is done; -1 if none.
  int NextReady() const ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);

  absl::Mutex mu_;
  const std::function<void(int)>* task_ ABSL_GUARDED_BY(mu_) = nullptr;
  std::vector<int> after_ ABSL_GUARDED_BY(mu_);
  std::vector<char> started_ ABSL_GUARDED_BY(mu_), done_ ABSL_GUARDED_BY(mu_);
  int unstarted_ ABSL_GUARDED_BY(mu_) = 0;  // Tasks of this round no thread has taken.
  int unfinished_ ABSL_GUARDED_BY(mu_) = 0;  // Tasks of this round not returned.
  bool stop_ ABSL_GUARDED_BY(mu_) = false;
  const int num_threads_;  // Set before any thread starts.
  const std::function<void()> thread_init_;
  std::vector<std::thread> threads_;
};

}  // namespace rmarl::learner

#endif  // RMARL_LEARNER_AGENT_POOL_H_
