// Keeps glibc from returning freed tensor memory to the kernel after every update.
//
// The executables link jemalloc by default (RMARL_MALLOC in CMakeLists.txt), which keeps freed
// pages mapped by itself; this then tunes an allocator nothing uses, and matters only in a
// -DRMARL_MALLOC=system build. glibc's per-thread arenas still fault on agent threads' tensors.
//
// A learner update allocates and frees the same few hundred KB-sized tensors thousands of
// times a second. With glibc's default thresholds those blocks are mmap'd or the heap top is
// trimmed, and every reuse pays page faults (perf: 15% of an update in the kernel). Raising the
// mmap and trim thresholds keeps them in the heap: 5-8% faster updates (bench/RESULTS.md).
#ifndef RMARL_BASE_MALLOC_TUNING_H_
#define RMARL_BASE_MALLOC_TUNING_H_

namespace rmarl {

// Call once at process start, before the first large allocation. No-op off glibc.
void TuneMallocForTensors();

}  // namespace rmarl

#endif  // RMARL_BASE_MALLOC_TUNING_H_
