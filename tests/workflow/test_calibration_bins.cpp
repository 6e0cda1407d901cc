// The per-bin part of the calibration file: a binned fit written and read back bit for bit, and
// damaged bins refused naming the JSON path.
#include <gtest/gtest.h>

#include <string>

#include "magcal/core/error.h"
#include "magcal/estimation/binned_fit.h"
#include "magcal/sim/simulator.h"
#include "magcal/workflow/file/calibration_json.h"

namespace magcal::workflow {
namespace {

CalibrationFile BinnedFile() {
  sim::PassConfig cfg;
  cfg.duration_s = 2 * 86400.0;
  cfg.rate_hz = 0.01;
  cfg.field_model = "dipole";
  cfg.bias_drift_nT_per_day = Eigen::Vector3d(10, 0, -10);
  const sim::SimulatedPass pass = sim::SimulatePass(cfg);
  BinnedFitOptions opt;
  opt.per_bin = ParseParameterGroups("bias,angles");
  const BinnedFitResult fit =
      CalibrateBinned(pass.data, AssignTimeBins(pass.data.time_s, BinSpec::Parse("day")), opt);
  EXPECT_TRUE(fit.fit.summary.IsUsable());
  CalibrationFile f = MakeTruthFile(fit.fit.model, pass.data.aux_names, {"A", "A", "A", "A"});
  f.levels[0] = fit.fit;
  f.bins = CalibrationBins::FromFit(fit);
  return f;
}

TEST(CalibrationBins, RoundTripIsExact) {
  const CalibrationFile f = BinnedFile();
  ASSERT_EQ(f.bins->bins.size(), 2u);
  const CalibrationFile g = CalibrationFromJsonText(CalibrationToJsonText(f), "mem");
  ASSERT_TRUE(g.bins.has_value());
  EXPECT_EQ(g.bins->spec.kind, BinKind::kDays);
  EXPECT_EQ(ToString(g.bins->per_bin), "angles,bias");
  EXPECT_EQ(g.bins->per_bin_parameters, f.bins->per_bin_parameters);
  for (std::size_t j = 0; j < 2; ++j) {
    const BinFit &a = f.bins->bins[j], &b = g.bins->bins[j];
    EXPECT_EQ(a.info.label, b.info.label);
    EXPECT_EQ(a.info.begin_s, b.info.begin_s);
    EXPECT_EQ(a.info.end_s, b.info.end_s);
    EXPECT_EQ(a.info.num_samples, b.info.num_samples);
    EXPECT_EQ(a.model.Pack(), b.model.Pack());
    EXPECT_EQ(a.sigma, b.sigma);
    EXPECT_EQ(a.rmse_nT, b.rmse_nT);
  }
  EXPECT_EQ(g.bins->Find(f.bins->bins[1].info.begin_s), 1);
  EXPECT_EQ(g.bins->Find(f.bins->bins[1].info.end_s), -1);
  // A constant calibration has no bins.
  CalibrationFile c = f;
  c.bins.reset();
  EXPECT_FALSE(CalibrationFromJsonText(CalibrationToJsonText(c), "mem").bins.has_value());
}

TEST(CalibrationBins, DamagedBinsAreRefusedNamingThePath) {
  const std::string text = CalibrationToJsonText(BinnedFile());
  auto expect_refused = [&](const std::string& from, const std::string& to,
                            const std::string& path) {
    std::string t = text;
    const auto at = t.find(from, t.find("\"bins\": {"));
    ASSERT_NE(at, std::string::npos) << from;
    t.replace(at, from.size(), to);
    try {
      CalibrationFromJsonText(t, "cal.json");
      ADD_FAILURE() << "accepted " << to;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
  };
  expect_refused("\"by\": \"days\"", "\"by\": \"fortnight\"", "$.bins.by");
  expect_refused("\"per_bin\": \"angles,bias\"", "\"per_bin\": \"colour\"", "$.bins.per_bin");
  expect_refused("\"per_bin_parameters\": [", "\"per_bin_parameters\": [true,",
                 "per_bin_parameters");
  // The second bin starting before the first ends: overlapping bins.
  expect_refused("\"begin_s\": 1291248000.0", "\"begin_s\": 1291200000.0", "$.bins.list[1]");
  expect_refused("\"a\": ", "\"a\": -", "$.bins.list[0]");
}

}  // namespace
}  // namespace magcal::workflow
