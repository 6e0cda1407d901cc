// AdviseHugePages marks exactly the whole 2 MiB pages inside the range it is given (the kernel
// shows the advice as the "hg" flag of the mapping in /proc/self/smaps), and nothing for a
// range holding no whole huge page.
#include <gtest/gtest.h>
#include <sys/mman.h>

#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "common/vm_flags.h"
#include "magcal/core/huge_pages.h"

namespace magcal {
namespace {

using testing::VmFlagsAt;

bool Advised(std::uintptr_t address) {
  return VmFlagsAt(address).find(" hg") != std::string::npos;
}

TEST(HugePages, AdvisesTheWholeHugePagesInsideTheRange) {
  if (!std::ifstream("/proc/self/smaps")) GTEST_SKIP() << "no /proc/self/smaps";
  constexpr std::size_t kMap = 8 * kHugePageBytes;
  void* raw = ::mmap(nullptr, kMap, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  ASSERT_NE(raw, MAP_FAILED);
  const auto base = reinterpret_cast<std::uintptr_t>(raw);
  const std::uintptr_t first = (base + kHugePageBytes - 1) & ~(std::uintptr_t{kHugePageBytes} - 1);
  // A range short of one whole aligned huge page: no advice.
  AdviseHugePages(reinterpret_cast<void*>(first + 1), kHugePageBytes);
  EXPECT_FALSE(Advised(first + kHugePageBytes / 2));
  // Four huge pages' length from an unaligned start: the three whole pages inside.
  AdviseHugePages(reinterpret_cast<void*>(first + 100), 4 * kHugePageBytes);
  EXPECT_FALSE(Advised(first)) << "the partial page before the range";
  EXPECT_TRUE(Advised(first + kHugePageBytes)) << VmFlagsAt(first + kHugePageBytes);
  EXPECT_TRUE(Advised(first + 3 * kHugePageBytes));
  EXPECT_FALSE(Advised(first + 4 * kHugePageBytes)) << "the partial page after the range";
  // The memory stays ordinary memory.
  auto* bytes = static_cast<unsigned char*>(raw);
  for (std::size_t i = 0; i < kMap; i += 4096) bytes[i] = static_cast<unsigned char>(i >> 12);
  for (std::size_t i = 0; i < kMap; i += 4096) {
    ASSERT_EQ(bytes[i], static_cast<unsigned char>(i >> 12));
  }
  AdviseHugePages(nullptr, kMap);  // ignored
  ::munmap(raw, kMap);
}

// Pages resident in [p, p + bytes), from mincore (p page-aligned).
std::size_t ResidentPages(void* p, std::size_t bytes) {
  std::vector<unsigned char> v((bytes + 4095) / 4096);
  if (::mincore(p, bytes, v.data()) != 0) return 0;
  std::size_t n = 0;
  for (unsigned char c : v) n += c & 1;
  return n;
}

TEST(HugePages, PopulateMapsInExactlyTheWholePagesInsideTheRange) {
  constexpr std::size_t kPages = 64, kPage = 4096;
  void* raw =
      ::mmap(nullptr, kPages * kPage, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  ASSERT_NE(raw, MAP_FAILED);
  ::madvise(raw, kPages * kPage, MADV_NOHUGEPAGE);  // 4 KiB pages, so that counts are exact
  EXPECT_EQ(ResidentPages(raw, kPages * kPage), 0u);
  auto* bytes = static_cast<char*>(raw);
  // From the middle of page 2 to the middle of page 12: the whole pages 3..11 (9 pages).
  PopulatePages(bytes + 2 * kPage + 100, 10 * kPage);
  const std::size_t resident = ResidentPages(raw, kPages * kPage);
  if (resident == 0) GTEST_SKIP() << "kernel without MADV_POPULATE_WRITE (Linux < 5.14)";
  EXPECT_EQ(resident, 9u);
  EXPECT_EQ(ResidentPages(bytes + 3 * kPage, 9 * kPage), 9u);
  PopulatePages(nullptr, kPages * kPage);  // ignored
  ::munmap(raw, kPages * kPage);
}

}  // namespace
}  // namespace magcal
