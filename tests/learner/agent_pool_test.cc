// AgentPool: every task of a round runs once, on a pool thread after that thread's init, never
// before the task it waits for, and Run returns only when all of them have finished.
#include "learner/agent_pool.h"

#include <algorithm>
#include <atomic>
#include <memory>
#include <set>
#include <thread>
#include <vector>

#include "absl/synchronization/mutex.h"
#include "absl/time/clock.h"
#include "gtest/gtest.h"

namespace rmarl::learner {
namespace {

TEST(AgentPoolTest, EachTaskRunsOnceAfterItsDependencyEveryRound) {
  for (int threads : {1, 2, 3}) {
    std::atomic<int> inits{0};
    thread_local bool initialized = false;
    auto pool = std::make_unique<AgentPool>(threads, [&] {
      initialized = true;
      ++inits;
    });
    EXPECT_EQ(pool->threads(), threads);
    std::set<std::thread::id> used;
    for (int round = 0; round < 30; ++round) {
      const int n = 1 + round % 7;  // Fewer and more tasks than threads.
      std::vector<int> after(n, -1);
      for (int k = 1; k < n; k += 2) after[k] = k - 1;  // Odd tasks wait for the one before.
      absl::Mutex mu;
      int clock = 0;
      std::vector<int> runs(n, 0), began(n, -1), ended(n, -1);
      std::vector<std::thread::id> ran_on(n);
      // One byte per task, written outside the lock: distinct elements are distinct memory
      // locations. (std::vector<bool> packs them into shared words, and two threads setting
      // neighbouring bits at once could lose one: a data race that failed this test.)
      std::vector<char> after_init(n, 0);
      pool->Run(n, [&](int k) {
        {
          absl::MutexLock lock(&mu);
          began[k] = clock++;
        }
        ++runs[k];
        ran_on[k] = std::this_thread::get_id();
        after_init[k] = initialized ? 1 : 0;
        absl::MutexLock lock(&mu);
        ended[k] = clock++;
      }, after);
      for (int k = 0; k < n; ++k) {  // Run has returned: every task is done.
        EXPECT_EQ(runs[k], 1) << "task " << k << " round " << round;
        EXPECT_GE(ended[k], 0);
        EXPECT_EQ(after_init[k], 1) << "task " << k << " round " << round;
        EXPECT_NE(ran_on[k], std::this_thread::get_id());  // Never on the caller.
        if (after[k] >= 0) {
          EXPECT_GT(began[k], ended[after[k]]) << "task " << k;
        }
        used.insert(ran_on[k]);
      }
    }
    EXPECT_LE(static_cast<int>(used.size()), threads);
    pool.reset();  // Joins the threads: each ran its init, even one that never got a task.
    EXPECT_EQ(inits.load(), threads);
  }
}

TEST(AgentPoolTest, RunWaitsForTheSlowestTaskAndTasksOverlap) {
  AgentPool pool(2, nullptr);
  absl::Mutex mu;
  int inside = 0, most = 0, arrived = 0;
  bool slow_done = false;
  pool.Run(2, [&](int k) {
    {
      absl::MutexLock lock(&mu);
      most = std::max(most, ++inside);
      ++arrived;
      // Each task waits (5 s at most) for the other to arrive: run serially, the first would
      // leave before the second came in, and `most` would stay 1.
      auto both = [&] { return arrived == 2; };
      mu.AwaitWithTimeout(absl::Condition(&both), absl::Seconds(5));
      --inside;
    }
    if (k == 1) {
      absl::SleepFor(absl::Milliseconds(50));
      absl::MutexLock lock(&mu);
      slow_done = true;
    }
  });
  absl::MutexLock lock(&mu);
  EXPECT_TRUE(slow_done);
  EXPECT_EQ(most, 2);
}

}  // namespace
}  // namespace rmarl::learner
