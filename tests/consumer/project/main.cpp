// Simulates a short pass, fits it, and checks the fit reaches the noise floor: the smallest
// useful program a user of the installed library writes.
#include <cstdio>

#include "magcal/estimation/calibrate.h"
#include "magcal/sim/simulator.h"

int main() {
  magcal::sim::PassConfig config;
  config.duration_s = 3000;
  const magcal::sim::SimulatedPass pass = magcal::sim::SimulatePass(config);
  const magcal::FitResult fit = magcal::Calibrate(pass.data);
  std::printf("rmse %.1f nT (noise floor %.1f nT), status %s\n", fit.rmse_after_nT,
              pass.noise_floor_nT, std::string(magcal::ToString(fit.summary.status)).c_str());
  return fit.summary.IsUsable() && fit.rmse_after_nT < 1.1 * pass.noise_floor_nT ? 0 : 1;
}
