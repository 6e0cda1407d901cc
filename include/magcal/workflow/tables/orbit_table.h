#pragma once
// An orbit as a table (`magcal orbit`): a TLE propagated with SGP4/SDP4 over a time span, as CSV
// of time, TEME and ECEF position (km), geodetic latitude/longitude (deg) and altitude (km),
// optionally the velocities (km/s), and the model field there (NED and F, nT).

#include <string>
#include <vector>

#include "magcal/field/magnetic_model.h"
#include "magcal/io/atomic_file.h"
#include "magcal/orbit/tle.h"

namespace magcal::workflow {

/// The span and the columns. Defaults: from the TLE epoch, one orbital period, every 60 s.
struct OrbitTableOptions {
  double start_unix_s = 0.0;  ///< first time, Unix UTC s; NaN: the TLE epoch
  double end_unix_s = 0.0;    ///< last time, Unix UTC s; NaN: one orbital period after the start
  double step_s = 60.0;       ///< time step, s (> 0)
  bool velocity = false;      ///< also write the TEME and ECEF velocities
  /// Dates outside the field model's validity: kAllow evaluates them (a warning), kError refuses.
  field::DatePolicy dates = field::DatePolicy::kAllow;
};

/// What was written.
struct OrbitTableSummary {
  std::size_t num_rows = 0;
  bool outside_validity = false;  ///< the span reaches outside the field model's validity
  /// A date outside the model's validity; a span far (> 30 days) from the TLE epoch.
  std::vector<std::string> warnings;
};

/// The warning for propagating `tle` between two times (Unix UTC s) more than 30 days from its
/// epoch (a TLE is a fit to a few days of tracking); "" otherwise.
std::string TleAgeWarning(const orbit::Tle& tle, double start_unix_s, double end_unix_s);

/// Propagates `tle` and writes the table to `out`; `model` may be null (no field columns).
/// `source` names the TLE file in messages. Throws InputError if SGP4 cannot use the element
/// set or fails within the span, or for a date refused by `options.dates`.
OrbitTableSummary WriteOrbitTable(const orbit::Tle& tle, const field::MagneticModel* model,
                                  const OrbitTableOptions& options, const std::string& source,
                                  io::AtomicOutputFile& out);

}  // namespace magcal::workflow
