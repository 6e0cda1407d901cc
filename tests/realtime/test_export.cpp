// Exports: the symmetric polar factor, and the PX4 / ArduPilot files read back through each
// autopilot's documented correction equation (written here from their sources, independently of
// the exporter) against the Corrector.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "magcal/core/error.h"
#include "magcal/realtime/corrector.h"
#include "magcal/realtime/export.h"
#include "magcal/sim/simulator.h"

namespace magcal {
namespace {

SensorModel OneChannelModel() {
  SensorModel m = sim::PassConfig::DefaultTruth();
  m.rho = 0.05;  // a visibly non-symmetric A
  m.lambda = -0.04;
  m.s_nT_per_unit = m.s_nT_per_unit.leftCols(1).eval();
  return m;
}

// name -> value from "1\t1\tNAME\tVALUE\tTYPE" (PX4) or "NAME,VALUE" (ArduPilot) lines.
std::map<std::string, double> ParseParams(const std::string& text) {
  std::map<std::string, double> out;
  std::istringstream is(text);
  std::string line;
  while (std::getline(is, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::string name, value;
    if (line.find('\t') != std::string::npos) {
      std::istringstream ls(line);
      std::string vid, cid, type;
      ls >> vid >> cid >> name >> value >> type;
      EXPECT_EQ(vid, "1");
      EXPECT_TRUE(type == "9" || type == "6") << line;
    } else {
      const auto comma = line.find(',');
      EXPECT_NE(comma, std::string::npos) << line;
      name = line.substr(0, comma);
      value = line.substr(comma + 1);
    }
    EXPECT_EQ(out.count(name), 0u) << "duplicate " << name;
    out[name] = std::stod(value);
  }
  return out;
}

TEST(SymmetricPolarFactor, FactorsAIntoRotationTimesSymmetric) {
  const Eigen::Matrix3d a = OneChannelModel().Correction();
  const SymmetricPolarForm f = SymmetricPolarFactor(a);
  EXPECT_LT((f.rotation * f.p - a).norm(), 1e-14);
  EXPECT_LT((f.rotation.transpose() * f.rotation - Eigen::Matrix3d::Identity()).norm(), 1e-14);
  EXPECT_NEAR(f.rotation.determinant(), 1.0, 1e-14);
  EXPECT_LT((f.p - f.p.transpose()).norm(), 1e-15);
  EXPECT_GT(f.p.ldlt().vectorD().minCoeff(), 0.0);
  EXPECT_GT(f.rotation_angle_rad, 0.001);  // A is not symmetric, so U is not the identity
  // P gives every magnitude A gives.
  const Eigen::Vector3d v(1.0, -2.0, 0.5);
  EXPECT_NEAR((f.p * v).norm(), (a * v).norm(), 1e-14);
  // A symmetric A is its own polar factor.
  const Eigen::Matrix3d s = f.p;
  EXPECT_LT((SymmetricPolarFactor(s).p - s).norm(), 1e-14);
  EXPECT_NEAR(SymmetricPolarFactor(s).rotation_angle_rad, 0.0, 1e-7);
  Eigen::Matrix3d reflect = Eigen::Matrix3d::Identity();
  reflect(2, 2) = -1;
  EXPECT_THROW(SymmetricPolarFactor(reflect), InputError);
}

TEST(Export, Px4FileReproducesMagnitudesThroughPx4sEquation) {
  const SensorModel m = OneChannelModel();
  const Corrector corrector(m, {"i_batt"});
  ExportOptions options;
  options.compensation_channel = "i_batt";
  options.compensation_type = CompensationType::kCurrent;
  options.instance = 1;
  const std::string text = ExportPx4Params(m, {"i_batt"}, options);
  auto p = ParseParams(text);
  ASSERT_EQ(p.count("CAL_MAG1_XOFF"), 1u);
  EXPECT_EQ(p.at("CAL_MAG_COMP_TYP"), 2.0);  // current, battery_status instance 0
  Eigen::Matrix3d scale;
  scale << p.at("CAL_MAG1_XSCALE"), p.at("CAL_MAG1_XODIAG"), p.at("CAL_MAG1_YODIAG"),  //
      p.at("CAL_MAG1_XODIAG"), p.at("CAL_MAG1_YSCALE"), p.at("CAL_MAG1_ZODIAG"),       //
      p.at("CAL_MAG1_YODIAG"), p.at("CAL_MAG1_ZODIAG"), p.at("CAL_MAG1_ZSCALE");
  const Eigen::Vector3d off(p.at("CAL_MAG1_XOFF"), p.at("CAL_MAG1_YOFF"), p.at("CAL_MAG1_ZOFF"));
  const Eigen::Vector3d comp(p.at("CAL_MAG1_XCOMP"), p.at("CAL_MAG1_YCOMP"),
                             p.at("CAL_MAG1_ZCOMP"));
  for (double current_a : {0.0, 0.4, 1.7}) {
    const Eigen::Vector3d raw_nT(26000.0, -14000.0, 31000.0);
    const Eigen::Vector3d raw_g = raw_nT / 1e5;
    const double power_ka = current_a / 1000.0;  // PX4 feeds battery current in kA
    const Eigen::Vector3d px4_g = scale * ((raw_g + power_ka * comp) - off);
    Eigen::VectorXd u(1);
    u << current_a;
    const Eigen::Vector3d ours = corrector.Correct(raw_nT, u);
    // float32 parameters: ~1e-7 relative.
    EXPECT_NEAR(px4_g.norm() * 1e5, ours.norm(), 2e-6 * ours.norm()) << current_a << " A";
  }
  EXPECT_NE(text.find("NOT CARRIED"), std::string::npos);
  EXPECT_NE(text.find("rotation of"), std::string::npos);
}

TEST(Export, ArduPilotFileReproducesMagnitudesThroughArduPilotsEquation) {
  const SensorModel m = OneChannelModel();
  const Corrector corrector(m, {"i_batt"});
  ExportOptions options;
  options.compensation_channel = "i_batt";
  options.instance = 2;  // third compass: COMPASS_OFS3_X ...
  const std::string text = ExportArduPilotParams(m, {"i_batt"}, options);
  auto p = ParseParams(text);
  ASSERT_EQ(p.count("COMPASS_OFS3_X"), 1u);
  EXPECT_EQ(p.at("COMPASS_MOTCT"), 2.0);
  Eigen::Matrix3d mat;
  mat << p.at("COMPASS_DIA3_X"), p.at("COMPASS_ODI3_X"), p.at("COMPASS_ODI3_Y"),  //
      p.at("COMPASS_ODI3_X"), p.at("COMPASS_DIA3_Y"), p.at("COMPASS_ODI3_Z"),     //
      p.at("COMPASS_ODI3_Y"), p.at("COMPASS_ODI3_Z"), p.at("COMPASS_DIA3_Z");
  const Eigen::Vector3d ofs(p.at("COMPASS_OFS3_X"), p.at("COMPASS_OFS3_Y"), p.at("COMPASS_OFS3_Z"));
  const Eigen::Vector3d mot(p.at("COMPASS_MOT3_X"), p.at("COMPASS_MOT3_Y"), p.at("COMPASS_MOT3_Z"));
  for (double current_a : {0.0, 0.4, 1.7}) {
    const Eigen::Vector3d raw_nT(-9000.0, 22000.0, -35000.0);
    const Eigen::Vector3d raw_mg = raw_nT / 100.0;
    const Eigen::Vector3d ap_mg = mat * (raw_mg + ofs) + mot * current_a;
    Eigen::VectorXd u(1);
    u << current_a;
    const Eigen::Vector3d ours = corrector.Correct(raw_nT, u);
    EXPECT_NEAR(ap_mg.norm() * 100.0, ours.norm(), 2e-6 * ours.norm()) << current_a << " A";
    // The vectors differ by the rotation U^T the form cannot carry, nothing else.
    const SymmetricPolarForm polar = SymmetricPolarFactor(m.Correction());
    EXPECT_LT((ap_mg * 100.0 - polar.rotation.transpose() * ours).norm(), 2e-6 * ours.norm());
  }
}

TEST(Export, StatesTheChannelsItCannotCarry) {
  const SensorModel m = sim::PassConfig::DefaultTruth();  // 4 channels
  const std::vector<std::string> names = {"i_px", "i_nx", "i_py", "i_ny"};
  ExportOptions options;
  options.compensation_channel = "i_py";
  const std::string px4 = ExportPx4Params(m, names, options);
  for (const char* dropped : {"i_px", "i_nx", "i_ny"}) {
    EXPECT_NE(px4.find(std::string("#      ") + dropped), std::string::npos) << dropped;
  }
  EXPECT_EQ(px4.find("#      i_py"), std::string::npos);
  // No channel chosen: compensation off, all four reported.
  const std::string ap = ExportArduPilotParams(m, names, {});
  EXPECT_NE(ap.find("COMPASS_MOTCT,0"), std::string::npos);
  EXPECT_NE(ap.find("4 telemetry channel(s)"), std::string::npos);
  options.compensation_channel = "nope";
  EXPECT_THROW(ExportPx4Params(m, names, options), InputError);
}

TEST(Export, JsonCarriesTheExactParameters) {
  const SensorModel m = sim::PassConfig::DefaultTruth();
  const std::vector<std::string> names = {"i_px", "i_nx", "i_py", "i_ny"};
  const auto j = nlohmann::json::parse(ExportCorrectorJson(m, names));
  EXPECT_EQ(j.at("schema"), "magcal-corrector/1");
  const Eigen::Matrix3d a = m.Correction();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) EXPECT_EQ(j.at("a_matrix")[r][c].get<double>(), a(r, c));
  }
  EXPECT_EQ(j.at("s_nT_per_unit").at("i_py")[1].get<double>(), m.s_nT_per_unit(1, 2));
  EXPECT_EQ(j.at("parameters").at("rho_rad").get<double>(), m.rho);
}

TEST(Export, CHeaderWithoutChannelsHasNoS) {
  // K = 0: no S array (an unused static const array would warn in C with -Wall).
  const std::string h = ExportCHeader(
      sim::PassConfig::DefaultTruth().Unpack(sim::PassConfig::DefaultTruth().Pack().head(9)), {});
  EXPECT_EQ(h.find("_s_nT_per_unit"), std::string::npos);
  EXPECT_NE(h.find("#define MAGCAL_CAL_NUM_CHANNELS 0"), std::string::npos);
  EXPECT_NE(h.find("(void)u;"), std::string::npos);
}

TEST(Export, FormatNamesAndBadOptions) {
  for (auto f : {ExportFormat::kJson, ExportFormat::kCHeader, ExportFormat::kPx4,
                 ExportFormat::kArduPilot}) {
    EXPECT_EQ(ParseExportFormat(ToString(f)), f);
  }
  EXPECT_THROW(ParseExportFormat("mavlink"), InputError);
  ExportOptions options;
  options.symbol_prefix = "9bad";
  EXPECT_THROW(ExportCHeader(SensorModel::Identity(0), {}, options), InputError);
  options = {};
  options.instance = 3;
  EXPECT_THROW(ExportArduPilotParams(SensorModel::Identity(0), {}, options), InputError);
}

}  // namespace
}  // namespace magcal
