#pragma once
// The simulator's configuration as JSON (`magcal simulate --config FILE`, `--print-config`):
// every PassConfig field under its own name; the sensor truth as the named parameters of the
// calibration schema ("truth": {"a": ..., "rho_rad": ..., "bias_nT": [...],
// "s_nT_per_unit": {"i_px": [...], ...}}). A key that is absent keeps the base value; an unknown
// key is an error (a typo must not be silently ignored).
//
// The orbit is either the TLE ("tle_line1", "tle_line2") or the circular orbit ("altitude_km",
// "inclination_deg", "raan_deg", "arg_latitude0_deg"): the text written names only the keys of
// the orbit in use (with empty TLE lines for the circular one), and a circular-orbit key read
// selects the circular orbit (refused beside non-empty TLE lines in the same text).

#include <string>
#include <string_view>

#include "magcal/sim/simulator.h"

namespace magcal::workflow {

/// The configuration as JSON text (2-space indented).
std::string PassConfigToJsonText(const sim::PassConfig& config);
/// `base` with the keys of `text` applied. Throws InputError naming `source` and the key.
sim::PassConfig PassConfigFromJsonText(std::string_view text, const std::string& source,
                                       const sim::PassConfig& base = {});
/// As above from a file.
sim::PassConfig ReadPassConfigJson(const std::string& path, const sim::PassConfig& base = {});

}  // namespace magcal::workflow
