#pragma once
// Gauss coefficients of a spherical-harmonic model of the internal geomagnetic field, and the
// time-dependent model they make up (epochs, piecewise-linear interpolation, secular variation).

#include <string>
#include <vector>

namespace magcal::field {

/// Largest spherical-harmonic degree the synthesis supports (IGRF: 13, WMM: 12).
constexpr int kMaxDegree = 32;

/// Number of (n, m) pairs with 0 <= m <= n <= degree, i.e. the length of a packed array.
constexpr int NumPacked(int degree) { return (degree + 1) * (degree + 2) / 2; }
/// Index of (n, m), 0 <= m <= n, in a packed array: n (n + 1) / 2 + m. Index 0 (n = 0) is unused.
constexpr int PackedIndex(int n, int m) { return n * (n + 1) / 2 + m; }

/// Schmidt semi-normalised Gauss coefficients g_n^m, h_n^m (nT) of one epoch, or their rates of
/// change (nT/yr), for degrees 1..degree. Packed (see PackedIndex); h_n^0 is zero.
struct GaussCoefficients {
  int degree = 0;         ///< highest degree present (0: no coefficients)
  std::vector<double> g;  ///< NumPacked(degree) values (nT or nT/yr)
  std::vector<double> h;  ///< NumPacked(degree) values (nT or nT/yr)

  /// Zero coefficients of the given degree.
  static GaussCoefficients Zero(int degree);
  double G(int n, int m) const { return n <= degree ? g[PackedIndex(n, m)] : 0.0; }
  double H(int n, int m) const { return n <= degree ? h[PackedIndex(n, m)] : 0.0; }
  /// The highest degree with a non-zero coefficient (0 if all are zero).
  int EffectiveDegree() const;
  /// Drops the trailing degrees whose coefficients are all zero (IGRF lists degrees 11-13 as zero
  /// before 2000, its SV as zero above degree 8); the field is unchanged, the synthesis faster.
  void TrimToEffectiveDegree();
  bool operator==(const GaussCoefficients&) const = default;
};

/// Where a model's coefficients came from.
struct Provenance {
  std::string source;      ///< file path, "<builtin>" or a caller's label
  std::string format;      ///< "igrf-text", "shc", "wmm-cof" or "builtin"
  std::string md5;         ///< md5 of the file's bytes (hex), or of the generator's input file
  std::string recognised;  ///< name of the official file whose published md5 matches; empty if none
  bool operator==(const Provenance&) const = default;
};

/// A time-dependent main-field model: coefficients at increasing epochs, interpolated linearly
/// between them (IGRF convention); after the last epoch the secular variation (if any) is used,
/// otherwise the slope of the last interval; before the first epoch, the slope of the first
/// interval (or, for a single epoch, the secular variation).
struct ModelData {
  std::string name;                       ///< e.g. "IGRF-14", "WMM-2025"
  double reference_radius_km = 6371.2;    ///< reference radius a of the expansion (km)
  double valid_from_year = 0.0;           ///< start of the stated validity (decimal year)
  double valid_to_year = 0.0;             ///< end of the stated validity (decimal year)
  std::vector<double> epochs_year;        ///< increasing epochs (decimal year), at least one
  std::vector<GaussCoefficients> epochs;  ///< coefficients at each epoch (nT)
  GaussCoefficients secular_variation;    ///< rates after the last epoch (nT/yr); may be empty

  /// Checks the invariants (sizes, increasing epochs, degrees <= kMaxDegree, finite values,
  /// a radius > 0, a validity interval); false with the reason in `why`.
  bool IsValid(std::string* why = nullptr) const;
  bool operator==(const ModelData&) const = default;
};

}  // namespace magcal::field
