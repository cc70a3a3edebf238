// AgentPool: every task of a round runs once, on its fixed thread, after that thread's init,
// and Run returns only when all of them have finished.
#include "learner/agent_pool.h"

#include <atomic>
#include <map>
#include <set>
#include <thread>
#include <vector>

#include "absl/synchronization/mutex.h"
#include "absl/time/clock.h"
#include "gtest/gtest.h"

namespace rmarl::learner {
namespace {

TEST(AgentPoolTest, EachTaskRunsOnceOnItsOwnThreadEveryRound) {
  for (int threads : {1, 2, 3}) {
    std::atomic<int> inits{0};
    thread_local bool initialized = false;
    AgentPool pool(threads, [&] {
      initialized = true;
      ++inits;
    });
    EXPECT_EQ(pool.threads(), threads);
    std::map<int, std::thread::id> owner;  // Task -> the thread that ran it first.
    for (int round = 0; round < 20; ++round) {
      const int n = 1 + round % 5;  // Fewer and more tasks than threads.
      std::vector<int> runs(n, 0);
      std::vector<std::thread::id> ran_on(n);
      std::vector<bool> after_init(n, false);
      pool.Run(n, [&](int k) {
        ++runs[k];
        ran_on[k] = std::this_thread::get_id();
        after_init[k] = initialized;
      });
      for (int k = 0; k < n; ++k) {  // Run has returned: every task is done.
        EXPECT_EQ(runs[k], 1) << "task " << k << " round " << round;
        EXPECT_TRUE(after_init[k]);
        EXPECT_NE(ran_on[k], std::this_thread::get_id());  // Never on the caller.
        auto [it, first] = owner.emplace(k, ran_on[k]);
        EXPECT_EQ(it->second, ran_on[k]) << "task " << k << " moved thread";
        if (k >= threads) {
          EXPECT_EQ(ran_on[k], owner[k % threads]);
        }
      }
    }
    std::set<std::thread::id> distinct;
    for (const auto& [k, id] : owner) distinct.insert(id);
    EXPECT_EQ(static_cast<int>(distinct.size()), threads);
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
