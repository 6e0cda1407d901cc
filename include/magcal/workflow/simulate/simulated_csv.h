#pragma once
// A simulated pass as the CSV `magcal simulate` writes: time (ISO 8601 UTC and Unix seconds),
// raw field (nT), panel currents (A), reference magnitude (nT), eclipse flag, position (ECEF km
// and WGS84 geodetic), the true field in the sensor frame (nT) and the attitude (TEME from body).

#include <string>
#include <vector>

#include "magcal/io/atomic_file.h"
#include "magcal/sim/simulator.h"

namespace magcal::workflow {

/// The column names, in order: time_utc, unix_s, bx_nT, by_nT, bz_nT, <channel>_A for each channel
/// (a channel name that declares a unit, e.g. temp_degC, as it is), bref_nT,
/// in_eclipse, ecef_x_km, ecef_y_km, ecef_z_km, lat_deg, lon_deg, alt_km, bx_true_nT,
/// by_true_nT, bz_true_nT, q_teme_from_body_w, _x, _y, _z (the attitude: scalar-first,
/// body-to-ref, Hamilton, into TEME).
std::vector<std::string> SimulatedCsvColumns(const std::vector<std::string>& channel_names);

/// Writes the pass (numbers in their shortest round-trip form). Throws InputError on write errors.
void WriteSimulatedCsv(const sim::SimulatedPass& pass, io::AtomicOutputFile& out);

/// What a simulation's settings extrapolate: a field model used outside its validity, or a TLE
/// propagated more than 30 days from its epoch. Empty for the defaults.
std::vector<std::string> SimulationWarnings(const sim::PassConfig& config);

}  // namespace magcal::workflow
