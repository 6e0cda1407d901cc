#include "magcal/workflow/export/export_calibration.h"

#include <cmath>

#include "magcal/core/error.h"
#include "magcal/core/format.h"
#include "magcal/estimation/model_selection.h"
#include "magcal/io/units.h"
#include "magcal/workflow/apply/level_terms.h"

namespace magcal::workflow {
namespace {

// Converts the compensation channel's S to the unit the autopilot multiplies by (A for current,
// a 0..1 fraction for throttle), or refuses.
void ConvertCompensationChannel(const ExportRequest& req, int k, const std::string& name,
                                SensorModel* model, std::vector<std::string>* units,
                                std::vector<std::string>* warnings) {
  const auto ki = static_cast<std::size_t>(k);
  const std::string recorded = (*units)[ki];
  const bool current = req.options.compensation_type == CompensationType::kCurrent;
  const char* want = current ? "a current (A, mA, cA, kA)" : "a fraction 0..1 (1, %)";
  std::string unit = recorded;
  if (!req.compensation_unit.empty()) {
    if (!recorded.empty() && recorded != req.compensation_unit) {
      throw InputError("--comp-unit " + req.compensation_unit +
                       " contradicts the unit the "
                       "calibration records for '" +
                       name + "' (" + recorded + ")");
    }
    unit = req.compensation_unit;
  }
  if (unit.empty()) {
    throw InputError("the calibration does not record the unit of channel '" + name +
                     "', and the autopilot needs " + want +
                     ": an S fitted per mA exported as per A would be 1000 times off. Give it "
                     "with --comp-unit (e.g. A or mA), or calibrate again with --aux-units");
  }
  const auto info = io::LookupUnit(unit);
  const io::Quantity q = current ? io::Quantity::kCurrent : io::Quantity::kFraction;
  if (!info || info->quantity != q) {
    throw InputError("channel '" + name + "' is in " + unit +
                     (info ? " (a " + std::string(io::ToString(info->quantity)) + ")"
                           : " (a unit magcal does not know)") +
                     ", but a " + std::string(ToString(req.options.compensation_type)) +
                     " compensation needs " + want +
                     (current ? "" : "; for a battery current use --comp-type current"));
  }
  if (info->to_base != 1.0) {
    model->s_nT_per_unit.col(k) /= info->to_base;
    warnings->push_back("S of '" + name + "' converted from nT/" + unit + " to nT/" +
                        (current ? "A" : "(0..1)") + " (x" +
                        FormatSignificant(1.0 / info->to_base) + ")");
  }
  (*units)[ki] = current ? "A" : "1";
}

}  // namespace

std::string ExportLevel(const CalibrationFile& cal, const FitResult& level,
                        const ExportRequest& request, std::vector<std::string>* warnings) {
  std::vector<std::string> local;
  if (!warnings) warnings = &local;
  if (cal.bins) {
    throw InputError("the calibration's parameters change with time (" + cal.bins->Describe() +
                     "): an export holds one constant model; calibrate without --bins, or "
                     "apply the bins with magcal apply");
  }
  if (!IsUsableFit(level)) {
    throw InputError("the " + std::string(ToString(level.level)) + " level was " +
                     std::string(ToString(level.summary.status)) +
                     (level.HasErrors() ? " with errors (see its diagnostics)" : "") +
                     ": not exported; choose another --level or calibrate again");
  }
  RefuseUnsupportedTerms(level, "the export", /*temperature_supported=*/false);
  if (level.alignment.estimated) {
    warnings->push_back(
        "the calibration's alignment rotation (vector calibration) is not exported: the "
        "exported correction gives the field in the magnetometer's axes; set the board "
        "rotation separately");
  }
  SensorModel model = level.model;
  std::vector<std::string> names = level.channel_names;
  if (names.empty()) names = cal.meta.channel_names;
  std::vector<std::string> units = cal.meta.channel_units;
  units.resize(names.size());
  ExportOptions opt = request.options;
  const bool autopilot =
      request.format == ExportFormat::kPx4 || request.format == ExportFormat::kArduPilot;
  if (autopilot && !opt.compensation_channel.empty()) {
    for (std::size_t k = 0; k < names.size(); ++k) {
      if (names[k] == opt.compensation_channel) {
        ConvertCompensationChannel(request, static_cast<int>(k), names[k], &model, &units,
                                   warnings);
      }
    }
  }
  // Say so when the coefficients exported are ones the data could not support.
  for (const Diagnostic& d : level.diagnostics) {
    if (d.severity == DiagnosticSeverity::kInfo) continue;
    if (d.code == "weak_excitation" || d.code == "unsupported_parameter" ||
        d.code == "implausible_scale" || d.code == "large_residual") {
      opt.notes.push_back(d.code + ": " + d.message);
      warnings->push_back("exported despite " + d.code + ": " + d.message);
    }
  }
  opt.channel_units = units;
  return ExportCalibration(model, names, request.format, opt);
}

}  // namespace magcal::workflow
