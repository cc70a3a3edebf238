// AtomicMax: raise an atomic to at least `value`, never lower it, from any number of threads.
#ifndef RMARL_BASE_ATOMIC_MAX_H_
#define RMARL_BASE_ATOMIC_MAX_H_

#include <atomic>

namespace rmarl {

// Sets *target = max(*target, value) atomically; returns the value it holds afterwards.
template <typename T>
T AtomicMax(std::atomic<T>* target, T value) {
  T seen = target->load(std::memory_order_relaxed);
  while (seen < value &&
         !target->compare_exchange_weak(seen, value, std::memory_order_relaxed)) {
  }
  return seen < value ? value : seen;
}

}  // namespace rmarl

#endif  // RMARL_BASE_ATOMIC_MAX_H_
