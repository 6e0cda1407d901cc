#pragma once
// Readers of the official coefficient file formats. Every reader checks the file's structure
// (header, column counts, degrees and orders, duplicates, completeness, finite numbers) and
// throws magcal::InputError naming the source, the line and the column of the first problem.

#include <string>
#include <string_view>

#include "magcal/field/gauss_coefficients.h"
#include "magcal/field/magnetic_model.h"

namespace magcal::field {

/// IAGA's IGRF text layout (igrf14coeffs.txt): '#' comment lines; a "c/s deg ord ..." line; a
/// "g/h n m YEAR YEAR ... YYYY-YY" line naming the epochs and the secular-variation column;
/// then one "g|h n m value..." row per coefficient. The name is taken from a
/// "<k>th Generation" comment ("IGRF-<k>"), the validity is [first epoch, end of the SV column].
ModelData ParseIgrfText(std::string_view text, const std::string& source);

/// The SHC format (IGRF14.shc): '#' comment lines; "N_min N_max N_times order steps [t0 t1]";
/// a line of N_times times; then one "n m value..." row per coefficient, m < 0 for h_n^|m|.
/// Piecewise-linear models (spline order 2) and single-epoch models (order 1) are supported.
/// The name is taken from a "# IGRF <k>" comment if present, otherwise the file name.
ModelData ParseShc(std::string_view text, const std::string& source);

/// NOAA's WMM coefficient layout (WMM2025.COF): "EPOCH NAME DATE"; rows "n m g h gdot hdot";
/// terminated by a line of 9s. Valid for five years from the epoch.
ModelData ParseWmmCof(std::string_view text, const std::string& source);

/// Guesses the format from the first non-comment lines; throws InputError if none fits.
ModelFileFormat DetectFormat(std::string_view text, const std::string& source);

/// Hex md5 of bytes (RFC 1321), for provenance.
std::string Md5Hex(std::string_view bytes);

/// Name of the official file whose published md5 equals `md5_hex` (igrf14coeffs.txt,
/// IGRF14.shc, WMM2025.COF), or empty.
std::string RecognisedOfficialFile(const std::string& md5_hex);

}  // namespace magcal::field
