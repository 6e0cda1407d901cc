// TuneHeapForLargeArrays (its own test program: it changes the process's allocator): blocks of
// a few MiB then come from heap memory advised for huge pages (the "hg" flag of the mapping in
// /proc/self/smaps), and a block freed is reused by the next of its size instead of being
// unmapped and mapped afresh.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include "common/vm_flags.h"
#include "magcal/core/huge_pages.h"

namespace magcal {
namespace {

using testing::VmFlagsAt;

TEST(HeapTuning, LargeBlocksComeFromReusedHugePageHeap) {
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__) || !defined(__GLIBC__)
  GTEST_SKIP() << "a sanitizer's or another allocator: the tuning is off";
#else
  if (!std::ifstream("/proc/self/smaps")) GTEST_SKIP() << "no /proc/self/smaps";
  if (std::getenv("MAGCAL_DEFAULT_MALLOC") != nullptr) GTEST_SKIP() << "MAGCAL_DEFAULT_MALLOC";
  // Untuned, glibc maps a 4 MiB block of its own (not advised).
  void* before = std::malloc(4 << 20);
  ASSERT_NE(before, nullptr);
  EXPECT_EQ(VmFlagsAt(reinterpret_cast<std::uintptr_t>(before) + (2 << 20)).find(" hg"),
            std::string::npos);
  std::free(before);

  TuneHeapForLargeArrays();
  for (const std::size_t bytes : {std::size_t{1} << 20, std::size_t{20} << 20}) {
    auto* p = static_cast<char*>(std::malloc(bytes));
    ASSERT_NE(p, nullptr);
    std::memset(p, 1, bytes);
    const auto mid = reinterpret_cast<std::uintptr_t>(p) + bytes / 2;
    EXPECT_NE(VmFlagsAt(mid).find(" hg"), std::string::npos) << bytes << ": " << VmFlagsAt(mid);
    const auto where = reinterpret_cast<std::uintptr_t>(p);
    std::free(p);
    void* again = std::malloc(bytes);
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(again), where) << bytes << ": the block is reused";
    std::free(again);
  }
#endif
}

}  // namespace
}  // namespace magcal
