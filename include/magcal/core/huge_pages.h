#pragma once
// Large arrays on transparent huge pages. The first write to each fresh 4 KiB page of an array
// costs a page fault, and on a virtual machine a fault costs microseconds: a 10^7-sample data
// set touches about 200,000 such pages. Advising the array for huge pages before it is first
// written makes that one fault per 2 MiB where the kernel allows it (THP "madvise" or
// "always"); elsewhere the advice is ignored and nothing changes.
//
// Thread-safety: stateless; may be called from any thread.

#include <cstddef>

namespace magcal {

/// Bytes of a transparent huge page on x86-64 and arm64 with 4 KiB base pages.
inline constexpr std::size_t kHugePageBytes = std::size_t{2} << 20;

/// Advises the 2 MiB-aligned pages inside [p, p + bytes) for transparent huge pages (Linux
/// madvise MADV_HUGEPAGE; a no-op elsewhere, or for a range holding no whole huge page). Call it
/// on freshly allocated memory before writing to it: pages already touched stay 4 KiB until the
/// kernel's background collapse. Never fails: it is advice.
void AdviseHugePages(void* p, std::size_t bytes);

/// Maps in at once, ready for writing, the whole 4 KiB pages inside [p, p + bytes) (Linux 5.14+
/// madvise MADV_POPULATE_WRITE: one call instead of a fault per page; a no-op elsewhere or on
/// an older kernel). Only for memory that is about to be written in full: its pages then count
/// in the resident size at once.
void PopulatePages(void* p, std::size_t bytes);

/// For a program's main(), before it allocates large arrays (glibc on Linux; a no-op elsewhere
/// and in sanitizer builds): blocks of up to 32 MiB come from the heap, which grows 64 MiB at a
/// time, keeps what is freed for reuse, and is advised for transparent huge pages. Process-wide:
/// a library never calls it; the magcal command does, first thing. The environment variable
/// MAGCAL_DEFAULT_MALLOC (any value) keeps glibc's defaults (for comparison).
void TuneHeapForLargeArrays();

/// AdviseHugePages on an Eigen-like array's storage (anything with data() and size()).
template <class Array>
void AdviseHugePagesFor(Array& a) {
  AdviseHugePages(a.data(), static_cast<std::size_t>(a.size()) * sizeof(*a.data()));
}

/// For a fresh Eigen-like array (anything with data() and size()) about to be written in full:
/// AdviseHugePages, then PopulatePages, on its storage.
template <class Array>
void PrepareForWrite(Array& a) {
  const std::size_t bytes = static_cast<std::size_t>(a.size()) * sizeof(*a.data());
  AdviseHugePages(a.data(), bytes);
  PopulatePages(a.data(), bytes);
}

}  // namespace magcal
