#pragma once
// Parameters for flight code: a C header with the parameters as constants and a
// reference correction function, PX4 and ArduPilot parameter files in their names, units and
// sign conventions, and a compact JSON of the correction. Each function returns the text.
//
// PX4 and ArduPilot apply a *symmetric* 3×3 matrix. This library's A = T⁻¹ is lower-triangular;
// magnitudes determine A only up to a rotation on the left (|Q·A·v| = |A·v|), so the export uses
// the symmetric polar factor P = (AᵀA)^½ = Uᵀ·A (A = U·P, U a rotation): it gives every
// magnitude exactly as A does, and vectors rotated by Uᵀ (its angle is reported in the output).
// docs/realtime.md cites the PX4 and ArduPilot sources the conventions were checked against.

#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

#include "magcal/core/sensor_model.h"

namespace magcal {

enum class ExportFormat {
  kJson,       ///< compact JSON of the correction (schema "magcal-corrector/1")
  kCHeader,    ///< C99 header: constants and a static inline correction function
  kPx4,        ///< QGroundControl parameter file for PX4 (CAL_MAGn_*, gauss)
  kArduPilot,  ///< ArduPilot parameter file (COMPASS_*, milligauss)
};
std::string_view ToString(ExportFormat format);  ///< "json", "c-header", "px4", "ardupilot"
/// Parses the names above; throws InputError naming the accepted ones otherwise.
ExportFormat ParseExportFormat(std::string_view name);

/// What the autopilot multiplies its compensation coefficients by.
enum class CompensationType {
  kThrottle,  ///< throttle, 0..1 (the channel must be in that unit)
  kCurrent,   ///< battery current (the channel must be in A)
};
std::string_view ToString(CompensationType type);  ///< "throttle", "current"
CompensationType ParseCompensationType(std::string_view name);

/// Options of the exports. Plain struct with documented defaults.
struct ExportOptions {
  /// Prefix of every identifier in the C header (a C identifier).
  std::string symbol_prefix = "magcal_cal";
  /// Which magnetometer: PX4 CAL_MAG<instance>_*, ArduPilot COMPASS_OFS_* (0), OFS2_* (1),
  /// OFS3_* (2). 0..3 for PX4, 0..2 for ArduPilot.
  int instance = 0;
  /// The one telemetry channel PX4 / ArduPilot compensation is given (their form carries one);
  /// empty: no compensation is exported (and every channel is reported as dropped).
  std::string compensation_channel;
  CompensationType compensation_type = CompensationType::kCurrent;
  /// PX4 only: battery_status instance the current comes from (0 or 1; CAL_MAG_COMP_TYP 2 or 3).
  int px4_battery_instance = 0;
  /// Name of the calibration's source (a file), written into comments.
  std::string source;
  /// Units of the channels (K entries or empty; "" = unknown), written beside the channel names
  /// (C header, JSON). The exporters do not convert: the workflow layer (workflow/export_calibration.h)
  /// converts the compensation channel to the autopilot's unit before calling them.
  std::vector<std::string> channel_units;
  /// Notes written into the output (comments; a "notes" array in JSON), e.g. coefficients the
  /// data could not support.
  std::vector<std::string> notes;

  bool IsValid(std::string* why = nullptr) const;
};

/// The symmetric polar factor of an invertible A with positive determinant: A = U·P with U a
/// rotation and P symmetric positive definite.
struct SymmetricPolarForm {
  Eigen::Matrix3d p = Eigen::Matrix3d::Identity();         ///< symmetric factor (dimensionless)
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< U
  double rotation_angle_rad = 0.0;                         ///< angle of U
};
/// Throws InputError if A is not finite or det(A) ≤ 0.
SymmetricPolarForm SymmetricPolarFactor(const Eigen::Matrix3d& a);

/// The text of `model` (channels named `channel_names`, K names or empty) in `format`. Throws
/// InputError for an invalid model or options (e.g. a compensation channel the model lacks).
std::string ExportCalibration(const SensorModel& model,
                              const std::vector<std::string>& channel_names, ExportFormat format,
                              const ExportOptions& options = {});

std::string ExportCHeader(const SensorModel& model, const std::vector<std::string>& channel_names,
                          const ExportOptions& options = {});
std::string ExportPx4Params(const SensorModel& model, const std::vector<std::string>& channel_names,
                            const ExportOptions& options = {});
std::string ExportArduPilotParams(const SensorModel& model,
                                  const std::vector<std::string>& channel_names,
                                  const ExportOptions& options = {});
std::string ExportCorrectorJson(const SensorModel& model,
                                const std::vector<std::string>& channel_names,
                                const ExportOptions& options = {});

}  // namespace magcal
