#include "magcal/field/magnetic_model.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <fstream>
#include <iterator>
#include <sstream>

#include "magcal/core/angles.h"
#include "magcal/core/bounded_input.h"
#include "magcal/core/error.h"
#include "magcal/field/model_file.h"
#include "magcal/field/spherical_harmonics.h"
#include "tables/builtin_tables.h"

namespace magcal::field {
namespace {

constexpr double kLatitudeSlack_rad = 1e-12;  // degrees-to-radians rounding at +-90 deg

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

ModelData FromTable(const tables::BuiltinTable& t) {
  ModelData d;
  d.name = t.name;
  d.reference_radius_km = t.reference_radius_km;
  d.valid_from_year = t.valid_from_year;
  d.valid_to_year = t.valid_to_year;
  const int np = NumPacked(t.degree);
  for (int e = 0; e < t.num_epochs; ++e) {
    d.epochs_year.push_back(t.epochs_year[e]);
    GaussCoefficients c;
    c.degree = t.degree;
    c.g.assign(t.g + e * np, t.g + (e + 1) * np);
    c.h.assign(t.h + e * np, t.h + (e + 1) * np);
    c.TrimToEffectiveDegree();
    d.epochs.push_back(std::move(c));
  }
  if (t.sv_degree > 0) {
    const int ns = NumPacked(t.sv_degree);
    d.secular_variation.degree = t.sv_degree;
    d.secular_variation.g.assign(t.g_sv, t.g_sv + ns);
    d.secular_variation.h.assign(t.h_sv, t.h_sv + ns);
    d.secular_variation.TrimToEffectiveDegree();
  } else {
    d.secular_variation = GaussCoefficients::Zero(0);
  }
  return d;
}

// Scratch space for one date's coefficients: on the stack, no allocation.
struct Scratch {
  std::array<double, NumPacked(kMaxDegree)> g, h, gd, hd;
  int degree = 0;
  double year = std::numeric_limits<double>::quiet_NaN();
  CoefficientView main() const { return {degree, g.data(), h.data()}; }
  CoefficientView rate() const { return {degree, gd.data(), hd.data()}; }
};

void RequireFinite(double v, const char* what) {
  if (!std::isfinite(v)) throw InputError(std::string(what) + " is not finite", {}, 0, what);
}

void CheckLatitude(double lat_rad, const char* what) {
  RequireFinite(lat_rad, what);
  if (std::abs(lat_rad) > kHalfPi + kLatitudeSlack_rad) {
    throw InputError(
        "latitude " + std::to_string(lat_rad * kDegPerRad) + " deg is outside [-90, 90] deg", {}, 0,
        what);
  }
}

// Geodetic -> synthesis point and the rotation angle between the frames (cos, sin of psi).
SynthesisPoint GeodeticPoint(const geo::Geodetic& p, double* cos_psi, double* sin_psi) {
  CheckLatitude(p.lat_rad, "lat");
  RequireFinite(p.lon_rad, "lon");
  RequireFinite(p.height_km, "height");
  const double lat = std::clamp(p.lat_rad, -kHalfPi, kHalfPi);
  const double sphi = std::sin(lat), cphi = std::cos(lat);
  const double n_km = geo::kWgs84A_km / std::sqrt(1.0 - geo::kWgs84E2 * sphi * sphi);
  const double inner_km = n_km * (1.0 - geo::kWgs84E2);
  if (!(p.height_km > -inner_km)) {
    throw InputError("height " + std::to_string(p.height_km) +
                         " km puts the point at or beyond the Earth's centre (the limit at this "
                         "latitude is " +
                         std::to_string(-inner_km) + " km)",
                     {}, 0, "height");
  }
  const double rho = (n_km + p.height_km) * cphi;
  const double z = (inner_km + p.height_km) * sphi;
  const double r = std::hypot(rho, z);
  SynthesisPoint s;
  s.radius_km = r;
  s.sin_lat = z / r;
  s.cos_lat = rho / r;
  s.sin_lon = std::sin(p.lon_rad);
  s.cos_lon = std::cos(p.lon_rad);
  // psi = geodetic - geocentric latitude.
  *cos_psi = cphi * s.cos_lat + sphi * s.sin_lat;
  *sin_psi = sphi * s.cos_lat - cphi * s.sin_lat;
  return s;
}

SynthesisPoint GeocentricPoint(const geo::GeocentricSpherical& p) {
  RequireFinite(p.radius_km, "radius");
  if (!(p.radius_km > 0.0)) {
    throw InputError("radius " + std::to_string(p.radius_km) + " km must be > 0", {}, 0, "radius");
  }
  CheckLatitude(p.lat_rad, "lat");
  RequireFinite(p.lon_rad, "lon");
  const double lat = std::clamp(p.lat_rad, -kHalfPi, kHalfPi);
  SynthesisPoint s;
  s.radius_km = p.radius_km;
  s.sin_lat = std::sin(lat);
  s.cos_lat = std::cos(lat);
  s.sin_lon = std::sin(p.lon_rad);
  s.cos_lon = std::cos(p.lon_rad);
  return s;
}

SynthesisPoint EcefPoint(const Eigen::Vector3d& r) {
  if (!r.allFinite()) throw InputError("ECEF position is not finite", {}, 0, "r_ecef");
  const double rho = std::hypot(r.x(), r.y());
  const double rad = std::hypot(rho, r.z());
  if (!(rad > 0.0)) throw InputError("ECEF position is the Earth's centre", {}, 0, "r_ecef");
  SynthesisPoint s;
  s.radius_km = rad;
  s.sin_lat = r.z() / rad;
  s.cos_lat = rho / rad;
  if (rho > 0.0) {
    s.cos_lon = r.x() / rho;
    s.sin_lon = r.y() / rho;
  }
  return s;
}

Eigen::Vector3d NedToEcef(const SynthesisPoint& s, const Eigen::Vector3d& b) {
  // Columns north, east, down of the geocentric frame (see geo::EcefFromNed).
  const Eigen::Vector3d north(-s.sin_lat * s.cos_lon, -s.sin_lat * s.sin_lon, s.cos_lat);
  const Eigen::Vector3d east(-s.sin_lon, s.cos_lon, 0.0);
  const Eigen::Vector3d down(-s.cos_lat * s.cos_lon, -s.cos_lat * s.sin_lon, -s.sin_lat);
  return b.x() * north + b.y() * east + b.z() * down;
}

Eigen::Vector3d Rotate(const Eigen::Vector3d& v, double c, double s) {
  return {c * v.x() + s * v.z(), v.y(), -s * v.x() + c * v.z()};
}

}  // namespace

MagneticModel::MagneticModel(ModelData data, Provenance provenance)
    : data_(std::move(data)), provenance_(std::move(provenance)) {
  std::string why;
  if (!data_.IsValid(&why)) throw InputError("invalid model: " + why, provenance_.source);
  max_degree_ = data_.secular_variation.degree;
  for (const auto& e : data_.epochs) max_degree_ = std::max(max_degree_, e.degree);
  // Segments: [e_i, e_i+1) interpolates linearly; after the last epoch, the secular variation
  // if there is one, else the last interval's slope continues (and a single epoch without SV
  // is a static model).
  const auto& ey = data_.epochs_year;
  const auto& ec = data_.epochs;
  const bool has_sv = data_.secular_variation.EffectiveDegree() > 0;
  auto add = [&](double t0, const GaussCoefficients& base, const GaussCoefficients* next, double dt,
                 const GaussCoefficients* rate) {
    Segment s;
    s.t0 = t0;
    s.degree = std::max(base.degree,
                        next != nullptr ? next->degree : (rate != nullptr ? rate->degree : 0));
    const int np = NumPacked(s.degree);
    s.g.assign(np, 0.0);
    s.h.assign(np, 0.0);
    s.g_slope.assign(np, 0.0);
    s.h_slope.assign(np, 0.0);
    for (int n = 1; n <= s.degree; ++n) {
      for (int m = 0; m <= n; ++m) {
        const int k = PackedIndex(n, m);
        s.g[k] = base.G(n, m);
        s.h[k] = base.H(n, m);
        if (next != nullptr) {
          s.g_slope[k] = (next->G(n, m) - base.G(n, m)) / dt;
          s.h_slope[k] = (next->H(n, m) - base.H(n, m)) / dt;
        } else if (rate != nullptr) {
          s.g_slope[k] = rate->G(n, m);
          s.h_slope[k] = rate->H(n, m);
        }
      }
    }
    segments_.push_back(std::move(s));
  };
  for (std::size_t i = 0; i + 1 < ey.size(); ++i)
    add(ey[i], ec[i], &ec[i + 1], ey[i + 1] - ey[i], nullptr);
  if (has_sv || ey.size() == 1) {
    add(ey.back(), ec.back(), nullptr, 1.0, &data_.secular_variation);
  } else {
    // No SV: the last interval's slope continues past the last epoch (exact at the epoch).
    const Segment& prev = segments_.back();
    GaussCoefficients slope;
    slope.degree = prev.degree;
    slope.g = prev.g_slope;
    slope.h = prev.h_slope;
    add(ey.back(), ec.back(), nullptr, 1.0, &slope);
  }
}

MagneticModel MagneticModel::Builtin(std::string_view name) {
  const std::string key = Lower(name);
  const tables::BuiltinTable* t = nullptr;
  if (key == "igrf14" || key == "igrf" || key == "igrf-14") t = &tables::kIgrf14;
  if (key == "wmm2025" || key == "wmm" || key == "wmm-2025") t = &tables::kWmm2025;
  if (t == nullptr) {
    throw InputError("unknown built-in field model '" + std::string(name) +
                     "' (known: igrf14, igrf, wmm2025, wmm)");
  }
  Provenance p;
  p.source = std::string("<builtin: ") + t->source_file + ">";
  p.format = "builtin";
  p.md5 = t->source_md5;
  p.recognised = RecognisedOfficialFile(p.md5);
  return MagneticModel(FromTable(*t), std::move(p));
}

MagneticModel MagneticModel::FromText(std::string_view text, const std::string& source,
                                      ModelFileFormat format) {
  if (format == ModelFileFormat::kAuto) format = DetectFormat(text, source);
  Provenance p;
  p.source = source;
  p.md5 = Md5Hex(text);
  p.recognised = RecognisedOfficialFile(p.md5);
  ModelData d;
  switch (format) {
    case ModelFileFormat::kIgrfText:
      d = ParseIgrfText(text, source);
      p.format = "igrf-text";
      break;
    case ModelFileFormat::kShc:
      d = ParseShc(text, source);
      p.format = "shc";
      break;
    case ModelFileFormat::kWmmCof:
      d = ParseWmmCof(text, source);
      p.format = "wmm-cof";
      break;
    case ModelFileFormat::kAuto:
      break;
  }
  return MagneticModel(std::move(d), std::move(p));
}

MagneticModel MagneticModel::FromFile(const std::string& path, ModelFileFormat format) {
  const std::string text = ReadFileBounded(path, kMaxModelFileBytes, "coefficient file");
  return FromText(text, path == "-" ? "<stdin>" : path, format);
}

MagneticModel MagneticModel::BuiltinOrFile(const std::string& name_or_path) {
  const std::string key = Lower(name_or_path);
  for (const char* k : {"igrf14", "igrf", "igrf-14", "wmm2025", "wmm", "wmm-2025"}) {
    if (key == k) return Builtin(key);
  }
  return FromFile(name_or_path);
}

bool MagneticModel::IsValidAt(double year) const {
  return year >= data_.valid_from_year && year <= data_.valid_to_year;
}

void MagneticModel::CheckDate(double year, DatePolicy policy, const std::string& context) const {
  if (!std::isfinite(year)) throw InputError("the date is not finite", context);
  if (policy == DatePolicy::kError && !IsValidAt(year)) {
    std::ostringstream msg;
    msg.precision(10);
    msg << "date " << year << " is outside the validity of " << data_.name << " ("
        << data_.valid_from_year << " to " << data_.valid_to_year << ")";
    // IGRF-14 (the compiled-in table) spans 1900-2030: name it where another model is refused.
    if (data_.name.rfind("IGRF", 0) != 0 && year >= 1900.0 && year <= 2030.0) {
      msg << ": IGRF-14 covers 1900 to 2030, use --ref-model igrf";
    }
    throw InputError(msg.str(), context);
  }
}

std::string MagneticModel::DateWarning(double year, DatePolicy policy, const std::string& context,
                                       const std::string& when) const {
  CheckDate(year, policy, context);
  if (IsValidAt(year)) return {};
  std::ostringstream msg;
  if (when.empty()) {
    msg << "date " << year;
  } else {
    msg << when;
  }
  msg << " is outside " << data_.name << "'s validity (" << data_.valid_from_year << " to "
      << data_.valid_to_year << "); the model is extrapolated";
  return msg.str();
}

const MagneticModel::Segment& MagneticModel::SegmentAt(double t) const {
  // The last segment whose t0 <= t; the first one for earlier dates (extrapolation).
  std::size_t lo = 0, hi = segments_.size();
  while (hi - lo > 1) {
    const std::size_t mid = (lo + hi) / 2;
    if (segments_[mid].t0 <= t) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return segments_[lo];
}

int MagneticModel::CoefficientsAt(double t, double* g, double* h, double* gd, double* hd) const {
  if (!std::isfinite(t)) throw InputError("the date is not finite", {}, 0, "date");
  const Segment& s = SegmentAt(t);
  const double w = t - s.t0;
  const int np = NumPacked(s.degree);
  for (int k = 0; k < np; ++k) {
    g[k] = s.g[k] + w * s.g_slope[k];
    h[k] = s.h[k] + w * s.h_slope[k];
  }
  if (gd != nullptr) std::copy(s.g_slope.begin(), s.g_slope.end(), gd);
  if (hd != nullptr) std::copy(s.h_slope.begin(), s.h_slope.end(), hd);
  return s.degree;
}

FieldElements MagneticModel::Evaluate(double year, const geo::Geodetic& p) const {
  double cpsi, spsi;
  const SynthesisPoint s = GeodeticPoint(p, &cpsi, &spsi);
  Scratch w;
  w.degree = CoefficientsAt(year, w.g.data(), w.h.data(), w.gd.data(), w.hd.data());
  Eigen::Vector3d b, bd;
  const CoefficientView rate = w.rate();
  SynthesizeNed(w.main(), &rate, data_.reference_radius_km, s, &b, &bd);
  return ElementsFromNed(Rotate(b, cpsi, spsi), Rotate(bd, cpsi, spsi));
}

FieldElements MagneticModel::EvaluateGeocentric(double year,
                                                const geo::GeocentricSpherical& p) const {
  const SynthesisPoint s = GeocentricPoint(p);
  Scratch w;
  w.degree = CoefficientsAt(year, w.g.data(), w.h.data(), w.gd.data(), w.hd.data());
  Eigen::Vector3d b, bd;
  const CoefficientView rate = w.rate();
  SynthesizeNed(w.main(), &rate, data_.reference_radius_km, s, &b, &bd);
  return ElementsFromNed(b, bd);
}

Eigen::Vector3d MagneticModel::FieldEcef(double year, const Eigen::Vector3d& r_ecef_km) const {
  const SynthesisPoint s = EcefPoint(r_ecef_km);
  Scratch w;
  w.degree = CoefficientsAt(year, w.g.data(), w.h.data(), nullptr, nullptr);
  Eigen::Vector3d b;
  SynthesizeNed(w.main(), nullptr, data_.reference_radius_km, s, &b, nullptr);
  return NedToEcef(s, b);
}

double MagneticModel::Potential(double year, const geo::GeocentricSpherical& p) const {
  const SynthesisPoint s = GeocentricPoint(p);
  Scratch w;
  w.degree = CoefficientsAt(year, w.g.data(), w.h.data(), nullptr, nullptr);
  return SynthesizePotential(w.main(), data_.reference_radius_km, s);
}

Eigen::Matrix3Xd MagneticModel::FieldEcefMany(const Eigen::VectorXd& year,
                                              const Eigen::Matrix3Xd& r_ecef_km) const {
  Eigen::Matrix3Xd out(3, r_ecef_km.cols());
  FieldEcefInto(year, r_ecef_km, out);
  return out;
}

Eigen::Matrix3Xd MagneticModel::FieldNedMany(const Eigen::VectorXd& year,
                                             const Eigen::VectorXd& lat_rad,
                                             const Eigen::VectorXd& lon_rad,
                                             const Eigen::VectorXd& height_km) const {
  Eigen::Matrix3Xd out(3, year.size());
  FieldNedInto(year, lat_rad, lon_rad, height_km, out);
  return out;
}

void MagneticModel::FieldEcefInto(const Eigen::Ref<const Eigen::VectorXd>& year,
                                  const Eigen::Ref<const Eigen::Matrix3Xd>& r_ecef_km,
                                  Eigen::Ref<Eigen::Matrix3Xd> out) const {
  if (year.size() != r_ecef_km.cols() || out.cols() != r_ecef_km.cols()) {
    throw InputError("FieldEcef: " + std::to_string(year.size()) + " dates, " +
                     std::to_string(r_ecef_km.cols()) + " positions and " +
                     std::to_string(out.cols()) + " outputs");
  }
  Scratch w;
  for (Eigen::Index i = 0; i < r_ecef_km.cols(); ++i) {
    SynthesisPoint s;
    try {
      s = EcefPoint(r_ecef_km.col(i));
      if (!(year[i] == w.year)) {  // re-interpolate only when the date changes
        w.degree = CoefficientsAt(year[i], w.g.data(), w.h.data(), nullptr, nullptr);
        w.year = year[i];
      }
    } catch (const InputError& e) {
      throw InputError("sample " + std::to_string(i) + ": " + e.message(), e.file(), e.line(),
                       e.column());
    }
    Eigen::Vector3d b;
    SynthesizeNed(w.main(), nullptr, data_.reference_radius_km, s, &b, nullptr);
    out.col(i) = NedToEcef(s, b);
  }
}

void MagneticModel::FieldNedInto(const Eigen::Ref<const Eigen::VectorXd>& year,
                                 const Eigen::Ref<const Eigen::VectorXd>& lat_rad,
                                 const Eigen::Ref<const Eigen::VectorXd>& lon_rad,
                                 const Eigen::Ref<const Eigen::VectorXd>& height_km,
                                 Eigen::Ref<Eigen::Matrix3Xd> out) const {
  const Eigen::Index n = year.size();
  if (lat_rad.size() != n || lon_rad.size() != n || height_km.size() != n || out.cols() != n) {
    throw InputError(
        "FieldNed: the date, latitude, longitude, height and output arrays differ in size");
  }
  Scratch w;
  for (Eigen::Index i = 0; i < n; ++i) {
    SynthesisPoint s;
    double cpsi, spsi;
    try {
      s = GeodeticPoint({lat_rad[i], lon_rad[i], height_km[i]}, &cpsi, &spsi);
      if (!(year[i] == w.year)) {
        w.degree = CoefficientsAt(year[i], w.g.data(), w.h.data(), nullptr, nullptr);
        w.year = year[i];
      }
    } catch (const InputError& e) {
      throw InputError("sample " + std::to_string(i) + ": " + e.message(), e.file(), e.line(),
                       e.column());
    }
    Eigen::Vector3d b;
    SynthesizeNed(w.main(), nullptr, data_.reference_radius_km, s, &b, nullptr);
    out.col(i) = Rotate(b, cpsi, spsi);
  }
}

}  // namespace magcal::field
