// Attitude from a real PX4 ULog (tests/io/data/logs, BSD-3, from pyulog): vehicle_attitude.q
// (Hamilton, scalar first, FRD body to NED) read as --attitude-columns topic.field names and
// interpolated onto the magnetometer's times, with the model's field vectors in NED.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <string>

#include "magcal/core/error.h"
#include "magcal/io/flight_log.h"
#include "magcal/workflow/dataset/dataset_reader.h"

namespace magcal::workflow {
namespace {

const std::string kLog = std::string(MAGCAL_LOG_DATA_DIR) + "/sample_px4_events.ulg";

DatasetOptions AttitudeOptions() {
  DatasetOptions o;
  o.reference = ReferenceSource::kModel;
  o.ref_model = "igrf";
  o.attitude_columns = {"vehicle_attitude.q[0]", "vehicle_attitude.q[1]", "vehicle_attitude.q[2]",
                        "vehicle_attitude.q[3]"};
  return o;
}

/// Rotation angle (rad) between two unit quaternions.
double Angle(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return a.angularDistance(b);
}

TEST(LogAttitude, Px4VehicleAttitudeInterpolatedOntoTheMagnetometer) {
  const LoadedDataset d = LoadDataset(kLog, AttitudeOptions());
  const Eigen::Index n = d.data.size();
  ASSERT_GT(n, 10);
  const AttitudeReference& a = d.attitude;
  ASSERT_EQ(a.size(), n);
  EXPECT_EQ(a.frame, "ned");
  EXPECT_EQ(a.convention, "scalar-first,body-to-ref,hamilton");
  EXPECT_NO_THROW(a.Validate(n, d.data.source));
  // The reference vectors are the model's at the same positions and times as the magnitudes.
  for (Eigen::Index i = 0; i < n; ++i) {
    EXPECT_NEAR(a.b_ref_nT.col(i).norm() / d.data.ref_nT[i], 1.0, 1e-12) << i;
  }
  // Each interpolated attitude lies between the log's two samples around it: its angle to
  // either is at most the angle between them (plus rounding).
  const io::FlightLog log = io::ReadFlightLog(kLog);
  const io::LogSeries* att = log.Find("vehicle_attitude");
  ASSERT_NE(att, nullptr);
  int c[4];
  for (int k = 0; k < 4; ++k) c[k] = att->Column("q[" + std::to_string(k) + "]");
  auto logged = [&](std::size_t r) {
    return Eigen::Quaterniond(att->values[c[0]][r], att->values[c[1]][r], att->values[c[2]][r],
                              att->values[c[3]][r])
        .normalized();
  };
  const io::LogSeries* mag = log.Find("sensor_mag");
  ASSERT_NE(mag, nullptr);
  const double utc_minus_boot = d.data.time_s[0] - mag->time_us[d.lines[0] - 1] * 1e-6;
  int checked = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double boot_us = (d.data.time_s[i] - utc_minus_boot) * 1e6;
    std::size_t r = 0;
    while (r + 1 < att->rows() && static_cast<double>(att->time_us[r + 1]) < boot_us) ++r;
    if (r + 1 >= att->rows()) continue;
    const Eigen::Vector4d q = a.q_ref_from_body.col(i);
    const Eigen::Quaterniond qi(q[0], q[1], q[2], q[3]);
    const double span = Angle(logged(r), logged(r + 1));
    EXPECT_LE(Angle(qi, logged(r)), span + 1e-6) << i;
    EXPECT_LE(Angle(qi, logged(r + 1)), span + 1e-6) << i;
    ++checked;
  }
  EXPECT_GT(checked, n / 2);
}

TEST(LogAttitude, ColumnsFromTwoTopicsOrAMissingFieldAreRefused) {
  DatasetOptions o = AttitudeOptions();
  o.attitude_columns[3] = "vehicle_local_position.x";
  EXPECT_THROW(LoadDataset(kLog, o), InputError);
  o = AttitudeOptions();
  o.attitude_columns[2] = "vehicle_attitude.q[7]";
  EXPECT_THROW(LoadDataset(kLog, o), InputError);
}

}  // namespace
}  // namespace magcal::workflow
