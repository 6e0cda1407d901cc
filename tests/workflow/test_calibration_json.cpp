#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>

#include "common/temp_dir.h"
#include "magcal/core/error.h"
#include "magcal/workflow/calibrate/calibration_summary.h"
#include "magcal/workflow/file/calibration_json.h"

namespace magcal::workflow {
namespace {

bool SameBits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0 || (std::isnan(a) && std::isnan(b));
}

void ExpectSameBits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const char* what) {
  ASSERT_EQ(a.rows(), b.rows()) << what;
  ASSERT_EQ(a.cols(), b.cols()) << what;
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    EXPECT_TRUE(SameBits(a.data()[i], b.data()[i]))
        << what << "[" << i << "] " << a.data()[i] << " vs " << b.data()[i];
  }
}

FitResult RandomFit(ModelLevel level, const std::vector<std::string>& ch, std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  FitResult r;
  r.level = level;
  r.channel_names = ch;
  const int k = static_cast<int>(ch.size());
  const int np = NumParameters(k);
  SensorModel m = SensorModel::Identity(k);
  m.a = 1 + 0.05 * g(rng);
  m.b = 1 + 0.05 * g(rng);
  m.c = 1 + 0.05 * g(rng);
  m.rho = 0.03 * g(rng);
  m.phi = 0.03 * g(rng);
  m.lambda = 0.03 * g(rng);
  m.bias_nT = 3000 * Eigen::Vector3d(g(rng), g(rng), g(rng));
  for (int i = 0; i < 3 * k; ++i) m.s_nT_per_unit.data()[i] = 2000 * g(rng) + 1e-7 / 3.0;
  r.model = m;
  r.parameter_names = SensorModel::ParameterNames(ch);
  for (int i = 0; i < np; ++i) r.estimated.push_back(i % 3 != 1);
  Eigen::MatrixXd j = Eigen::MatrixXd::Random(np + 3, np);
  r.covariance = j.transpose() * j / 7.0;
  r.covariance(0, 1) = std::numeric_limits<double>::quiet_NaN();  // non-finite survives as null
  r.sigma = r.covariance.diagonal().cwiseSqrt();
  r.correlation = Eigen::MatrixXd::Identity(np, np) * (1.0 / 3.0);
  r.reference = ReferenceMode::kUnknownConstant;
  r.reference_nT = 48123.456789012345;
  r.reference_sigma_nT = 0.1 + 1e-17;
  r.num_samples = 9001;
  r.rmse_before_nT = 3012.0 / 7.0;
  r.rmse_after_nT = 174.0 / 3.0;
  r.rmse_all_nT = 180.1;
  r.bic = -12345.678;
  r.outliers = {3, 17, 4000};
  r.diagnostics.push_back(
      {DiagnosticSeverity::kWarning, "coverage", "only half the sphere, \"quoted\"\n", 0.5, 0.6});
  r.summary.status = FitStatus::kConverged;
  r.summary.message = "function tolerance reached";
  r.summary.iterations = 7;
  r.summary.initial_cost = 1e9 / 3;
  r.summary.final_cost = 1e5 / 3;
  r.summary.time_s = 0.0123;
  return r;
}

TEST(CalibrationJson, RoundTripIsBitExact) {
  std::mt19937_64 rng(42);
  const std::vector<std::string> ch = {"i_px", "i_nx", "i_py", "i_ny"};
  CalibrationFile f;
  f.meta.input_file = "pass.csv";
  f.meta.input_sha256 = std::string(64, 'a');
  f.meta.channel_names = ch;
  f.meta.channel_units = {"A", "A", "A", "A"};
  f.meta.time_column = "TimeUS";
  f.meta.time_unit = "us";
  f.meta.time_offset = "2025-01-01T00:00:00Z";
  f.meta.position_columns = {"lat_deg", "lon_deg", "alt_m"};
  f.meta.position_units = "deg,m";
  f.meta.reference_model = "igrf";
  f.meta.skipped_lines = {17, 4711};
  f.meta.duplicate_rows_dropped = 3;
  f.meta.rows_sorted = true;
  f.meta.field_columns = {"bx", "by", "bz"};
  f.meta.field_unit = io::FieldUnit::kMicrotesla;
  f.meta.field_scale_to_nT = 1000;
  f.meta.reference_source = ReferenceSource::kConstant;
  f.meta.reference_constant_nT = 48500.25;
  for (ModelLevel l :
       {ModelLevel::kBias, ModelLevel::kBiasScale, ModelLevel::kConstant, ModelLevel::kFull}) {
    f.levels.push_back(RandomFit(l, ch, rng));
  }
  f.selected = 2;
  testing::TempDir dir;
  const std::string path = dir.File("cal.json");
  WriteCalibrationJson(f, path);
  const CalibrationFile g = ReadCalibrationJson(path);
  EXPECT_EQ(g.selected, 2);
  EXPECT_EQ(g.meta.kind, CalibrationKind::kCalibration);
  EXPECT_FALSE(g.meta.magcal_version.empty());
  EXPECT_FALSE(g.meta.created_utc.empty());
  EXPECT_EQ(g.meta.channel_names, ch);
  EXPECT_EQ(g.meta.channel_units, f.meta.channel_units);
  EXPECT_EQ(g.meta.time_column, "TimeUS");
  EXPECT_EQ(g.meta.time_unit, "us");
  EXPECT_EQ(g.meta.time_offset, f.meta.time_offset);
  EXPECT_EQ(g.meta.position_columns, f.meta.position_columns);
  EXPECT_EQ(g.meta.position_units, "deg,m");
  EXPECT_EQ(g.meta.reference_model, "igrf");
  EXPECT_EQ(g.meta.skipped_lines, f.meta.skipped_lines);
  EXPECT_EQ(g.meta.duplicate_rows_dropped, 3u);
  EXPECT_TRUE(g.meta.rows_sorted);
  EXPECT_EQ(g.meta.field_unit, io::FieldUnit::kMicrotesla);
  EXPECT_EQ(g.meta.reference_constant_nT, 48500.25);
  EXPECT_EQ(g.meta.input_sha256, f.meta.input_sha256);
  ASSERT_EQ(g.levels.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    const FitResult &a = f.levels[i], &b = g.levels[i];
    EXPECT_EQ(a.level, b.level);
    ExpectSameBits(a.model.Pack(), b.model.Pack(), "parameters");
    ExpectSameBits(a.sigma, b.sigma, "sigma");
    ExpectSameBits(a.covariance, b.covariance, "covariance");
    ExpectSameBits(a.correlation, b.correlation, "correlation");
    EXPECT_EQ(a.estimated, b.estimated);
    EXPECT_EQ(a.parameter_names, b.parameter_names);
    EXPECT_EQ(a.reference, b.reference);
    EXPECT_TRUE(SameBits(a.reference_nT, b.reference_nT));
    EXPECT_TRUE(SameBits(a.reference_sigma_nT, b.reference_sigma_nT));
    EXPECT_EQ(a.num_samples, b.num_samples);
    EXPECT_TRUE(SameBits(a.rmse_before_nT, b.rmse_before_nT));
    EXPECT_TRUE(SameBits(a.rmse_after_nT, b.rmse_after_nT));
    EXPECT_TRUE(SameBits(a.bic, b.bic));
    EXPECT_EQ(a.outliers, b.outliers);
    ASSERT_EQ(b.diagnostics.size(), 1u);
    EXPECT_EQ(b.diagnostics[0].message, a.diagnostics[0].message);
    EXPECT_EQ(b.diagnostics[0].severity, DiagnosticSeverity::kWarning);
    EXPECT_EQ(b.summary.status, a.summary.status);
    EXPECT_EQ(b.summary.iterations, 7);
    EXPECT_TRUE(SameBits(a.summary.initial_cost, b.summary.initial_cost));
  }
  // Writing what was read gives the same text (apart from nothing: version and time are kept).
  EXPECT_EQ(CalibrationToJsonText(g), testing::ReadAll(path));
}

TEST(CalibrationJson, StagedRecordRoundTrips) {
  std::mt19937_64 rng(5);
  CalibrationFile f;
  f.meta.channel_names = {"i_bat"};
  f.meta.channel_units = {"A"};
  f.meta.field_columns = {"bx", "by", "bz"};
  f.levels.push_back(RandomFit(ModelLevel::kFull, f.meta.channel_names, rng));
  StagedFitRecord& st = f.meta.staged;
  st.prior_file = "ground.json";
  st.prior_sha256 = std::string(64, 'b');
  st.prior_level = "constant";
  st.dropped_prior_channels = {"i_esc"};
  st.channels_not_in_prior = {"i_bat"};
  st.hold = ParseParameterGroups("shape,bias");
  st.fixed = {ParseFixedParameter("tau_s=0.1"), ParseFixedParameter("s_x_i_bat")};
  const CalibrationFile g = CalibrationFromJsonText(CalibrationToJsonText(f), "mem");
  const StagedFitRecord& h = g.meta.staged;
  EXPECT_EQ(h.prior_file, st.prior_file);
  EXPECT_EQ(h.prior_sha256, st.prior_sha256);
  EXPECT_EQ(h.prior_level, "constant");
  EXPECT_EQ(h.dropped_prior_channels, st.dropped_prior_channels);
  EXPECT_EQ(h.channels_not_in_prior, st.channels_not_in_prior);
  EXPECT_EQ(ToString(h.hold), "scale,angles,bias");
  ASSERT_EQ(h.fixed.size(), 2u);
  EXPECT_EQ(h.fixed[0].name, "tau_s");
  ASSERT_TRUE(h.fixed[0].value.has_value());
  EXPECT_TRUE(SameBits(*h.fixed[0].value, 0.1));
  EXPECT_FALSE(h.fixed[1].value.has_value());
  // Without a staged fit the key is absent (files stay as they were).
  f.meta.staged = {};
  EXPECT_EQ(CalibrationToJsonText(f).find("\"staged\""), std::string::npos);
}

TEST(CalibrationJson, MatrixOffsetFormMatchesTheModel) {
  std::mt19937_64 rng(7);
  CalibrationFile f;
  f.meta.channel_names = {"u"};
  f.levels.push_back(RandomFit(ModelLevel::kFull, {"u"}, rng));
  const SensorModel& m = f.levels[0].model;
  // The matrix form as written, read back from the text.
  const nlohmann::json j = nlohmann::json::parse(CalibrationToJsonText(f));
  const nlohmann::json& mo = j.at("levels").at(0).at("matrix_offset");
  Eigen::Matrix3d a;
  Eigen::Vector3d offset;
  Eigen::Vector3d s;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) a(r, c) = mo.at("a_matrix").at(r).at(c).get<double>();
    offset[r] = mo.at("offset_nT").at(r).get<double>();
    ASSERT_EQ(mo.at("s_nT_per_unit").at(r).size(), 1u);
    s[r] = mo.at("s_nT_per_unit").at(r).at(0).get<double>();
  }
  // a_matrix is T^-1 of the named parameters (the Foster-Elkaim form), T the lower-triangular
  // matrix of the scale factors and non-orthogonality angles.
  Eigen::Matrix3d t = Eigen::Matrix3d::Zero();
  t(0, 0) = m.a;
  t(1, 0) = m.b * std::sin(m.rho);
  t(1, 1) = m.b * std::cos(m.rho);
  t(2, 0) = m.c * std::sin(m.lambda);
  t(2, 1) = m.c * std::sin(m.phi) * std::cos(m.lambda);
  t(2, 2) = m.c * std::cos(m.phi) * std::cos(m.lambda);
  EXPECT_TRUE((a * t).isApprox(Eigen::Matrix3d::Identity(), 1e-14)) << a * t;
  EXPECT_EQ(offset, m.bias_nT);
  EXPECT_EQ(s, m.s_nT_per_unit.col(0));
  // The stated convention B = a_matrix (raw - offset - S u) is what the model corrects.
  const Eigen::Vector3d raw(21000.0, -13000.0, 38000.0);
  Eigen::VectorXd u(1);
  u << 0.4;
  EXPECT_TRUE((a * (raw - offset - s * u[0])).isApprox(m.Correct(raw, u), 1e-14));
  EXPECT_EQ(mo.at("convention").get<std::string>(),
            "B_nT = a_matrix * (raw_nT - offset_nT - s_nT_per_unit * u)");
}

TEST(CalibrationJson, RefusesMalformedFiles) {
  testing::TempDir dir;
  auto expect = [&](const std::string& text, const std::string& part) {
    const std::string p = dir.Write("x.json", text);
    try {
      ReadCalibrationJson(p);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
    }
  };
  expect("", "empty");
  expect("{ not json", "malformed JSON");
  expect("{\"schema\": \"something-else/1\"}", "schema");
  std::mt19937_64 rng(1);
  CalibrationFile f;
  f.levels.push_back(RandomFit(ModelLevel::kConstant, {}, rng));
  std::string good = CalibrationToJsonText(f);
  std::string bad = good;
  bad.replace(bad.find("\"bias_nT\""), 9, "\"bias_XX\"");
  expect(bad, "bias_nT");
  std::string neg = good;
  const auto at = neg.find("\"a\": ");
  neg.insert(at + 5, "-");
  expect(neg, "not a valid sensor model");
  EXPECT_THROW(ReadCalibrationJson(dir.File("missing.json")), InputError);
}

// The metadata enums are written under the names files have always carried, each name read back
// to its value; an unknown name is refused naming the JSON path and the valid names.
TEST(CalibrationJson, MetadataEnumsKeepTheirJsonNames) {
  std::mt19937_64 rng(3);
  CalibrationFile f;
  f.levels.push_back(RandomFit(ModelLevel::kConstant, {}, rng));
  const std::pair<ReferenceSource, const char*> sources[] = {
      {ReferenceSource::kNone, "none"},
      {ReferenceSource::kColumn, "column"},
      {ReferenceSource::kConstant, "constant"},
      {ReferenceSource::kUnknownConstant, "unknown-constant"},
      {ReferenceSource::kModel, "model"},
      {ReferenceSource::kSimulated, "simulated"}};
  for (const auto& [source, name] : sources) {
    f.meta.reference_source = source;
    const std::string text = CalibrationToJsonText(f);
    EXPECT_NE(text.find(std::string("\"source\": \"") + name + "\""), std::string::npos) << name;
    EXPECT_EQ(CalibrationFromJsonText(text, "t").meta.reference_source, source) << name;
    EXPECT_EQ(ParseReferenceSource(name), source);
  }
  const std::pair<io::FieldUnit, const char*> units[] = {{io::FieldUnit::kNanotesla, "nT"},
                                                         {io::FieldUnit::kMicrotesla, "uT"},
                                                         {io::FieldUnit::kMilligauss, "mG"},
                                                         {io::FieldUnit::kGauss, "G"}};
  for (const auto& [unit, name] : units) {
    f.meta.field_unit = unit;
    f.meta.field_scale_to_nT = io::NanoteslaPerUnit(unit);
    const std::string text = CalibrationToJsonText(f);
    EXPECT_NE(text.find(std::string("\"unit\": \"") + name + "\""), std::string::npos) << name;
    EXPECT_EQ(CalibrationFromJsonText(text, "t").meta.field_unit, unit) << name;
  }
  f.meta.kind = CalibrationKind::kTruth;
  std::string text = CalibrationToJsonText(f);
  EXPECT_NE(text.find("\"kind\": \"truth\""), std::string::npos);
  text.replace(text.find("\"kind\": \"truth\""), 15, "\"kind\": \"guess\"");
  try {
    CalibrationFromJsonText(text, "t");
    ADD_FAILURE() << "an unknown kind was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("$.kind"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("calibration, truth"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ParseReferenceSource("field-model"), InputError);
}

TEST(CalibrationJson, TruthFile) {
  const SensorModel m = SensorModel::Identity(2);
  const CalibrationFile f = MakeTruthFile(m, {"a", "b"}, {"A", "A"});
  EXPECT_EQ(f.meta.kind, CalibrationKind::kTruth);
  const CalibrationFile g = CalibrationFromJsonText(CalibrationToJsonText(f), "t");
  EXPECT_EQ(g.Selected().model.Pack(), m.Pack());
  EXPECT_EQ(g.meta.kind, CalibrationKind::kTruth);
}

TEST(CalibrationSummary, SelectsLowestBicAmongUsableFits) {
  std::mt19937_64 rng(3);
  std::vector<FitResult> v;
  for (double bic : {10.0, -5.0, -20.0, -30.0}) {
    v.push_back(RandomFit(ModelLevel::kConstant, {}, rng));
    v.back().bic = bic;
  }
  v[3].summary.status = FitStatus::kFailed;
  v[2].diagnostics.push_back({DiagnosticSeverity::kError, "coverage", "no", 0, 0});
  EXPECT_EQ(SelectBestLevel(v), 1);
  // The accuracy table's angle: 903 nT at 50 µT is 1.03°, at 20 µT 2.59° (Springmann &
  // Cutler's 1.0–2.6°).
  EXPECT_NEAR(AngularAccuracyDeg(903, 50000), 1.0348, 1e-3);
  EXPECT_NEAR(AngularAccuracyDeg(903, 20000), 2.587, 1e-3);
}

}  // namespace
}  // namespace magcal::workflow
