// Whole fit at large N with the time and the peak memory it needs, relative to the input arrays.
//   fit_large [N = 10000000] [K = 4] [threads = 2]
// Prints the wall time of the fit, its result, and peak RSS / (bytes of raw_nT + aux + ref_nT).
#include <sys/resource.h>

#include <cstdio>
#include <cstdlib>

#include "magcal/estimation/calibrate.h"
#include "synthetic_data.h"

namespace {
double CpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
double PeakRssBytes() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) * 1024.0;  // Linux: kilobytes
}
}  // namespace

int main(int argc, char** argv) {
  const Eigen::Index n = argc > 1 ? std::atoll(argv[1]) : 10000000;
  const int k = argc > 2 ? std::atoi(argv[2]) : 4;
  const int threads = argc > 3 ? std::atoi(argv[3]) : 2;
  const magcal::Dataset data = magcal::bench::SyntheticData(n, k);
  const double input_bytes =
      static_cast<double>(data.raw_nT.size() + data.aux.size() + data.ref_nT.size()) * 8.0;
  const double rss_before = PeakRssBytes();
  const double cpu_before = CpuSeconds();
  magcal::FitOptions o;
  o.num_threads = threads;
  const magcal::FitResult fit = magcal::Calibrate(data, o);
  const double rss_after = PeakRssBytes();
  const double cpu_s = CpuSeconds() - cpu_before;
  // CPU time is the sum over threads; on an idle machine wall ≈ CPU / threads for the passes.
  std::printf(
      "N=%lld K=%d threads=%d: fit %.3f s wall, %.3f s CPU, %d LM iterations, %s, rmse %.2f nT\n",
      static_cast<long long>(n), k, threads, fit.summary.time_s, cpu_s, fit.summary.iterations,
      std::string(magcal::ToString(fit.summary.status)).c_str(), fit.rmse_after_nT);
  std::printf(
      "input arrays %.1f MB; peak RSS %.1f MB before the fit, %.1f MB after: %.3f x input\n",
      input_bytes / 1e6, rss_before / 1e6, rss_after / 1e6, rss_after / input_bytes);
  return fit.summary.IsUsable() ? 0 : 1;
}
