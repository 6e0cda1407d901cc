#include "magcal/workflow/tables/orbit_table.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "magcal/core/angles.h"
#include "magcal/core/error.h"
#include "magcal/core/time.h"
#include "magcal/orbit/sgp4.h"
#include "magcal/orbit/track.h"

namespace magcal::workflow {

std::string TleAgeWarning(const orbit::Tle& tle, double start_unix_s, double end_unix_s) {
  const double days_from_epoch =
      std::max(std::abs(start_unix_s - tle.epoch_unix_s), std::abs(end_unix_s - tle.epoch_unix_s)) /
      kSecondsPerDay;
  if (!(days_from_epoch > 30.0)) return {};
  return "propagating " + std::to_string(std::lround(days_from_epoch)) +
         " days from the TLE epoch " + FormatIso8601Utc(tle.epoch_unix_s, 0) +
         "; SGP4 errors grow by about a kilometre per day";
}

OrbitTableSummary WriteOrbitTable(const orbit::Tle& tle, const field::MagneticModel* model,
                                  const OrbitTableOptions& options, const std::string& source,
                                  io::AtomicOutputFile& out) {
  const orbit::Sgp4 sgp4(tle);
  if (sgp4.init_status() != orbit::Sgp4Status::kOk) {
    throw InputError(std::string("SGP4 cannot use this element set: ") +
                         orbit::Sgp4StatusMessage(sgp4.init_status()),
                     source);
  }
  const double start = std::isnan(options.start_unix_s) ? tle.epoch_unix_s : options.start_unix_s;
  const double period_s = kSecondsPerDay / tle.mean_motion_rev_day;
  const double end = std::isnan(options.end_unix_s) ? start + period_s : options.end_unix_s;
  const std::vector<orbit::TrackPoint> track = orbit::SampleTrack(sgp4, start, end, options.step_s);

  OrbitTableSummary s;
  // Warn once (or refuse) for dates outside the model's validity.
  if (model) {
    for (double t : {track.front().unix_s, track.back().unix_s}) {
      const std::string w = model->DateWarning(DecimalYearFromUnix(t), options.dates,
                                               "--start/--end", FormatIso8601Utc(t, 0));
      if (!w.empty()) {
        s.warnings.push_back(w);
        s.outside_validity = true;
        break;
      }
    }
  }
  const std::string age = TleAgeWarning(tle, start, end);
  if (!age.empty()) s.warnings.push_back(age);

  std::string header =
      "time_utc,unix_s,x_teme_km,y_teme_km,z_teme_km,x_ecef_km,y_ecef_km,z_ecef_km,lat_deg,"
      "lon_deg,alt_km";
  if (options.velocity) {
    header += ",vx_teme_km_s,vy_teme_km_s,vz_teme_km_s,vx_ecef_km_s,vy_ecef_km_s,vz_ecef_km_s";
  }
  if (model) header += ",bn_nT,be_nT,bd_nT,f_nT";
  out.Write(header + "\n");
  char buf[512];
  for (const orbit::TrackPoint& p : track) {
    std::string row = FormatIso8601Utc(p.unix_s, 3);
    std::snprintf(buf, sizeof buf, ",%.3f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.8f,%.8f,%.6f", p.unix_s,
                  p.r_teme_km.x(), p.r_teme_km.y(), p.r_teme_km.z(), p.r_ecef_km.x(),
                  p.r_ecef_km.y(), p.r_ecef_km.z(), p.geodetic.lat_rad * kDegPerRad,
                  std::remainder(p.geodetic.lon_rad * kDegPerRad, 360.0), p.geodetic.height_km);
    row += buf;
    if (options.velocity) {
      std::snprintf(buf, sizeof buf, ",%.9f,%.9f,%.9f,%.9f,%.9f,%.9f", p.v_teme_km_s.x(),
                    p.v_teme_km_s.y(), p.v_teme_km_s.z(), p.v_ecef_km_s.x(), p.v_ecef_km_s.y(),
                    p.v_ecef_km_s.z());
      row += buf;
    }
    if (model) {
      const field::FieldElements e = model->Evaluate(DecimalYearFromUnix(p.unix_s), p.geodetic);
      std::snprintf(buf, sizeof buf, ",%.3f,%.3f,%.3f,%.3f", e.x_nT, e.y_nT, e.z_nT, e.f_nT);
      row += buf;
    }
    out.Write(row + "\n");
    ++s.num_rows;
  }
  return s;
}

}  // namespace magcal::workflow
