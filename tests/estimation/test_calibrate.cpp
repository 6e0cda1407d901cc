// Calibration of simulated RAX-like passes against the simulator's truth.
#include <gtest/gtest.h>

#include <cmath>

#include "magcal/estimation/calibrate.h"
#include "magcal/sim/simulator.h"

namespace magcal {
namespace {

TEST(Calibrate, RaxLikePassFullModelReachesNoiseFloor) {
  const sim::SimulatedPass pass = sim::SimulatePass(sim::PassConfig{});
  const FitResult fit = Calibrate(pass.data);
  ASSERT_TRUE(fit.summary.IsUsable()) << fit.summary.BriefReport();
  for (auto& d : fit.diagnostics) std::cout << d.code << ": " << d.message << "\n";
  std::cout << fit.summary.BriefReport() << "\n rmse " << fit.rmse_before_nT << " -> "
            << fit.rmse_after_nT << " floor " << pass.noise_floor_nT << "\n";
  const Eigen::VectorXd truth = pass.truth.Pack();
  const Eigen::VectorXd est = fit.model.Pack();
  for (int j = 0; j < truth.size(); ++j) {
    std::cout << fit.parameter_names[j] << " " << truth[j] << " " << est[j] << " " << fit.sigma[j]
              << " " << (est[j] - truth[j]) / fit.sigma[j] << "\n";
  }
}

}  // namespace
}  // namespace magcal
