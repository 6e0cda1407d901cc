#include "magcal/core/huge_pages.h"

#include <cstdint>
#include <cstdlib>

#if defined(__linux__)
#include <sys/mman.h>
#include <unistd.h>
#endif
#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace magcal {

void AdviseHugePages(void* p, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  if (p == nullptr || bytes < kHugePageBytes) return;
  const auto begin = reinterpret_cast<std::uintptr_t>(p);
  const std::uintptr_t mask = ~(std::uintptr_t{kHugePageBytes} - 1);
  const std::uintptr_t first = (begin + kHugePageBytes - 1) & mask;
  const std::uintptr_t last = (begin + bytes) & mask;
  if (last > first) ::madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
#else
  (void)p;
  (void)bytes;
#endif
}

void PopulatePages(void* p, std::size_t bytes) {
#if defined(__linux__)
#ifndef MADV_POPULATE_WRITE
  constexpr int MADV_POPULATE_WRITE = 23;  // Linux 5.14 (uapi asm-generic/mman-common.h)
#endif
  constexpr std::uintptr_t kPage = 4096;
  if (p == nullptr || bytes < kPage) return;
  const auto begin = reinterpret_cast<std::uintptr_t>(p);
  const std::uintptr_t first = (begin + kPage - 1) & ~(kPage - 1);
  const std::uintptr_t last = (begin + bytes) & ~(kPage - 1);
  // EINVAL from a kernel without it: the pages then fault in as they are written.
  if (last > first) ::madvise(reinterpret_cast<void*>(first), last - first, MADV_POPULATE_WRITE);
#else
  (void)p;
  (void)bytes;
#endif
}

// Why: glibc serves each block of 128 KiB or more from a fresh mapping of 4 KiB pages and
// unmaps it when freed, so every large temporary costs a fault per 4 KiB page, again and again;
// on a virtual machine each costs microseconds (a one-day fit's arrays are ~1,700 such pages).
// Served from the heap instead (up to 32 MiB; larger arrays keep their own mappings, which the
// readers advise themselves), with the heap grown 64 MiB at a time, kept when freed, and its
// fresh part advised for huge pages, the same memory costs one fault per 2 MiB, once. This is
// what glibc's own tunables glibc.malloc.{mmap_threshold,top_pad,trim_threshold,hugetlb} do
// from the environment; a program cannot set those after start-up. Measured (one day at 1 Hz,
// 9 MB CSV, perf stat -r 15): 77 -> 60 ms wall, 100 -> 80 ms CPU, peak RSS 22 -> 25 MB; the
// first writes to fresh blocks by each way: build/bench/first_touch.
void TuneHeapForLargeArrays() {
#if defined(__GLIBC__) && defined(__linux__) && defined(MADV_HUGEPAGE) && \
    !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
  if (std::getenv("MAGCAL_DEFAULT_MALLOC") != nullptr) return;  // glibc's defaults, for comparison
  ::mallopt(M_MMAP_THRESHOLD, 32 << 20);
  ::mallopt(M_TRIM_THRESHOLD, 256 << 20);
  ::mallopt(M_TOP_PAD, 64 << 20);
  // A block larger than any free space grows the heap by itself plus the top pad; that fresh
  // range, up to the new break, is advised. (The next growth gets a mapping of its own: brk
  // extends only a mapping of the same flags. So 80 MiB of heap are on huge pages, reused.)
  constexpr std::uintptr_t kProbe = std::uintptr_t{16} << 20;
  void* probe = std::malloc(kProbe);
  const auto at = reinterpret_cast<std::uintptr_t>(probe);
  const auto top = reinterpret_cast<std::uintptr_t>(::sbrk(0));
  // Only if the block is in the heap just below the break (not in a mapping of its own).
  // From the huge page the block starts in (its used head keeps its 4 KiB pages).
  const std::uintptr_t from = at & ~(std::uintptr_t{kHugePageBytes} - 1);
  if (probe != nullptr && top > at && top - at <= kProbe + (std::uintptr_t{128} << 20)) {
    AdviseHugePages(reinterpret_cast<void*>(from), top - from);
  }
  std::free(probe);
#endif
}

}  // namespace magcal
