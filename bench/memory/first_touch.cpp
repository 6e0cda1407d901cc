// What the first writes to a fresh block of memory cost, for each way magcal can obtain one: a
// timed run, not a Google Benchmark (each measurement needs memory no earlier repetition has
// touched, so each runs once, in a child process of its own).
//
//   first_touch [MEGABYTES...]     (default: 1.45 and 60, a one-day CSV block and a large array)
//
// Ways: glibc malloc as configured by default (4 KiB pages, a fresh mapping per large block);
// malloc after TuneHeapForLargeArrays (the magcal command's heap); an anonymous mapping
// populated at once (MAP_POPULATE); a 2 MiB-aligned mapping advised for transparent huge pages
// (AdviseHugePages). On a virtual machine the first access to each 4 KiB page can trap to the
// hypervisor: that, not the zeroing, is what the first two ways measure there.
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "magcal/core/huge_pages.h"

namespace {

enum class Way { kMalloc, kTunedHeap, kPopulated, kHugePages };
const char* Name(Way w) {
  switch (w) {
    case Way::kMalloc:
      return "malloc (glibc defaults)";
    case Way::kTunedHeap:
      return "malloc, TuneHeapForLargeArrays";
    case Way::kPopulated:
      return "mmap MAP_POPULATE";
    case Way::kHugePages:
      return "mmap 2 MiB-aligned, AdviseHugePages";
  }
  return "";
}

char* Obtain(Way w, std::size_t bytes) {
  constexpr std::size_t kHuge = magcal::kHugePageBytes;
  switch (w) {
    case Way::kMalloc:
      return static_cast<char*>(std::malloc(bytes));
    case Way::kTunedHeap:
      magcal::TuneHeapForLargeArrays();
      return static_cast<char*>(std::malloc(bytes));
    case Way::kPopulated: {
      void* p = ::mmap(nullptr, bytes, PROT_READ | PROT_WRITE,
                       MAP_PRIVATE | MAP_ANONYMOUS | MAP_POPULATE, -1, 0);
      return p == MAP_FAILED ? nullptr : static_cast<char*>(p);
    }
    case Way::kHugePages: {
      const std::size_t size = (bytes + kHuge - 1) / kHuge * kHuge;
      void* raw =
          ::mmap(nullptr, size + kHuge, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
      if (raw == MAP_FAILED) return nullptr;
      const auto at = (reinterpret_cast<std::uintptr_t>(raw) + kHuge - 1) & ~(kHuge - 1);
      magcal::AdviseHugePages(reinterpret_cast<void*>(at), size);
      return reinterpret_cast<char*>(at);
    }
  }
  return nullptr;
}

// In a child: obtain the block, write a double every 8 bytes twice, print both times.
void Measure(Way w, std::size_t bytes) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  char* p = Obtain(w, bytes);
  if (p == nullptr) {
    std::printf("%-38s failed to allocate\n", Name(w));
    return;
  }
  for (std::size_t i = 0; i + 8 <= bytes; i += 8) std::memcpy(p + i, &i, 8);
  const auto t1 = Clock::now();
  for (std::size_t i = 0; i + 8 <= bytes; i += 8) p[i] ^= 1;
  const auto t2 = Clock::now();
  const auto ms = [](auto d) { return std::chrono::duration<double, std::milli>(d).count(); };
  std::printf("%-38s first writes %8.3f ms (%6.2f ms/MB), again %7.3f ms\n", Name(w), ms(t1 - t0),
              ms(t1 - t0) / (static_cast<double>(bytes) / 1e6), ms(t2 - t1));
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<double> megabytes;
  for (int i = 1; i < argc; ++i) megabytes.push_back(std::atof(argv[i]));
  if (megabytes.empty()) megabytes = {1.45, 60.0};
  for (const double mb : megabytes) {
    if (!(mb > 0 && mb < 65536)) {
      std::fprintf(stderr, "first_touch: %s: expected megabytes in (0, 65536)\n", argv[1]);
      return 2;
    }
    const auto bytes = static_cast<std::size_t>(mb * 1e6);
    std::printf("%.2f MB block:\n", mb);
    std::fflush(stdout);
    for (Way w : {Way::kMalloc, Way::kTunedHeap, Way::kPopulated, Way::kHugePages}) {
      const pid_t child = ::fork();
      if (child == 0) {
        Measure(w, bytes);
        std::fflush(stdout);
        std::_Exit(0);
      }
      int status = 0;
      if (child < 0 || ::waitpid(child, &status, 0) != child) return 1;
    }
  }
  return 0;
}
