#include "magcal/workflow/dataset/reference_model.h"

#include <algorithm>
#include <cmath>
#include <string_view>
#include <vector>

#include "magcal/core/angles.h"
#include "magcal/core/error.h"
#include "magcal/core/format.h"
#include "magcal/core/statistics.h"
#include "magcal/core/time.h"
#include "magcal/field/magnetic_model.h"
#include "magcal/field/reference.h"
#include "magcal/geo/wgs84.h"
#include "magcal/io/columns.h"
#include "magcal/io/csv_reader.h"
#include "magcal/io/units.h"
#include "magcal/orbit/sgp4.h"
#include "magcal/orbit/tle.h"
#include "magcal/orbit/track.h"

namespace magcal::workflow {
namespace {

struct Candidate {
  PositionColumns::Kind kind;
  std::array<std::vector<std::string_view>, 3> bases;
  bool needs_unit;  // x,y,z are only positions when they carry a length unit
};

const std::vector<Candidate>& Candidates() {
  static const std::vector<Candidate> kCandidates = {
      {PositionColumns::Kind::kGeodetic,
       {{{"lat", "latitude", "gps_lat"},
         {"lon", "lng", "long", "longitude", "gps_lon", "gps_lng"},
         {"alt", "altitude", "height", "alt_ellipsoid", "alt_msl", "gps_alt"}}},
       false},
      {PositionColumns::Kind::kEcef,
       {{{"ecef_x", "r_ecef_x"}, {"ecef_y", "r_ecef_y"}, {"ecef_z", "r_ecef_z"}}},
       false},
      {PositionColumns::Kind::kEcef, {{{"x"}, {"y"}, {"z"}}}, true},
  };
  return kCandidates;
}

bool Among(const std::string& base, const std::vector<std::string_view>& names) {
  for (auto n : names) {
    if (base == n) return true;
  }
  return false;
}

// Units of the columns: from the names, overridden (never contradicted) by --position-units.
void ResolveUnits(PositionColumns* pc, const std::string& units, const std::string& source) {
  std::optional<io::UnitInfo> angle, length;
  for (int k = 0; k < 3; ++k) {
    const io::ColumnUnit cu = io::SplitColumnUnit(pc->names[k]);
    if (!cu.unit) continue;
    const bool is_angle = pc->kind == PositionColumns::Kind::kGeodetic && k < 2;
    const io::Quantity want = is_angle ? io::Quantity::kAngle : io::Quantity::kLength;
    if (cu.unit->quantity != want) {
      throw InputError("position column '" + pc->names[k] + "' declares the unit " +
                           std::string(cu.unit->symbol) + ", not a unit of " +
                           std::string(io::ToString(want)),
                       source);
    }
    auto& slot = is_angle ? angle : length;
    if (slot && slot->symbol != cu.unit->symbol) {
      throw InputError("the position columns declare different units (" + pc->names[0] + ", " +
                           pc->names[1] + ", " + pc->names[2] + ")",
                       source);
    }
    slot = cu.unit;
  }
  std::optional<io::UnitInfo> angle_flag, length_flag;
  std::string token;
  for (std::size_t i = 0; i <= units.size(); ++i) {
    if (i < units.size() && units[i] != ',') {
      token.push_back(units[i]);
      continue;
    }
    if (token.empty()) continue;
    const auto u = io::LookupUnit(token);
    if (!u || (u->quantity != io::Quantity::kAngle && u->quantity != io::Quantity::kLength)) {
      throw InputError("'" + token + "' is not an angle (" + io::UnitSymbols(io::Quantity::kAngle) +
                           ") or length (" + io::UnitSymbols(io::Quantity::kLength) + ") unit",
                       "--position-units");
    }
    (u->quantity == io::Quantity::kAngle ? angle_flag : length_flag) = u;
    token.clear();
  }
  auto merge = [&](std::optional<io::UnitInfo>& name, const std::optional<io::UnitInfo>& flag,
                   const char* what) {
    if (!flag) return;
    if (name && name->symbol != flag->symbol) {
      throw InputError("contradictory position units: the column names say " +
                           std::string(name->symbol) + " for the " + what +
                           " but --position-units says " + std::string(flag->symbol) +
                           "; drop the flag or rename the columns",
                       source);
    }
    name = flag;
  };
  merge(angle, angle_flag, "angles");
  merge(length, length_flag, "lengths");
  pc->angle_unit_explicit = angle_flag.has_value();
  if (pc->kind == PositionColumns::Kind::kGeodetic) {
    if (!angle) angle = io::LookupUnit("deg");
    pc->angle_unit = std::string(angle->symbol);
    pc->deg_per_angle_unit = angle->to_base;
  }
  if (!length) {
    const std::string col =
        pc->kind == PositionColumns::Kind::kGeodetic ? pc->names[2] : pc->names[0];
    throw InputError("the position column '" + col +
                         "' has no unit, and metres and kilometres are both common: name it "
                         "with a unit (alt_m, alt_km, alt_ft, \"alt [m]\") or pass "
                         "--position-units m|km|ft",
                     source);
  }
  pc->length_unit = std::string(length->symbol);
  pc->km_per_length_unit = length->to_base;
}

}  // namespace

std::string PositionColumns::UnitsText() const {
  return kind == Kind::kGeodetic ? angle_unit + "," + length_unit : length_unit;
}

PositionColumns FindPositionColumns(const std::vector<std::string>& header,
                                    const std::vector<std::string>& requested,
                                    const std::string& units, const std::string& source) {
  PositionColumns pc;
  if (!requested.empty()) {
    if (requested.size() != 3) {
      throw InputError("expected three position columns", "--position-columns");
    }
    for (int k = 0; k < 3; ++k) {
      pc.index[k] = io::FindName(header, requested[k]);
      if (pc.index[k] < 0) {
        throw InputError("missing position column '" + requested[k] + "'", source, 0, requested[k]);
      }
      pc.names[k] = header[static_cast<std::size_t>(pc.index[k])];
    }
    const std::string b0 = io::SplitColumnUnit(requested[0]).base;
    pc.kind = Among(b0, Candidates()[0].bases[0]) ? PositionColumns::Kind::kGeodetic
                                                  : PositionColumns::Kind::kEcef;
    ResolveUnits(&pc, units, source);
    return pc;
  }
  std::vector<io::ColumnUnit> split;
  for (const auto& h : header) split.push_back(io::SplitColumnUnit(h));
  for (const Candidate& c : Candidates()) {
    bool all = true;
    for (int k = 0; k < 3 && all; ++k) {
      pc.index[k] = -1;
      for (std::size_t i = 0; i < split.size(); ++i) {
        const bool unit_ok =
            !c.needs_unit || (split[i].unit && split[i].unit->quantity == io::Quantity::kLength);
        if (unit_ok && Among(split[i].base, c.bases[k])) {
          pc.index[k] = static_cast<int>(i);
          pc.names[k] = header[i];
          break;
        }
      }
      all = pc.index[k] >= 0;
    }
    if (!all) continue;
    pc.kind = c.kind;
    ResolveUnits(&pc, units, source);
    return pc;
  }
  throw InputError(
      "no position columns for the field model: expected lat,lon,alt with units "
      "(lat_deg,lon_deg,alt_m or alt_km) or ecef_x,ecef_y,ecef_z with a length unit "
      "(ecef_x_km), or name them with --position-columns, or give --tle",
      source);
}

namespace {

/// The median speed (km/s) between neighbouring positions in time order (geodetic deg, deg, km
/// columns), over at most ~4096 evenly spaced pairs; 0 if no two samples differ in time.
double MedianNeighbourSpeed(const Eigen::Matrix3Xd& p, const Eigen::VectorXd& unix_s) {
  const Eigen::Index n = p.cols();
  std::vector<Eigen::Index> order(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) order[static_cast<std::size_t>(i)] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](Eigen::Index a, Eigen::Index b) { return unix_s[a] < unix_s[b]; });
  auto ecef = [&](Eigen::Index i) {
    return geo::GeodeticToEcef({p(0, i) * kRadPerDeg, p(1, i) * kRadPerDeg, p(2, i)});
  };
  const std::size_t step = std::max<std::size_t>(1, order.size() / 4096);
  std::vector<double> speeds;
  for (std::size_t k = step; k < order.size(); k += step) {
    const Eigen::Index a = order[k - 1], b = order[k];
    const double dt = unix_s[b] - unix_s[a];
    if (dt > 0) speeds.push_back((ecef(b) - ecef(a)).norm() / dt);
  }
  return Median(std::move(speeds));
}

}  // namespace

Eigen::Matrix3Xd CheckedPositions(const PositionColumns& pc,
                                  const Eigen::Ref<const Eigen::Matrix3Xd>& values,
                                  const Eigen::Ref<const Eigen::VectorXd>& unix_s,
                                  const std::string& source) {
  const Eigen::Index n = values.cols();
  Eigen::Matrix3Xd p(3, n);
  if (n == 0) return p;
  if (pc.kind == PositionColumns::Kind::kEcef) {
    p = values * pc.km_per_length_unit;
    const Eigen::VectorXd r = p.colwise().norm().transpose();
    const double rmin = r.minCoeff(), rmax = r.maxCoeff();
    if (rmin < 6300.0 || rmax > 1.0e5) {
      std::string likely;
      if (rmin * 1e-3 >= 6300.0 && rmax * 1e-3 <= 1.0e5) likely = ": these are metres, not km";
      throw InputError("ECEF positions at " + FormatSignificant(rmin) + " .. " +
                           FormatSignificant(rmax) +
                           " km from the Earth's centre cannot be right (the surface is at "
                           "6357 .. 6378 km)" +
                           likely + "; check --position-units",
                       source, 0, pc.names[0]);
    }
    return p;
  }
  p.row(0) = values.row(0) * pc.deg_per_angle_unit;
  p.row(1) = values.row(1) * pc.deg_per_angle_unit;
  p.row(2) = values.row(2) * pc.km_per_length_unit;
  const double max_lat = p.row(0).cwiseAbs().maxCoeff();
  const double max_lon = p.row(1).cwiseAbs().maxCoeff();
  if (max_lat > 90.0) {
    std::string likely;
    if (pc.angle_unit == "deg" && max_lat * 1e-7 <= 90.0) {
      likely = ": these are 1e-7 degrees (PX4/MAVLink integers); pass --position-units degE7";
    }
    throw InputError("latitude " + FormatSignificant(max_lat) + " deg is beyond +/-90" + likely,
                     source, 0, pc.names[0]);
  }
  if (pc.angle_unit == "deg" && !pc.angle_unit_explicit && max_lat <= kPi / 2 && max_lon <= kPi &&
      (max_lat > 0 || max_lon > 0)) {
    throw InputError(
        "every latitude and longitude lies within +/-1.571 and +/-3.142: these look "
        "like radians read as degrees; pass --position-units rad,... (or "
        "deg,... if the place really is within 1.6 deg of the equator and 3.1 "
        "deg of Greenwich)",
        source, 0, pc.names[0]);
  }
  const double hmin = p.row(2).minCoeff(), hmax = p.row(2).maxCoeff();
  if (hmin < -12.0 || hmax > 1.0e5) {
    std::string likely;
    if (pc.length_unit == "km" && hmin * 1e-3 >= -12.0 && hmax * 1e-3 <= 1.0e5) {
      likely = ": these look like metres; pass --position-units m or name the column alt_m";
    }
    throw InputError("heights of " + FormatSignificant(hmin) + " .. " + FormatSignificant(hmax) +
                         " km above the ellipsoid cannot be right" + likely,
                     source, 0, pc.names[2]);
  }
  // Above 100 km a vehicle is in orbit and moves several km/s; one that barely moves is at a
  // height in metres read as km (a drone's 450 m as 450 km). The speed is the median over
  // neighbouring samples (in time order): the first and last positions of a whole orbit or day
  // nearly coincide.
  if (unix_s.size() == n && n > 1 && hmin > 100.0) {
    const double span_s = unix_s.maxCoeff() - unix_s.minCoeff();
    if (span_s >= 10.0) {
      const double speed_km_s = MedianNeighbourSpeed(p, unix_s);
      if (speed_km_s < 0.5) {
        throw InputError(
            "the heights (" + FormatSignificant(hmin) + " .. " + FormatSignificant(hmax) +
                " km) are orbital but the positions move at " + FormatSignificant(speed_km_s) +
                " km/s; an orbit moves at several km/s: the heights are probably "
                "metres read as km (pass --position-units m or name the column "
                "alt_m)",
            source, 0, pc.names[2]);
      }
    }
  }
  return p;
}

// 1990-01-01T00:00:00Z: no magnetometer data set in Unix seconds is older; a smaller first time
// is a relative clock (time since boot or since the start of the log).
constexpr double kEarliestUnixS = 631152000.0;

void CheckModelTimes(const io::TimeBase& base, const Eigen::Ref<const Eigen::VectorXd>& unix_s,
                     double valid_from_year, double valid_to_year, const std::string& model_name,
                     const std::string& source) {
  if (unix_s.size() == 0) return;
  const double t0 = unix_s.minCoeff(), t1 = unix_s.maxCoeff();
  const std::string fix =
      "give --time-offset (the UTC of time zero, ISO 8601 or Unix seconds), a UTC time column "
      "(ISO 8601 or Unix seconds), or --time-units if the unit is wrong";
  if (base.saw_number && !base.has_offset && t0 < kEarliestUnixS) {
    throw InputError("the times start at " + FormatSignificant(t0 / base.seconds_per_unit) + " " +
                         base.unit + " (read as " + FormatIso8601Utc(t0, 0) +
                         "): this is a relative clock (time since boot or since the log began), "
                         "not UTC, and a field model at such dates would be wrong; " +
                         fix,
                     source);
  }
  const double y0 = DecimalYearFromUnix(t0), y1 = DecimalYearFromUnix(t1);
  if (y0 < valid_from_year - 1.0 || y1 > valid_to_year + 1.0) {
    std::string likely;
    for (const char* u : {"ms", "us", "ns"}) {
      const double per = io::LookupUnit(u)->to_base;
      const double y =
          DecimalYearFromUnix((t0 - base.offset_s) / base.seconds_per_unit * per + base.offset_s);
      if (base.saw_number && y >= 1990 && y <= 2100) {
        likely = ": the numbers look like " + std::string(u) + " (pass --time-units " + u + ")";
        break;
      }
    }
    throw InputError("the data span " + FormatFixed(y0, 2) + " to " + FormatFixed(y1, 2) +
                         ", far outside " + model_name + "'s validity (" +
                         FormatFixed(valid_from_year, 1) + " to " + FormatFixed(valid_to_year, 1) +
                         ")" + likely + "; " + fix,
                     source);
  }
}

double CheckTleAge(double epoch_unix_s, const Eigen::Ref<const Eigen::VectorXd>& unix_s,
                   const TleOptions& options, std::vector<std::string>* warnings) {
  if (unix_s.size() == 0) return 0.0;
  const double days = std::max(std::abs(unix_s.minCoeff() - epoch_unix_s),
                               std::abs(unix_s.maxCoeff() - epoch_unix_s)) /
                      kSecondsPerDay;
  const std::string what = "the data lie up to " + FormatFixed(days, 1) +
                           " days from the TLE epoch " + FormatIso8601Utc(epoch_unix_s, 0) + " (" +
                           options.file + ")";
  if (options.max_days > 0 && days > options.max_days) {
    throw InputError(what +
                         ": SGP4 errors grow by kilometres per day, and the reference field "
                         "would be off by up to several uT. Use a TLE from within " +
                         FormatSignificant(options.warn_days) +
                         " days of the data, or raise "
                         "--tle-max-age (days; now " +
                         FormatSignificant(options.max_days) + ")",
                     options.file);
  }
  if (days > options.warn_days && warnings) {
    warnings->push_back(what +
                        ": SGP4 errors grow by kilometres per day; a TLE closer to the "
                        "data gives a better reference");
  }
  return days;
}

Eigen::VectorXd ReferenceMagnitudes(const std::string& model, const TleOptions& tle,
                                    PositionColumns::Kind kind,
                                    const Eigen::Ref<const Eigen::Matrix3Xd>& positions,
                                    const Eigen::Ref<const Eigen::VectorXd>& unix_s,
                                    const std::string& source, std::vector<std::string>* warnings) {
  if (unix_s.size() == 0) {
    throw InputError("a field model needs the time of each sample (a time column)", source);
  }
  const field::MagneticModel m = field::MagneticModel::BuiltinOrFile(model);
  const Eigen::VectorXd t = unix_s;
  if (!tle.file.empty()) {
    const std::vector<orbit::Tle> sets = orbit::ReadTleFile(tle.file);
    const orbit::Tle& chosen = orbit::SelectTle(sets, tle.satellite, tle.file);
    CheckTleAge(chosen.epoch_unix_s, t, tle, warnings);
    const orbit::Sgp4 sgp4(chosen);
    const Eigen::Matrix3Xd r = orbit::PositionsEcefKm(sgp4, t);
    return field::FieldMagnitudeAlong(m, t, r);
  }
  if (kind == PositionColumns::Kind::kGeodetic) {
    const Eigen::VectorXd lat = positions.row(0).transpose() * kRadPerDeg;
    const Eigen::VectorXd lon = positions.row(1).transpose() * kRadPerDeg;
    const Eigen::VectorXd h = positions.row(2).transpose();
    return field::FieldMagnitudeAlongGeodetic(m, t, lat, lon, h);
  }
  const Eigen::Matrix3Xd r = positions;
  return field::FieldMagnitudeAlong(m, t, r);
}

}  // namespace magcal::workflow
