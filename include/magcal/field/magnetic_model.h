#pragma once
// A geomagnetic main-field model (IGRF-14, WMM2025, or a user's official coefficient file),
// evaluated at geodetic (WGS84), geocentric or ECEF positions and decimal-year dates.
//
// Conventions (IGRF-14 and WMM2025 documents): geocentric synthesis with reference radius
// 6371.2 km; geodetic inputs converted on WGS84 (magcal/geo/wgs84.h); coefficients linear in
// time between epochs, secular variation after the last epoch.
//
// Dates outside the stated validity are evaluated (the coefficients extrapolate linearly), as
// GeographicLib does; callers check IsValidAt() / CheckDate() and warn or refuse. Impossible
// positions (radius <= 0, |latitude| > 90 deg, a geodetic height at or below -N (1 - e^2), where
// the point would be beyond the equatorial plane, i.e. at the centre) and non-finite inputs
// throw magcal::InputError.

#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

#include "magcal/field/field_elements.h"
#include "magcal/field/gauss_coefficients.h"
#include "magcal/geo/wgs84.h"

namespace magcal::field {

/// The coefficient file formats a model loads from.
enum class ModelFileFormat {
  kAuto,      ///< detect from the content
  kIgrfText,  ///< IAGA's igrf14coeffs.txt layout: "g/h n m" rows, one column per epoch, SV last
  kShc,       ///< the SHC format (IGRF14.shc): "n m" rows, negative m for h, one column per time
  kWmmCof,    ///< NOAA's WMM .COF: "n m g h gdot hdot" rows after an "epoch name date" line
};

/// What to do with a date outside a model's validity interval.
enum class DatePolicy {
  kError,  ///< throw InputError
  kAllow,  ///< evaluate (the coefficients extrapolate linearly); the caller may warn
};

/// A geomagnetic model ready to evaluate. Thread-safety: immutable after construction; every
/// const member function may be called from many threads at once on one object (evaluation
/// works on per-call buffers).
class MagneticModel {
 public:
  /// A model compiled into the library: "igrf14" (alias "igrf") or "wmm2025" (alias "wmm"),
  /// case-insensitive. Throws InputError (naming the known models) for any other name.
  static MagneticModel Builtin(std::string_view name);
  /// Loads a user's official coefficient file (IGRF-15 needs no rebuild). The format is
  /// detected unless given. Throws InputError naming the file and line for a missing or
  /// malformed file. The file's md5 is recorded in provenance() and compared with the published
  /// checksums of the official files this library knows.
  static MagneticModel FromFile(const std::string& path,
                                ModelFileFormat format = ModelFileFormat::kAuto);
  /// As FromFile, from text already in memory; `source` names it in messages.
  static MagneticModel FromText(std::string_view text, const std::string& source,
                                ModelFileFormat format = ModelFileFormat::kAuto);
  /// "igrf", "wmm" and the other built-in names, or a file path otherwise.
  static MagneticModel BuiltinOrFile(const std::string& name_or_path);

  /// From coefficients already in memory; throws InputError if data.IsValid() fails.
  MagneticModel(ModelData data, Provenance provenance);

  const std::string& name() const { return data_.name; }
  double valid_from_year() const { return data_.valid_from_year; }
  double valid_to_year() const { return data_.valid_to_year; }
  double reference_radius_km() const { return data_.reference_radius_km; }
  /// Highest degree over all epochs.
  int max_degree() const { return max_degree_; }
  const ModelData& data() const { return data_; }
  const Provenance& provenance() const { return provenance_; }

  /// True if valid_from_year <= decimal_year <= valid_to_year.
  bool IsValidAt(double decimal_year) const;
  /// Throws InputError (`context` names the flag, file or sample) if the year is not finite,
  /// or if it is outside the validity and policy is kError.
  void CheckDate(double decimal_year, DatePolicy policy, const std::string& context = {}) const;
  /// CheckDate, then the warning for a date outside the validity ("" inside it):
  /// "<when> is outside NAME's validity (FROM to TO); the model is extrapolated", `when` being
  /// the date as the caller shows it (empty: "date <decimal year>").
  std::string DateWarning(double decimal_year, DatePolicy policy, const std::string& context = {},
                          const std::string& when = {}) const;

  /// The coefficients (nT) and their rate (nT/yr) at a date, written into `g`, `h`, `gdot`,
  /// `hdot` (each NumPacked(max_degree()) long). Returns the degree in use at that date.
  int CoefficientsAt(double decimal_year, double* g, double* h, double* gdot, double* hdot) const;

  /// Field elements in the local GEODETIC NED frame at a WGS84 geodetic point.
  FieldElements Evaluate(double decimal_year, const geo::Geodetic& p) const;
  /// Field elements in the local GEOCENTRIC NED frame (north along the meridian of the sphere,
  /// down towards the centre) at a geocentric point.
  FieldElements EvaluateGeocentric(double decimal_year, const geo::GeocentricSpherical& p) const;
  /// B in ECEF components (nT) at an ECEF position (km).
  Eigen::Vector3d FieldEcef(double decimal_year, const Eigen::Vector3d& r_ecef_km) const;
  /// The potential V (nT km) at a geocentric point (B = -grad V).
  double Potential(double decimal_year, const geo::GeocentricSpherical& p) const;

  /// Vectorised: B in ECEF (nT) at N positions (3xN, km) and dates (N decimal years).
  /// Allocates only the result.
  Eigen::Matrix3Xd FieldEcefMany(const Eigen::VectorXd& decimal_year,
                                 const Eigen::Matrix3Xd& r_ecef_km) const;
  /// Vectorised: B in the geodetic NED frame (nT) at N geodetic points (lat, lon rad; km).
  Eigen::Matrix3Xd FieldNedMany(const Eigen::VectorXd& decimal_year, const Eigen::VectorXd& lat_rad,
                                const Eigen::VectorXd& lon_rad,
                                const Eigen::VectorXd& height_km) const;
  /// As FieldEcefMany, into caller storage (3xN, may be a block of a larger matrix): no
  /// allocation at all, for chunked or real-time use.
  void FieldEcefInto(const Eigen::Ref<const Eigen::VectorXd>& decimal_year,
                     const Eigen::Ref<const Eigen::Matrix3Xd>& r_ecef_km,
                     Eigen::Ref<Eigen::Matrix3Xd> b_ecef_nT) const;
  /// As FieldNedMany, into caller storage (3xN).
  void FieldNedInto(const Eigen::Ref<const Eigen::VectorXd>& decimal_year,
                    const Eigen::Ref<const Eigen::VectorXd>& lat_rad,
                    const Eigen::Ref<const Eigen::VectorXd>& lon_rad,
                    const Eigen::Ref<const Eigen::VectorXd>& height_km,
                    Eigen::Ref<Eigen::Matrix3Xd> b_ned_nT) const;

 private:
  // One piece of the piecewise-linear time dependence: c(t) = base + (t - t0) * slope, for
  // t in [t0, next segment's t0); padded to a common degree so interpolation is one loop.
  struct Segment {
    double t0 = 0.0;
    int degree = 0;
    std::vector<double> g, h, g_slope, h_slope;  // NumPacked(degree) each
  };
  const Segment& SegmentAt(double decimal_year) const;

  ModelData data_;
  Provenance provenance_;
  int max_degree_ = 0;
  std::vector<Segment> segments_;  // increasing t0; the first also serves t < t0
};

}  // namespace magcal::field
