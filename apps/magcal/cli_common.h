#pragma once
// Flag handling shared by the subcommands: the data-set flags (columns, units, telemetry,
// reference), list parsing and failure reporting. Header-only: apps/magcal/CMakeLists.txt compiles
// main.cpp and the cmd_*.cpp files only.

#include <CLI/CLI.hpp>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "magcal/core/text.h"
#include "magcal/workflow/calibrate/calibrate_request.h"
#include "magcal/workflow/dataset/dataset_reader.h"

namespace magcal::cli {

/// Thrown by a command that could not do its job after it has printed why: main() turns it into
/// exit code 1 (kExitFailure). Output files are never left behind (io::AtomicOutputFile).
class CommandFailure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

using magcal::SplitList;  // "a,b,c" -> {"a","b","c"} (core/text.h)

/// The flags that say how to read a data set, bound to a CLI11 subcommand.
struct DatasetFlags {
  std::string field_columns;
  std::string units;
  double counts_scale_nT = 0.0;
  bool no_unit_check = false;
  std::string time_column;
  std::string time_units;
  std::string time_offset;
  std::string aux;
  std::string aux_units;
  bool skip_bad_rows = false;
  std::string telemetry;
  std::string telemetry_time_column;
  double max_gap_s = 0.0;
  // Reference (only when registered with reference flags).
  std::string ref_column;
  double ref_constant_nT = 0.0;
  bool ref_unknown = false;
  std::string ref_model;
  std::string tle;
  std::string sat;
  double tle_max_age_days = 14.0;
  std::string position_columns;
  std::string position_units;
  // Flight logs.
  std::string log_topic;
  int log_instance = 0;
  bool log_as_logged = false;

  /// Registers the flags on `cmd`; `reference` adds the --ref-* flags, `aux` the --aux flag.
  void Register(CLI::App* cmd, bool reference, bool aux = true);
  /// The DatasetOptions the flags describe. Throws CLI::ValidationError (exit 2) for
  /// contradictory reference flags or a missing one when `require_reference`.
  workflow::DatasetOptions Resolve(bool require_reference) const;
};

/// Prints each warning as "magcal: warning: ..." on stderr.
void PrintWarnings(const std::vector<std::string>& warnings);
void PrintDatasetNotes(const workflow::LoadedDataset& d);

// ---- implementation ----

inline void DatasetFlags::Register(CLI::App* cmd, bool reference, bool with_aux) {
  cmd->add_option("--field-columns", field_columns,
                  "field columns x,y,z (default: detect bx,by,bz / mag_x,... / b_x,...)");
  cmd->add_option("--units", units,
                  "field unit: nT, uT, mG, G or counts (default: the columns' suffix, e.g. bx_uT, "
                  "else nT)");
  cmd->add_option("--counts-scale", counts_scale_nT, "nT per count, with --units counts");
  cmd->add_flag("--no-unit-check", no_unit_check,
                "accept a median |B| outside 1000..500000 nT (lab data)");
  cmd->add_option(
      "--time-column", time_column,
      "time column, seconds or ISO 8601 UTC (default: detect unix_s, time_s, time, ...)");
  cmd->add_option("--time-units", time_units,
                  "unit of numeric times: s, ms, us, ns (default: from the column name, e.g. "
                  "time_us, TimeUS; else s)");
  cmd->add_option("--time-offset", time_offset,
                  "UTC of time zero for relative (boot) times: ISO 8601 or Unix seconds");
  if (with_aux) {
    cmd->add_option("--aux", aux, "telemetry channels of the time-varying bias, e.g. i_px,i_nx");
    cmd->add_option("--aux-units", aux_units,
                    "units of the --aux channels, e.g. A,mA (default: from the names, e.g. "
                    "i_bat_mA, \"current [A]\")");
  }
  cmd->add_flag("--skip-bad-rows", skip_bad_rows,
                "skip rows with an empty, malformed or NaN cell (reported with their lines) "
                "instead of refusing the file");
  cmd->add_option("--telemetry", telemetry,
                  "second CSV with the --aux channels at another rate, merged by time");
  cmd->add_option("--telemetry-time-column", telemetry_time_column,
                  "time column of the telemetry CSV (default: detect)");
  cmd->add_option("--max-gap", max_gap_s,
                  "largest telemetry gap interpolated across, s (default 0: 3 x median spacing)");
  cmd->add_option("--log-topic", log_topic,
                  "flight log: magnetometer topic / message (default sensor_mag for PX4, MAG for "
                  "ArduPilot; see docs/logs.md)");
  cmd->add_option("--log-instance", log_instance,
                  "flight log: magnetometer instance (ULog multi id, DataFlash I; default 0)");
  cmd->add_flag("--log-as-logged", log_as_logged,
                "ArduPilot log: keep MAG as logged (default: undo the COMPASS_* corrections)");
  if (!reference) return;
  cmd->add_option("--ref-column", ref_column,
                  "reference |B| column (unit from its suffix, e.g. bref_nT)");
  cmd->add_option("--ref-constant", ref_constant_nT, "reference |B| constant (nT), e.g. 48500");
  cmd->add_flag("--ref-unknown", ref_unknown,
                "|B| constant but unknown (ground data): fit the shape, estimate |B|");
  cmd->add_option("--ref-model", ref_model,
                  "geomagnetic model: igrf, wmm or a coefficient file, at positions from columns "
                  "or --tle");
  cmd->add_option("--tle", tle,
                  "TLE file: positions from SGP4 at each sample's time (--ref-model)");
  cmd->add_option("--sat", sat,
                  "the satellite of a multi-satellite TLE file: name or catalogue number");
  cmd->add_option("--tle-max-age", tle_max_age_days,
                  "refuse a TLE whose epoch is more than this many days from the data "
                  "(default 14; warning beyond 3; 0 = never refuse)");
  cmd->add_option("--position-columns", position_columns,
                  "latitude,longitude,height or ECEF x,y,z (default: detect lat,lon,alt / "
                  "ecef_x,... with unit suffixes, e.g. lat_deg,lon_deg,alt_m)");
  cmd->add_option("--position-units", position_units,
                  "units of the positions, e.g. deg,m or rad,km or m (default: from the names)");
}

inline workflow::DatasetOptions DatasetFlags::Resolve(bool require_reference) const {
  workflow::DatasetOptions o;
  o.field_columns = SplitList(field_columns);
  o.units = units;
  o.counts_scale_nT = counts_scale_nT;
  o.check_units = !no_unit_check;
  o.time_column = time_column;
  o.time_units = time_units;
  o.time_offset = time_offset;
  o.aux_columns = SplitList(aux);
  o.aux_units = SplitList(aux_units);
  o.skip_bad_rows = skip_bad_rows;
  o.tle_satellite = sat;
  o.tle_max_age_days = tle_max_age_days;
  o.position_units = position_units;
  o.telemetry_file = telemetry;
  o.telemetry_time_column = telemetry_time_column;
  o.max_gap_s = max_gap_s;
  o.log_topic = log_topic;
  o.log_instance = log_instance;
  o.log_as_logged = log_as_logged;
  o.tle_file = tle;
  if (!ref_model.empty()) o.position_columns = SplitList(position_columns);
  try {
    workflow::ChooseReference(ref_column, ref_constant_nT, ref_unknown, ref_model,
                              require_reference, &o);
  } catch (const workflow::RequestError& e) {
    throw CLI::ValidationError(workflow::OptionFlag(e.option()), e.CliMessage());
  }
  std::string why;
  if (!o.IsValid(&why)) throw CLI::ValidationError("options", why);
  return o;
}

inline void PrintWarnings(const std::vector<std::string>& warnings) {
  for (const auto& w : warnings) std::cerr << "magcal: warning: " << w << "\n";
}

/// Prints what a data set's reader says it read (a flight log's topic, samples, time span,
/// telemetry and position sources) as "magcal: FILE: ..." on stderr, then its warnings.
inline void PrintDatasetNotes(const workflow::LoadedDataset& d) {
  for (const auto& n : d.notes) std::cerr << "magcal: " << d.meta.input_file << ": " << n << "\n";
  PrintWarnings(d.warnings);
}

}  // namespace magcal::cli
