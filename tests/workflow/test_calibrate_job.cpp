// The calibrate job against simulation truth: the noise bias of the magnitude fit on an ensemble
// of seeded passes with a noisy (MEMS-like) sensor, and the request's own checks.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "magcal/sim/simulator.h"
#include "magcal/workflow/calibrate/calibrate_job.h"

namespace magcal::workflow {
namespace {

/// The plain and the noise-bias-corrected outcome of the job on a simulated pass (one thread).
struct BothFits {
  CalibrateOutcome corrected, plain;
};
BothFits FitBoth(const sim::SimulatedPass& pass) {
  CalibrationMetadata meta;
  meta.reference_source = ReferenceSource::kColumn;
  meta.channel_names = pass.data.aux_names;
  CalibrateRequest request;
  request.fit.num_threads = 1;
  BothFits out;
  out.corrected = RunCalibrate(request, pass.data, meta);
  request.correct_noise_bias = false;
  out.plain = RunCalibrate(request, pass.data, meta);
  return out;
}

// 12 passes, 1500 nT white noise per axis (no quantisation), 18,000 samples each. The bias of
// the plain fit's scale factors, in units of beta = sigma^2/R^2 (R the RMS reference), is about
// 2: the mean term E|B + n| - |B| = sigma^2/|B| (1 beta) and the correlation of the Jacobian with
// the noise (about as much; docs/estimation.md, "Noise bias"). The job's correction removes the
// mean term: the difference between the two fits is 1 beta, and sigma comes from the residual.
TEST(CalibrateJob, NoiseBiasMeanTermRemovedOnAnEnsemble) {
  constexpr int kSeeds = 12;
  constexpr double kNoise_nT = 1500.0;
  double plain_sum = 0.0, corrected_sum = 0.0, sigma_ratio_sum = 0.0;
  int n = 0;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    sim::PassConfig config;
    config.seed = static_cast<std::uint64_t>(seed);
    config.noise_nT = kNoise_nT;
    config.quantization_nT = 0.0;
    config.rate_hz = 2.0;
    const sim::SimulatedPass pass = sim::SimulatePass(config);
    const double r_rms =
        std::sqrt(pass.data.ref_nT.squaredNorm() / static_cast<double>(pass.data.ref_nT.size()));
    const double beta = kNoise_nT * kNoise_nT / (r_rms * r_rms);
    const auto [corrected, plain] = FitBoth(pass);
    ASSERT_TRUE(corrected.usable && plain.usable) << seed;
    EXPECT_EQ(plain.Selected().noise_variance_nT2, 0.0);
    sigma_ratio_sum += std::sqrt(corrected.Selected().noise_variance_nT2) / kNoise_nT;
    const Eigen::VectorXd truth = pass.truth.Pack();
    for (int axis = 0; axis < 3; ++axis) {  // a, b, c
      plain_sum += (plain.Selected().model.Pack()[axis] - truth[axis]) / beta;
      corrected_sum += (corrected.Selected().model.Pack()[axis] - truth[axis]) / beta;
      ++n;
    }
  }
  const double plain_bias = plain_sum / n, corrected_bias = corrected_sum / n;
  // Per seed and axis the spread is about 0.5 beta: the means have a standard error near 0.1.
  EXPECT_GT(plain_bias, 1.6) << plain_bias;
  EXPECT_LT(plain_bias, 3.2) << plain_bias;
  EXPECT_NEAR(plain_bias - corrected_bias, 1.0, 0.3) << plain_bias << " " << corrected_bias;
  EXPECT_NEAR(sigma_ratio_sum / kSeeds, 1.0, 0.03);
}

// At the default simulation's noise (60 nT) on 9000 samples the bias is far below the 1 sigma: no refit, and
// the result is the plain fit's, bit for bit.
TEST(CalibrateJob, NoRefitWhereTheNoiseBiasIsNegligible) {
  const auto [a, b] = FitBoth(sim::SimulatePass(sim::PassConfig{}));
  EXPECT_EQ(a.Selected().noise_variance_nT2, 0.0);
  EXPECT_EQ(a.Selected().model.Pack(), b.Selected().model.Pack());
}

TEST(CalibrateJob, RequestErrorsNameTheOption) {
  CalibrateRequest r;
  r.level = "fancy";
  try {
    r.Validate();
    ADD_FAILURE();
  } catch (const RequestError& e) {
    EXPECT_EQ(e.option(), "level");
    EXPECT_EQ(OptionFlag(e.option()), "--level");
  }
  r.level = "";
  r.bins = "day";
  r.fit.estimate_bias_drift = true;
  try {
    r.Validate();
    ADD_FAILURE();
  } catch (const RequestError& e) {
    EXPECT_EQ(e.option(), "drift");
    EXPECT_EQ(std::string(e.message()), "is an alternative to bins/bin_column: give one");
    EXPECT_EQ(e.CliMessage(), "is an alternative to --bins/--bin-column: give one");
  }
}

}  // namespace
}  // namespace magcal::workflow
