#pragma once
// Process-wide allocator setting for processes that run many jobs (the CLI,
// and the benchmarks that fork workers or run jobs in threads).
#include <malloc.h>

namespace cafarm {

// Keep freed heap memory in the process: every job allocates and frees the
// planner's and the simulation's buffers, and glibc's default trimming gave
// the top of the heap back to the kernel after each (a brk and a TLB
// shootdown across cores each time: a quarter of a deliberative run's time
// under perf). No result depends on it. Call first thing in main.
inline void keep_freed_memory() {
  mallopt(M_TRIM_THRESHOLD, 256 * 1024 * 1024);
  mallopt(M_MMAP_THRESHOLD, 64 * 1024 * 1024);
}

}  // namespace cafarm
