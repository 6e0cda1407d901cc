#pragma once
// NORAD two-line element sets (TLEs): parsing and validation.
//
// Format: the fixed columns of the two 69-character lines as documented with Spacetrack Report #3
// (Hoots & Roehrich 1980) and in Vallado, Crawford, Hujsak & Kelso, "Revisiting Spacetrack
// Report #3", AIAA 2006-6753, appendix (the verification set's conventions: two-digit epoch years
// 57..99 are 1957..1999, 00..56 are 2000..2056). A three-line set has a name line (optionally
// starting "0 ") before line 1. Satellite numbers may use the "alpha-5" form (a letter A..Z
// without I and O, then four digits: A0000 = 100000).
//
// Every error is a magcal::InputError naming the file, the line, the columns and what was
// expected there.

#include <cstddef>
#include <istream>
#include <string>
#include <string_view>
#include <vector>

#include "magcal/core/time.h"

namespace magcal::orbit {

/// How strictly a TLE is checked.
struct TleParseOptions {
  /// Verify the modulo-10 checksum in column 69 of both lines (digits count their value, '-'
  /// counts 1, everything else 0). Default true. Turn off only for sets known to carry bad
  /// checksums (the SGP4 verification set does, on purpose).
  bool verify_checksum = true;
  /// Accept characters after column 69 (ignored). Default false: a line must be 69 characters
  /// once trailing white space and CR/LF are removed.
  bool allow_trailing_text = false;
  /// For error messages: the file the lines came from ("" if none) and the 1-based line number
  /// of line 1 in it (0 if unknown; line 2 is then taken to follow it).
  std::string file;
  std::size_t line1_number = 0;
};

/// One element set, in the units of the TLE itself and in SI-like units for SGP4.
struct Tle {
  std::string name;   ///< satellite name from a three-line set ("" for a two-line set)
  std::string line1;  ///< line 1 as given (trailing white space removed)
  std::string line2;  ///< line 2 as given (trailing white space removed)

  int satellite_number = 0;              ///< NORAD catalogue number (alpha-5 decoded)
  char classification = 'U';             ///< 'U', 'C', 'S' or ' '
  std::string international_designator;  ///< columns 10-17 of line 1, trimmed (may be empty)
  int epoch_year = 0;                    ///< four-digit year of the epoch (UTC)
  double epoch_day_of_year = 0.0;        ///< day of the year of the epoch, 1.0 = 1 January 0h UTC
  JulianDate epoch_jd;                   ///< epoch as a split Julian date (UTC)
  double epoch_unix_s = 0.0;             ///< epoch as Unix seconds (UTC)

  double mean_motion_dot_rev_day2 = 0.0;   ///< first derivative of mean motion / 2 (rev/day^2)
  double mean_motion_ddot_rev_day3 = 0.0;  ///< second derivative of mean motion / 6 (rev/day^3)
  double bstar_per_earth_radii = 0.0;      ///< B* drag term (1 / Earth radii)
  int ephemeris_type = 0;                  ///< column 63 (0 if blank)
  int element_set_number = 0;              ///< columns 65-68 (0 if blank)

  double inclination_rad = 0.0;      ///< mean inclination (rad)
  double raan_rad = 0.0;             ///< mean right ascension of the ascending node (rad)
  double eccentricity = 0.0;         ///< mean eccentricity (dimensionless)
  double arg_perigee_rad = 0.0;      ///< mean argument of perigee (rad)
  double mean_anomaly_rad = 0.0;     ///< mean anomaly (rad)
  double mean_motion_rev_day = 0.0;  ///< Kozai mean motion (rev/day)
  int revolution_number = 0;         ///< revolution number at epoch

  /// Parses and validates one element set. Throws InputError naming the file/line/columns
  /// (from `options`) and what was expected: wrong line length, wrong line number digit, bad
  /// checksum, letters or misplaced signs in numeric fields, bad implied-decimal/exponent fields,
  /// line 2's satellite number differing from line 1's, values out of range (eccentricity not in
  /// [0, 1), angles out of [0, 360], mean motion not positive).
  static Tle Parse(std::string_view line1, std::string_view line2, std::string name = "",
                   const TleParseOptions& options = {});
};

/// Modulo-10 checksum of columns 1-68 of a TLE line (digits their value, '-' is 1).
int TleChecksum(std::string_view line);

/// Reads every element set of a text stream: two-line or three-line sets, mixed, blank lines and
/// lines starting with '#' ignored. `source` names the stream in errors. `options.file` and
/// `options.line1_number` are set per set. Throws InputError on any malformed set (file, line,
/// columns) or if the stream holds no set; refuses over 64 MiB, or a line over 4096 bytes.
std::vector<Tle> ReadTleStream(std::istream& in, const std::string& source,
                               const TleParseOptions& options = {});

/// Reads every element set of a file (see ReadTleStream). Throws InputError if the file cannot be
/// opened.
std::vector<Tle> ReadTleFile(const std::string& path, const TleParseOptions& options = {});

/// Selects one set: by satellite number if `name_or_number` is all digits, else by name (exact,
/// then case-insensitive, ignoring surrounding blanks). An empty selector picks the only set and
/// is an error if there are several. If several sets match, the one with the latest epoch wins.
/// Throws InputError (naming `context`, e.g. the file) if nothing matches.
const Tle& SelectTle(const std::vector<Tle>& sets, const std::string& name_or_number,
                     const std::string& context = {});

}  // namespace magcal::orbit
