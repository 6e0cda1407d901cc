#include "magcal/workflow/export/export_calibration.h"

#include <cmath>

#include "magcal/core/error.h"
#include "magcal/core/format.h"
#include "magcal/estimation/model_selection.h"
#include "magcal/io/units.h"
#include "magcal/workflow/apply/level_terms.h"
#include "magcal/workflow/dataset/log_dataset.h"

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

/// A level an export can hold: one constant model, usable, no term the target cannot carry.
void CheckExportable(const CalibrationFile& cal, const FitResult& level) {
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
}

}  // namespace

std::string ExportLevel(const CalibrationFile& cal, const FitResult& level,
                        const ExportRequest& request, std::vector<std::string>* warnings) {
  std::vector<std::string> local;
  if (!warnings) warnings = &local;
  CheckExportable(cal, level);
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

namespace {

const char* AutopilotName(ExportFormat f) { return f == ExportFormat::kPx4 ? "PX4" : "ArduPilot"; }

/// The slot the calibration's sensor has in the autopilot, or -1 if the calibration does not
/// come from a flight log's magnetometer.
int CalibrationSlot(const CalibrationFile& cal, const ExportRequest& r, const io::FlightLog* log) {
  const CalibrationMetadata& m = cal.meta;
  if (m.log_instance < 0) return -1;
  if (r.format == ExportFormat::kArduPilot) return m.log_instance;  // MAG I: compass index
  const int by_id =
      log != nullptr && log->format == io::LogFormat::kULog && !m.field_columns.empty()
          ? Px4CalibrationSlot(*log, m.field_columns[0])
          : -1;
  if (by_id >= 0) return by_id;
  if (m.log_instance == 0) return 0;
  if (r.instance_given) return r.options.instance;  // the user's word, nothing to check against
  throw InputError("the calibration is of magnetometer instance " + std::to_string(m.log_instance) +
                   " (" + m.log_topic +
                   "), and the flight log does not say which CAL_MAG<n> slot holds that sensor "
                   "(PX4 matches them by CAL_MAG<n>_ID = the sensor's device_id): give the slot "
                   "with --instance N, or --log FLIGHT.ulg with the parameters");
}

/// The one channel an autopilot's compensation carries: the one chosen, else the only channel
/// with a fitted S; several and none chosen is refused.
void ChooseCompensation(const CalibrationFile& cal, const FitResult& level, ExportRequest* r,
                        std::vector<std::string>* warnings) {
  ExportOptions& o = r->options;
  std::vector<std::string> names = level.channel_names;
  if (names.empty()) names = cal.meta.channel_names;
  if (o.compensation_channel.empty()) {
    std::vector<std::size_t> fitted;
    for (std::size_t k = 0; k < names.size(); ++k) {
      const bool any = static_cast<Eigen::Index>(k) < level.model.s_nT_per_unit.cols() &&
                       level.model.s_nT_per_unit.col(static_cast<Eigen::Index>(k)).norm() > 0;
      if (any) fitted.push_back(k);
    }
    if (fitted.empty()) return;
    if (fitted.size() > 1) {
      std::string list;
      for (std::size_t k : fitted) list += (list.empty() ? "" : ", ") + names[k];
      throw InputError("the calibration has " + std::to_string(fitted.size()) +
                       " channels with a fitted S (" + list + "), and " + AutopilotName(r->format) +
                       " carries one compensation channel: choose it with --comp-channel NAME "
                       "(the others' S are dropped), or calibrate with that channel only");
    }
    o.compensation_channel = names[fitted.front()];
    warnings->push_back("channel '" + o.compensation_channel + "' exported as the " +
                        AutopilotName(r->format) +
                        " compensation (the calibration's only channel with a fitted S)");
  }
  if (r->compensation_type_given) return;
  for (std::size_t k = 0; k < names.size(); ++k) {
    if (names[k] != o.compensation_channel) continue;
    std::string unit = k < cal.meta.channel_units.size() ? cal.meta.channel_units[k] : "";
    if (unit.empty()) unit = r->compensation_unit;
    const auto info = io::LookupUnit(unit);
    if (info && info->quantity == io::Quantity::kFraction) {
      o.compensation_type = CompensationType::kThrottle;
    }
  }
}

}  // namespace

ExportOutcome RunExport(const CalibrationFile& cal, ExportRequest request,
                        const io::FlightLog* log) {
  ExportOutcome out;
  const FitResult* level = &cal.Selected();
  if (!request.level.empty()) {
    level = cal.Find(ParseModelLevel(request.level));
    if (level == nullptr) {
      throw InputError("the calibration has no level '" + request.level + "'",
                       request.options.source);
    }
  }
  const bool autopilot =
      request.format == ExportFormat::kPx4 || request.format == ExportFormat::kArduPilot;
  if (autopilot && cal.meta.log_as_logged) {
    throw InputError(
        "the calibration was fitted on MAG kept as logged (--log-as-logged: the field already "
        "corrected on board with the COMPASS_* parameters in use): its values are a change to "
        "those parameters, not absolute ones, and written as absolute parameters they would give "
        "a wrong compass. Calibrate again without --log-as-logged (the corrections undone) to "
        "export",
        request.options.source);
  }
  CheckExportable(cal, *level);
  if (autopilot) {
    const int slot = CalibrationSlot(cal, request, log);
    if (slot >= 0 && request.instance_given && request.options.instance != slot) {
      throw InputError(
          "--instance " + std::to_string(request.options.instance) +
              " is not this calibration's sensor: it was fitted on " + cal.meta.log_topic +
              " instance " + std::to_string(cal.meta.log_instance) + ", which " +
              AutopilotName(request.format) + " calibrates in slot " + std::to_string(slot) +
              ": export with --instance " + std::to_string(slot) + " (or leave it out)",
          request.options.source);
    }
    if (slot >= 0) request.options.instance = slot;
    ChooseCompensation(cal, *level, &request, &out.warnings);
  }
  out.text = ExportLevel(cal, *level, request, &out.warnings);
  out.level = std::string(ToString(level->level));
  out.instance = request.options.instance;
  out.compensation_channel = request.options.compensation_channel;
  return out;
}

}  // namespace magcal::workflow
