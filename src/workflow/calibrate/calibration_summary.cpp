#include "magcal/workflow/calibrate/calibration_summary.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <limits>
#include <sstream>

#include "magcal/core/angles.h"
#include "magcal/core/format.h"
#include "magcal/core/time.h"
#include "magcal/estimation/model_selection.h"

namespace magcal::workflow {
namespace {

/// Parameters the level estimated: the model's, the model terms' (τ, k; a term with a zero σ
/// was held) and the alignment rotation's.
int NumEstimated(const FitResult& r) {
  int n = 0;
  for (bool e : r.estimated) n += e ? 1 : 0;
  if (r.time_shift_sigma_s > 0) ++n;
  for (int a = 0; a < 3; ++a) n += r.temperature_scale_sigma_per_degC[a] > 0 ? 1 : 0;
  if (r.alignment.estimated) n += 3;
  return n;
}

/// The alignment of a vector calibration, in degrees with 1σ ("" without one).
std::string FormatAlignment(const FitResult& r) {
  if (!r.alignment.estimated) return "";
  const Alignment& a = r.alignment;
  char buf[256];
  std::snprintf(
      buf, sizeof buf,
      "Alignment (sensor from body, attitude frame %s, %s): rotation vector (deg)\n"
      "  (%.4f +/- %.4f, %.4f +/- %.4f, %.4f +/- %.4f), angle %.4f deg\n",
      a.reference_frame.c_str(),
      a.attitude_convention.empty() ? "convention not recorded" : a.attitude_convention.c_str(),
      a.rotation_rad[0] * kDegPerRad, a.rotation_sigma_rad[0] * kDegPerRad,
      a.rotation_rad[1] * kDegPerRad, a.rotation_sigma_rad[1] * kDegPerRad,
      a.rotation_rad[2] * kDegPerRad, a.rotation_sigma_rad[2] * kDegPerRad,
      a.rotation_rad.norm() * kDegPerRad);
  std::string s = buf;
  std::snprintf(buf, sizeof buf,
                "Vector RMSE in the body frame (per axis): %.1f nT (%.1f nT with the magnitude "
                "fit alone)\n",
                a.vector_rmse_nT, a.vector_rmse_start_nT);
  return s + buf;
}

/// "Staged: prior FILE (level L, sha256 …); held: GROUPS; fixed: NAME=VALUE ..." ("" if none).
std::string StagedLine(const StagedFitRecord& st) {
  if (!st.Any()) return "";
  std::string s = "Staged fit: prior ";
  if (st.prior_file.empty()) {
    s += "none (held parameters at nominal values)";
  } else {
    s += st.prior_file + " (level " + st.prior_level + ", sha256 " + st.prior_sha256.substr(0, 12) +
         "...)";
  }
  if (st.hold.Any()) s += "; held: " + ToString(st.hold);
  if (!st.fixed.empty()) {
    s += "; fixed:";
    for (const FixedParameter& f : st.fixed) {
      s += " " + f.name + (f.value ? "=" + FormatShortest(*f.value) : std::string(" (prior)"));
    }
  }
  if (!st.dropped_prior_channels.empty()) {
    s += "; prior channels not in the data (dropped):";
    for (const auto& c : st.dropped_prior_channels) s += " " + c;
  }
  if (!st.channels_not_in_prior.empty()) {
    s += "; channels not in the prior (S = 0 where held):";
    for (const auto& c : st.channels_not_in_prior) s += " " + c;
  }
  return s + "\n";
}

}  // namespace

CalibrationFile MakeCalibrationFile(const CalibrationMetadata& meta, std::vector<FitResult> levels,
                                    int selected) {
  CalibrationFile f;
  f.meta = meta;
  // Stamped once here, so that writing the same file twice gives the same text.
  if (f.meta.created_utc.empty()) {
    f.meta.created_utc = FormatIso8601Utc(static_cast<double>(std::time(nullptr)), 0);
  }
  if (selected < 0) selected = SelectBestLevel(levels);
  f.selected = selected < 0 ? 0 : selected;
  f.levels = std::move(levels);
  return f;
}

std::string FormatAccuracyTable(const CalibrationFile& file) {
  std::string s;
  char buf[256];
  s += "Resulting magnetometer accuracy (RMSE of |B| - R; angle = RMSE/|B|):\n";
  std::snprintf(buf, sizeof buf, "  %-14s %6s %12s %12s %14s %14s %14s  %s\n", "model", "params",
                "RMSE (nT)", "all (nT)", "at 20 uT (deg)", "at 50 uT (deg)", "BIC", "status");
  s += buf;
  if (!file.levels.empty()) {
    const double before = file.levels.front().rmse_before_nT;
    std::snprintf(buf, sizeof buf, "  %-14s %6d %12.1f %12.1f %14.3f %14.3f %14s  %s\n",
                  "uncalibrated", 0, before, before, AngularAccuracyDeg(before, 20000),
                  AngularAccuracyDeg(before, 50000), "", "");
    s += buf;
  }
  for (std::size_t i = 0; i < file.levels.size(); ++i) {
    const FitResult& r = file.levels[i];
    std::string name(ToString(r.level));
    if (static_cast<int>(i) == file.selected) name += " *";
    int params = NumEstimated(r);
    if (file.bins && static_cast<int>(i) == file.selected) {  // plus every bin's own parameters
      for (bool b : file.bins->per_bin_parameters) {
        params += b ? static_cast<int>(file.bins->bins.size()) : 0;
      }
    }
    std::snprintf(buf, sizeof buf, "  %-14s %6d %12.1f %12.1f %14.3f %14.3f %14.1f  %s\n",
                  name.c_str(), params, r.rmse_after_nT, r.rmse_all_nT,
                  AngularAccuracyDeg(r.rmse_after_nT, 20000),
                  AngularAccuracyDeg(r.rmse_after_nT, 50000), r.bic,
                  std::string(ToString(r.summary.status)).c_str());
    s += buf;
  }
  bool aligned = !file.levels.empty();
  for (const FitResult& r : file.levels) aligned = aligned && r.alignment.estimated;
  if (aligned) {
    s += "  (* = selected level. RMSE leaves out the outliers (residual beyond 5 robust sigma);\n"
         "  all = every sample. The alignment rotation was fitted against the attitude, so the\n"
         "  corrected vectors are in the body frame; see the vector RMSE above.)\n";
    return s;
  }
  s += "  (* = selected level. RMSE leaves out the outliers (residual beyond 5 robust sigma);\n"
       "  all = every sample. The angle is a magnitude metric: a magnitude fit cannot see a\n"
       "  rotation, so the corrected vectors may be 1-2 deg off the body frame; align the frame\n"
       "  with attitude data if it matters.)\n";
  return s;
}

std::string FormatCalibrationSummary(const CalibrationFile& file) {
  const CalibrationMetadata& m = file.meta;
  std::string s;
  const Eigen::Index n = file.levels.empty() ? 0 : file.levels.front().num_samples;
  s += "Data: " + (m.input_file.empty() ? std::string("<memory>") : m.input_file) + ", " +
       std::to_string(n) + " samples, field " +
       (m.field_columns.size() == 3
            ? m.field_columns[0] + "," + m.field_columns[1] + "," + m.field_columns[2]
            : std::string("?")) +
       " in " + std::string(io::ToString(m.field_unit)) + "\n";
  if (!m.skipped_lines.empty() || m.duplicate_rows_dropped > 0 || m.rows_sorted) {
    s += "Rows: ";
    if (!m.skipped_lines.empty()) {
      s += std::to_string(m.skipped_lines.size()) + " skipped for bad cells (lines";
      for (std::size_t i = 0; i < m.skipped_lines.size() && i < 10; ++i) {
        s += " " + std::to_string(m.skipped_lines[i]);
      }
      s += m.skipped_lines.size() > 10 ? " ...); " : "); ";
    }
    if (m.duplicate_rows_dropped > 0) {
      s += std::to_string(m.duplicate_rows_dropped) + " exact duplicates dropped; ";
    }
    if (m.rows_sorted) s += "sorted by time; ";
    s.resize(s.size() - 2);
    s += "\n";
  }
  std::string ch;
  for (std::size_t i = 0; i < m.channel_names.size(); ++i) {
    ch += (ch.empty() ? "" : ",") + m.channel_names[i];
    if (i < m.channel_units.size()) {
      ch += " [" + (m.channel_units[i].empty() ? std::string("unit unknown") : m.channel_units[i]) +
            "]";
    }
  }
  s += "Channels: " + (ch.empty() ? std::string("none") : ch) + "\n";
  s += "Reference: " + std::string(ToString(m.reference_source));
  if (!m.reference_detail.empty()) s += " " + m.reference_detail;
  if (m.reference_source == ReferenceSource::kConstant)
    s += " " + FormatFixed(m.reference_constant_nT, 1) + " nT";
  if (!m.position_columns.empty()) {
    s += " at positions " + m.position_columns[0];
    for (std::size_t i = 1; i < m.position_columns.size(); ++i) s += "," + m.position_columns[i];
    s += " (" + m.position_units + ")";
  }
  if (!m.time_column.empty()) {
    s += "; time " + m.time_column + " in " + m.time_unit;
    if (!m.time_offset.empty()) s += " + offset " + m.time_offset;
  }
  s += "\n" + StagedLine(m.staged) + "\n";
  if (file.levels.empty()) return s + "No fit.\n";

  const FitResult& r = file.Selected();
  s += "Selected level: " + std::string(ToString(r.level)) + " (" +
       std::string(ToString(r.summary.status)) + ", " + std::to_string(r.summary.iterations) +
       " iterations";
  if (!r.summary.message.empty()) s += ": " + r.summary.message;
  s += ")\n";
  if (r.reference == ReferenceMode::kUnknownConstant) {
    s += "Estimated constant |B|: " + FormatFixed(r.reference_nT, 1) + " +/- " +
         FormatFixed(r.reference_sigma_nT, 1) + " nT\n";
  }
  s += "Parameters (+/- 1 sigma; angles in degrees):\n";
  const Eigen::VectorXd p = r.model.Pack();
  const std::vector<std::string> names =
      r.parameter_names.size() == static_cast<std::size_t>(p.size())
          ? r.parameter_names
          : SensorModel::ParameterNames(r.channel_names);
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    const bool angle = i >= param::kRho && i <= param::kLambda;
    const double scale = angle ? kDegPerRad : 1.0;
    std::string name = names[static_cast<std::size_t>(i)];
    if (angle) name = name.substr(0, name.size() - 4) + "_deg";
    const double sig = r.sigma.size() == p.size() ? r.sigma[i] * scale : 0.0;
    const bool est = static_cast<std::size_t>(i) < r.estimated.size() &&
                     r.estimated[static_cast<std::size_t>(i)];
    // Value and 1 sigma: shape 6 decimals, bias 0.1 nT, S four significant digits (nT/mA is
    // small whatever the unit); the value right-aligned in 14 columns, σ left in 12.
    auto text = [i](double x, bool sigma) {
      if (i < param::kBiasX) return FormatFixed(x, 6);
      if (i < param::kFirstS) return FormatFixed(x, 1);
      return FormatSignificant(x, sigma ? 3 : 4);
    };
    const std::string vt = text(p[i] * scale, false);
    std::string st = text(sig, true);
    st.resize(std::max<std::size_t>(st.size(), 12), ' ');
    name.resize(std::max<std::size_t>(name.size(), 16), ' ');
    std::string line =
        "  " + name + " " + std::string(vt.size() < 14 ? 14 - vt.size() : 0, ' ') + vt;
    const bool per_bin = file.bins &&
                         static_cast<std::size_t>(i) < file.bins->per_bin_parameters.size() &&
                         file.bins->per_bin_parameters[static_cast<std::size_t>(i)];
    if (est) {
      line += " +/- " + st;
    } else if (per_bin) {
      line += "     (per bin: the bins' mean, see below)";
    } else if (m.staged.Any()) {
      line += "     (held)";  // held at the prior's or a --fix value: no 1 sigma
    } else {
      line += "     " + st + " (fixed)";
    }
    s += line + "\n";
  }
  s += FormatAlignment(r);
  s += "\n" + FormatAccuracyTable(file);
  bool any = false;
  for (const auto& l : file.levels) {
    for (const auto& d : l.diagnostics) {
      if (!any) s += "\nDiagnostics:\n";
      any = true;
      s += "  [" + std::string(ToString(l.level)) + "] " + std::string(ToString(d.severity)) + " " +
           d.code + ": " + d.message + "\n";
    }
  }
  if (!any) s += "\nDiagnostics: none\n";
  return s;
}

std::string FormatModelTerms(const FitResult& r) {
  std::ostringstream os;
  if (r.noise_variance_nT2 > 0) {
    os << "Noise bias removed: the reference compared as R + sigma^2/R, sigma = "
       << FormatSignificant(std::sqrt(r.noise_variance_nT2), 4)
       << " nT (the residual's; without it the scale factors shrink by about sigma^2/R^2)\n";
  }
  if (r.time_shift_sigma_s > 0) {
    os << "Time shift (magnetometer vs telemetry): tau = " << r.time_shift_s << " +/- "
       << r.time_shift_sigma_s << " s\n";
  }
  if (r.temperature_scale_sigma_per_degC.maxCoeff() > 0) {
    const Eigen::Vector3d k = r.temperature_scale_per_degC * 1e6;
    const Eigen::Vector3d s = r.temperature_scale_sigma_per_degC * 1e6;
    os << "Temperature scale (channel " << r.temperature_channel << ", theta0 "
       << r.temperature_reference_degC << " degC): k = (" << k[0] << " +/- " << s[0] << ", " << k[1]
       << " +/- " << s[1] << ", " << k[2] << " +/- " << s[2] << ") ppm/degC\n";
  }
  if (r.has_bias_drift) {
    const Eigen::Vector3d& d = r.bias_drift_nT_per_day;
    const Eigen::Vector3d& s = r.bias_drift_sigma_nT_per_day;
    os << "Bias drift (t0 = " << FormatSignificant(r.bias_drift_reference_time_s, 12) << " s): ("
       << d[0] << " +/- " << s[0] << ", " << d[1] << " +/- " << s[1] << ", " << d[2] << " +/- "
       << s[2] << ") nT/day\n";
  }
  return os.str();
}

}  // namespace magcal::workflow
