// Proof that Corrector::Correct and RecursiveEstimator::Update allocate nothing per sample:
// this test binary replaces the global operator new/delete with counting versions.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "magcal/realtime/corrector.h"
#include "magcal/realtime/recursive_estimator.h"
#include "magcal/sim/simulator.h"

namespace {
std::atomic<long long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(size ? size : 1);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(size ? size : 1);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace magcal {
namespace {

TEST(NoAllocation, CountingAllocatorCountsAllocations) {
  // The instrument itself must work, or the zero below proves nothing.
  const long long before = g_allocations.load();
  auto* v = new std::vector<double>(100);
  delete v;
  EXPECT_GE(g_allocations.load() - before, 2);
}

TEST(NoAllocation, CorrectorCorrect) {
  sim::PassConfig cfg;
  cfg.duration_s = 2000;
  const sim::SimulatedPass pass = sim::SimulatePass(cfg);
  const Corrector corrector(pass.truth, pass.data.aux_names);
  const double* raw = pass.data.raw_nT.data();
  const double* aux = pass.data.aux.data();
  const int k = pass.data.num_channels();
  double out[3];
  double checksum = 0;
  const long long before = g_allocations.load();
  for (int repeat = 0; repeat < 50; ++repeat) {
    for (Eigen::Index i = 0; i < pass.data.size(); ++i) {
      corrector.Correct(raw + 3 * i, aux + k * i, out);
      checksum += out[0];
    }
  }
  EXPECT_EQ(g_allocations.load() - before, 0) << "over " << 50 * pass.data.size() << " samples";
  EXPECT_TRUE(std::isfinite(checksum));
}

TEST(NoAllocation, RecursiveEstimatorUpdate) {
  sim::PassConfig cfg;
  cfg.duration_s = 2000;
  const sim::SimulatedPass pass = sim::SimulatePass(cfg);
  RecursiveEstimatorOptions options;
  options.sensor_noise_nT = pass.noise_floor_nT;
  options.bias_random_walk_nT_per_sqrt_s = 0.1;  // exercise the propagation too
  RecursiveEstimator ekf(RecursivePrior::Default(4), options);
  const int k = pass.data.num_channels();
  const long long before = g_allocations.load();
  for (Eigen::Index i = 0; i < pass.data.size(); ++i) {
    ekf.Update(pass.data.raw_nT.data() + 3 * i, pass.data.aux.data() + k * i, pass.data.ref_nT[i],
               1.0);
  }
  EXPECT_EQ(g_allocations.load() - before, 0) << "over " << pass.data.size() << " updates";
  EXPECT_EQ(ekf.summary().num_accepted, pass.data.size());
}

}  // namespace
}  // namespace magcal
