// Run-time loading of the official coefficient formats. The test writes small files in each
// official layout itself (it must not read /work/shared): loading them must reproduce the
// compiled-in tables exactly; malformed files must fail with the file and line named.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "magcal/core/bounded_input.h"
#include "magcal/core/error.h"
#include "magcal/field/magnetic_model.h"
#include "magcal/field/model_file.h"

namespace magcal::field {
namespace {

std::string Num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string Year(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.1f", v);
  return buf;
}

// IGRF text layout (as igrf14coeffs.txt): two comment lines, "c/s deg ord" line, "g/h n m"
// line with the epochs and the SV column "YYYY-YY", then g/h rows.
std::string WriteIgrfText(const ModelData& d, int generation) {
  std::ostringstream o;
  o << "# " << generation
    << "th Generation International Geomagnetic Reference Field Schmidt semi-normalised "
       "spherical harmonic coefficients, degree n=1,13\n";
  o << "# in units nanoTesla for IGRF and definitive DGRF main-field models\n";
  o << "c/s deg ord";
  for (std::size_t e = 0; e < d.epochs.size(); ++e) o << " IGRF";
  o << " SV\n";
  o << "g/h n m";
  for (double y : d.epochs_year) o << " " << Year(y);
  const int from = int(d.epochs_year.back()), to = int(d.valid_to_year);
  char sv[16];
  std::snprintf(sv, sizeof sv, "%d-%02d", from, to % 100);
  o << " " << sv << "\n";
  int degree = 0;
  for (const auto& e : d.epochs) degree = std::max(degree, e.degree);
  for (int n = 1; n <= degree; ++n) {
    for (int m = 0; m <= n; ++m) {
      for (bool is_h : {false, true}) {
        if (is_h && m == 0) continue;
        o << (is_h ? "h" : "g") << " " << n << " " << m;
        for (const auto& e : d.epochs) o << " " << Num(is_h ? e.H(n, m) : e.G(n, m));
        const auto& s = d.secular_variation;
        o << " " << Num(is_h ? s.H(n, m) : s.G(n, m)) << "\n";
      }
    }
  }
  return o.str();
}

// SHC layout (as IGRF14.shc): comments, "N_min N_max N_times 2 1 t0 t1", times, "n m" rows with
// negative m for h. The epochs are the model's plus, for a model with secular variation, one at
// valid_to_year (last epoch + SV x interval), as IGRF14.shc does for 2030.
std::string WriteShc(const ModelData& d, std::vector<GaussCoefficients>* epochs_written) {
  std::vector<double> years = d.epochs_year;
  std::vector<GaussCoefficients> eps = d.epochs;
  int degree = 0;
  for (const auto& e : d.epochs) degree = std::max(degree, e.degree);
  GaussCoefficients extra = GaussCoefficients::Zero(degree);
  const double span = d.valid_to_year - d.epochs_year.back();
  for (int n = 1; n <= degree; ++n) {
    for (int m = 0; m <= n; ++m) {
      extra.g[PackedIndex(n, m)] = d.epochs.back().G(n, m) + span * d.secular_variation.G(n, m);
      extra.h[PackedIndex(n, m)] = d.epochs.back().H(n, m) + span * d.secular_variation.H(n, m);
    }
  }
  years.push_back(d.valid_to_year);
  eps.push_back(extra);
  std::ostringstream o;
  o << "# IGRF 14\n# a synthetic SHC file written by magcal's tests\n";
  o << "1 " << degree << " " << years.size() << " 2 1 " << Year(d.valid_from_year) << " "
    << Year(d.valid_to_year) << "\n";
  for (double y : years) o << " " << Year(y);
  o << "\n";
  for (int n = 1; n <= degree; ++n) {
    for (int m = 0; m <= n; ++m) {
      for (int sign : {1, -1}) {
        if (sign < 0 && m == 0) continue;
        o << n << " " << sign * m;
        for (const auto& e : eps) o << " " << Num(sign < 0 ? e.H(n, m) : e.G(n, m));
        o << "\n";
      }
    }
  }
  *epochs_written = eps;
  return o.str();
}

// WMM .COF layout: "EPOCH NAME DATE", rows "n m g h gdot hdot", two lines of 9s.
std::string WriteCof(const ModelData& d) {
  std::ostringstream o;
  o << "    " << Year(d.epochs_year[0]) << "            " << d.name << "     11/13/2024\n";
  const auto& c = d.epochs[0];
  const auto& s = d.secular_variation;
  for (int n = 1; n <= c.degree; ++n) {
    for (int m = 0; m <= n; ++m) {
      o << n << " " << m << " " << Num(c.G(n, m)) << " " << Num(c.H(n, m)) << " " << Num(s.G(n, m))
        << " " << Num(s.H(n, m)) << "\n";
    }
  }
  o << std::string(48, '9') << "\n" << std::string(48, '9') << "\n";
  return o.str();
}

std::string TempFile(const std::string& name, const std::string& content) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("magcal_test_field_" + std::to_string(::getpid()) + "_" + name);
  std::ofstream(path, std::ios::binary) << content;
  return path.string();
}

TEST(ModelFiles, IgrfTextReproducesTheCompiledTableExactly) {
  const MagneticModel builtin = MagneticModel::Builtin("igrf14");
  const std::string text = WriteIgrfText(builtin.data(), 14);
  const std::string path = TempFile("igrf.txt", text);
  const MagneticModel loaded = MagneticModel::FromFile(path);
  EXPECT_TRUE(loaded.data() == builtin.data());
  EXPECT_EQ(loaded.provenance().format, "igrf-text");
  EXPECT_EQ(loaded.provenance().source, path);
  EXPECT_EQ(loaded.provenance().md5, Md5Hex(text));
  EXPECT_EQ(loaded.provenance().recognised, "");  // not the official file's bytes
  EXPECT_EQ(builtin.provenance().md5, "3606931c15c9234d9ba8e2e91b729cb0");
  std::filesystem::remove(path);
}

TEST(ModelFiles, WmmCofReproducesTheCompiledTableExactly) {
  const MagneticModel builtin = MagneticModel::Builtin("wmm2025");
  const MagneticModel loaded = MagneticModel::FromText(WriteCof(builtin.data()), "synthetic.COF");
  EXPECT_TRUE(loaded.data() == builtin.data());
  EXPECT_EQ(loaded.provenance().format, "wmm-cof");
  EXPECT_EQ(builtin.provenance().md5, "a1b6402dd23658d15affb0f31babccc7");
}

TEST(ModelFiles, ShcGivesTheSameModel) {
  const MagneticModel builtin = MagneticModel::Builtin("igrf14");
  std::vector<GaussCoefficients> written;
  const std::string text = WriteShc(builtin.data(), &written);
  const MagneticModel loaded = MagneticModel::FromText(text, "synthetic.shc");
  EXPECT_EQ(loaded.provenance().format, "shc");
  EXPECT_EQ(loaded.name(), "IGRF-14");
  EXPECT_DOUBLE_EQ(loaded.valid_from_year(), 1900.0);
  EXPECT_DOUBLE_EQ(loaded.valid_to_year(), 2030.0);
  // The epochs 1900-2025 are the compiled table's exactly; 2030 is what was written.
  const ModelData& d = loaded.data();
  ASSERT_EQ(d.epochs.size(), builtin.data().epochs.size() + 1);
  for (std::size_t e = 0; e + 1 < d.epochs.size(); ++e) {
    EXPECT_EQ(d.epochs_year[e], builtin.data().epochs_year[e]);
    EXPECT_TRUE(d.epochs[e] == builtin.data().epochs[e]) << d.epochs_year[e];
  }
  GaussCoefficients last = written.back();
  last.TrimToEffectiveDegree();
  EXPECT_TRUE(d.epochs.back() == last);
  // SHC's piecewise-linear 2025-2030 equals IGRF's SV extrapolation to rounding.
  for (double year : {1900.0, 1953.2, 2000.0, 2024.9, 2026.3, 2030.0}) {
    const geo::Geodetic p{0.4, 2.0, 500.0};
    const FieldElements a = builtin.Evaluate(year, p), b = loaded.Evaluate(year, p);
    EXPECT_NEAR(a.x_nT, b.x_nT, 1e-8) << year;
    EXPECT_NEAR(a.y_nT, b.y_nT, 1e-8) << year;
    EXPECT_NEAR(a.z_nT, b.z_nT, 1e-8) << year;
    EXPECT_NEAR(a.zdot_nT_per_yr, b.zdot_nT_per_yr, 1e-8) << year;
  }
}

TEST(ModelFiles, FormatDetection) {
  const ModelData igrf = MagneticModel::Builtin("igrf").data();
  std::vector<GaussCoefficients> w;
  EXPECT_EQ(DetectFormat(WriteIgrfText(igrf, 14), "x"), ModelFileFormat::kIgrfText);
  EXPECT_EQ(DetectFormat(WriteShc(igrf, &w), "x"), ModelFileFormat::kShc);
  EXPECT_EQ(DetectFormat(WriteCof(MagneticModel::Builtin("wmm").data()), "x"),
            ModelFileFormat::kWmmCof);
  EXPECT_THROW(DetectFormat("", "empty.txt"), InputError);
  EXPECT_THROW(DetectFormat("hello world\n", "x.txt"), InputError);
}

// Expects InputError naming `source` and `line`.
template <typename F>
void ExpectErrorAt(F&& f, const std::string& source, std::size_t line, const std::string& what) {
  try {
    f();
    ADD_FAILURE() << "no error; expected one at " << source << ":" << line << " (" << what << ")";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), source) << e.what();
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

// Replaces line `number` (1-based) of text.
std::string ReplaceLine(const std::string& text, std::size_t number, const std::string& line) {
  std::istringstream in(text);
  std::ostringstream out;
  std::string l;
  for (std::size_t i = 1; std::getline(in, l); ++i) out << (i == number ? line : l) << "\n";
  return out.str();
}

TEST(ModelFiles, MalformedIgrfTextIsRefusedWithTheLine) {
  const std::string good = WriteIgrfText(MagneticModel::Builtin("igrf").data(), 14);
  auto load = [](const std::string& t) {
    return [t] { MagneticModel::FromText(t, "bad.txt", ModelFileFormat::kIgrfText); };
  };
  // Line 5 is "g 1 0 ...": a bad number, a wrong field count, an impossible order.
  std::string t = good;
  ExpectErrorAt(load(ReplaceLine(t, 5, "g 1 0 abc")), "bad.txt", 5, "fields");
  std::istringstream in(good);
  std::string l;
  for (int i = 0; i < 5; ++i) std::getline(in, l);
  std::string bad_number = l;
  bad_number.replace(bad_number.find(" -31543 "), 8, " -3x543 ");
  ExpectErrorAt(load(ReplaceLine(good, 5, bad_number)), "bad.txt", 5, "'-3x543'");
  std::string bad_order = l;
  bad_order.replace(0, 5, "g 1 3");
  ExpectErrorAt(load(ReplaceLine(good, 5, bad_order)), "bad.txt", 5, "order m = 3");
  std::string h0 = l;
  h0.replace(0, 1, "h");
  ExpectErrorAt(load(ReplaceLine(good, 5, h0)), "bad.txt", 5, "h_n^0");
  // A duplicate row (line 6 = "g 1 1" turned into "g 1 0").
  std::istringstream in2(good);
  for (int i = 0; i < 6; ++i) std::getline(in2, l);
  std::string dup = l;
  dup.replace(0, 5, "g 1 0");
  ExpectErrorAt(load(ReplaceLine(good, 6, dup)), "bad.txt", 6, "duplicate");
  // A missing row: the file is complete otherwise, so the error names the last line.
  const std::string missing = ReplaceLine(good, 6, "# removed");
  const auto lines = std::count(good.begin(), good.end(), '\n');
  ExpectErrorAt(load(missing), "bad.txt", lines, "g(1,1) is missing");
  // Header problems.
  ExpectErrorAt(load(ReplaceLine(good, 3, "x/y deg ord")), "bad.txt", 3, "c/s");
  ExpectErrorAt(load(ReplaceLine(good, 4, "g/h n m 1900.0 1895.0 2025-30")), "bad.txt", 4,
                "increase");
}

TEST(ModelFiles, MalformedShcAndCofAreRefusedWithTheLine) {
  const ModelData igrf = MagneticModel::Builtin("igrf").data();
  std::vector<GaussCoefficients> w;
  const std::string shc = WriteShc(igrf, &w);
  auto load_shc = [](const std::string& t) {
    return [t] { MagneticModel::FromText(t, "bad.shc", ModelFileFormat::kShc); };
  };
  ExpectErrorAt(load_shc(ReplaceLine(shc, 3, "1 13 27 3 1 1900.0 2030.0")), "bad.shc", 3,
                "spline order");
  ExpectErrorAt(load_shc(ReplaceLine(shc, 4, "1900.0 1905.0")), "bad.shc", 4, "times");
  ExpectErrorAt(load_shc(ReplaceLine(shc, 5, "14 0 1 2 3")), "bad.shc", 5, "fields");
  const std::string cof = WriteCof(MagneticModel::Builtin("wmm").data());
  auto load_cof = [](const std::string& t) {
    return [t] { MagneticModel::FromText(t, "bad.COF", ModelFileFormat::kWmmCof); };
  };
  ExpectErrorAt(load_cof(ReplaceLine(cof, 2, "1 0 -29351.8 0.0 12.0")), "bad.COF", 2, "6 fields");
  ExpectErrorAt(load_cof(ReplaceLine(cof, 3, "1 1 -1410.8 4545.4 9.7 zz")), "bad.COF", 3, "'zz'");
  // Truncated: no terminating line of 9s.
  const std::string truncated = cof.substr(0, cof.find(std::string(48, '9')));
  const auto n_lines = std::count(truncated.begin(), truncated.end(), '\n');
  ExpectErrorAt(load_cof(truncated), "bad.COF", n_lines, "9s");
  // A missing file.
  try {
    MagneticModel::FromFile("/nonexistent/IGRF99.shc");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "/nonexistent/IGRF99.shc");
  }
}

TEST(ModelFiles, BuiltinOrFile) {
  EXPECT_EQ(MagneticModel::BuiltinOrFile("IGRF").name(), "IGRF-14");
  EXPECT_EQ(MagneticModel::BuiltinOrFile("wmm").name(), "WMM-2025");
  const std::string path = TempFile("wmm.cof", WriteCof(MagneticModel::Builtin("wmm").data()));
  EXPECT_TRUE(MagneticModel::BuiltinOrFile(path).data() == MagneticModel::Builtin("wmm").data());
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace magcal::field

namespace magcal::field {
namespace {

// Long comment lines and long runs of digits: parsed in one linear pass (a backtracking regex
// recursed once per character here and overflowed the stack), messages quote a bounded excerpt.
TEST(ModelFileLimits, LongCommentsAndLongNumbersNeitherCrashNorFloodTheMessage) {
  const ModelData igrf = MagneticModel::Builtin("igrf").data();
  const std::string digits(300000, '7');
  const std::string good = WriteIgrfText(igrf, 14);
  // A 300 kB comment line of digits before "th Generation": an ordinary comment (the name comes
  // from the next line, a generation number of 300000 digits is not taken).
  const MagneticModel m = MagneticModel::FromText("# " + digits + "th Generation\n" + good,
                                                  "long.txt", ModelFileFormat::kIgrfText);
  EXPECT_EQ(m.data().name, "IGRF-14");
  EXPECT_EQ(m.data().epochs.back().g, igrf.epochs.back().g);
  // A secular-variation label of 300000 digits: refused, quoting at most an excerpt.
  std::istringstream in(good);
  std::string l;
  for (int i = 0; i < 4; ++i) std::getline(in, l);
  const std::string long_sv = l.substr(0, l.rfind(' ') + 1) + "2025-" + digits;
  try {
    MagneticModel::FromText(ReplaceLine(good, 4, long_sv), "sv.txt", ModelFileFormat::kIgrfText);
    ADD_FAILURE() << "a 300000-digit SV label was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 4u);
    EXPECT_NE(std::string(e.what()).find("secular variation"), std::string::npos) << e.what();
    EXPECT_LT(std::string(e.what()).size(), 400u);
  }
  // SHC: a name comment "#   ...   IGRF 14" with 300000 blanks is still the name line.
  std::vector<GaussCoefficients> w;
  std::string shc = WriteShc(igrf, &w);
  shc = "#" + std::string(300000, ' ') + "IGRF   14  \n" + shc.substr(shc.find('\n') + 1);
  EXPECT_EQ(MagneticModel::FromText(shc, "long.shc", ModelFileFormat::kShc).data().name,
            "IGRF-14");
  // A coefficient of 300000 digits is a bad number, quoted short.
  try {
    MagneticModel::FromText(ReplaceLine(good, 5, "g 1 0 " + digits + " 1 2"), "n.txt",
                            ModelFileFormat::kIgrfText);
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_LT(std::string(e.what()).size(), 400u) << std::string(e.what()).substr(0, 400);
  }
}

// Endless or oversized input is refused with the limit named, never read without bound.
TEST(ModelFileLimits, SizeAndLineLengthAreBounded) {
  try {
    MagneticModel::FromFile("/dev/zero");
    ADD_FAILURE() << "/dev/zero was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("limit of 16 MiB"), std::string::npos) << e.what();
  }
  const std::string long_line = "# " + std::string(kMaxTextLineBytes, 'x') + "\n";
  const std::string good = WriteIgrfText(MagneticModel::Builtin("igrf").data(), 14);
  ExpectErrorAt([&] { MagneticModel::FromText(good + long_line, "l.txt"); }, "l.txt",
                std::count(good.begin(), good.end(), '\n') + 1, "limit of 1 MiB");
}

}  // namespace
}  // namespace magcal::field
