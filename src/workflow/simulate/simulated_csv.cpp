#include "magcal/workflow/simulate/simulated_csv.h"

#include <cmath>

#include "magcal/core/angles.h"
#include "magcal/core/time.h"
#include "magcal/field/magnetic_model.h"
#include "magcal/geo/wgs84.h"
#include "magcal/io/csv_writer.h"
#include "magcal/io/units.h"
#include "magcal/orbit/tle.h"
#include "magcal/workflow/tables/orbit_table.h"

namespace magcal::workflow {

std::vector<std::string> SimulatedCsvColumns(const std::vector<std::string>& channel_names) {
  std::vector<std::string> c = {"time_utc", "unix_s", "bx_nT", "by_nT", "bz_nT"};
  // Channels carry their unit in the name (the panel currents are in A; a name that declares a
  // unit, e.g. temp_degC, is kept), so that calibrate records it and exports convert it.
  for (const std::string& name : channel_names) {
    const io::ColumnUnit cu = io::SplitColumnUnit(name);
    c.push_back(cu.unit || !cu.unit_text.empty() ? name : name + "_A");
  }
  for (const char* n :
       {"bref_nT", "in_eclipse", "ecef_x_km", "ecef_y_km", "ecef_z_km", "lat_deg", "lon_deg",
        "alt_km", "bx_true_nT", "by_true_nT", "bz_true_nT", "q_teme_from_body_w",
        "q_teme_from_body_x", "q_teme_from_body_y", "q_teme_from_body_z"}) {
    c.emplace_back(n);
  }
  return c;
}

void WriteSimulatedCsv(const sim::SimulatedPass& pass, io::AtomicOutputFile& out) {
  const Dataset& d = pass.data;
  out.Write(io::HeaderLine(SimulatedCsvColumns(d.aux_names)));
  std::string line;
  for (Eigen::Index i = 0; i < d.size(); ++i) {
    line.clear();
    const double t = d.time_s.size() ? d.time_s[i] : static_cast<double>(i);
    line += FormatIso8601Utc(t, 3);
    line += ',';
    io::AppendNumber(&line, t);
    for (int k = 0; k < 3; ++k) {
      line += ',';
      io::AppendNumber(&line, d.raw_nT(k, i));
    }
    for (Eigen::Index k = 0; k < d.aux.rows(); ++k) {
      line += ',';
      io::AppendNumber(&line, d.aux(k, i));
    }
    line += ',';
    io::AppendNumber(&line, d.ref_nT.size() ? d.ref_nT[i] : std::nan(""));
    line += ',';
    line += (static_cast<std::size_t>(i) < pass.in_eclipse.size() &&
             pass.in_eclipse[static_cast<std::size_t>(i)])
                ? '1'
                : '0';
    const Eigen::Vector3d r = pass.r_ecef_km.col(i);
    for (int k = 0; k < 3; ++k) {
      line += ',';
      io::AppendNumber(&line, r[k]);
    }
    const geo::Geodetic g = geo::EcefToGeodetic(r);
    line += ',';
    io::AppendNumber(&line, g.lat_rad * kDegPerRad);
    line += ',';
    io::AppendNumber(&line, g.lon_rad * kDegPerRad);
    line += ',';
    io::AppendNumber(&line, g.height_km);
    for (int k = 0; k < 3; ++k) {
      line += ',';
      io::AppendNumber(&line, pass.b_sensor_nT(k, i));
    }
    for (int k = 0; k < 4; ++k) {
      line += ',';
      io::AppendNumber(&line, pass.q_teme_from_body(k, i));
    }
    line += '\n';
    out.Write(line);
  }
}

std::vector<std::string> SimulationWarnings(const sim::PassConfig& config) {
  std::vector<std::string> out;
  const double end_unix_s = config.start_unix_s + config.duration_s;
  if (config.field_model != "dipole") {
    const field::MagneticModel model = field::MagneticModel::BuiltinOrFile(config.field_model);
    for (double t : {config.start_unix_s, end_unix_s}) {
      const std::string w = model.DateWarning(DecimalYearFromUnix(t), field::DatePolicy::kAllow, "",
                                              FormatIso8601Utc(t, 0));
      if (!w.empty()) {
        out.push_back(w);
        break;
      }
    }
  }
  if (config.UsesTle()) {
    const std::string w = TleAgeWarning(orbit::Tle::Parse(config.tle_line1, config.tle_line2),
                                        config.start_unix_s, end_unix_s);
    if (!w.empty()) out.push_back(w);
  }
  return out;
}

}  // namespace magcal::workflow
