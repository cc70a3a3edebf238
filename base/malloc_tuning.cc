#include "base/malloc_tuning.h"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace rmarl {

void TuneMallocForTensors() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 32 << 20);  // glibc's maximum; larger blocks (replay rows) still mmap.
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
#endif
}

}  // namespace rmarl
