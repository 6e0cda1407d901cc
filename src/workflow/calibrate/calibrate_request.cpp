#include "magcal/workflow/calibrate/calibrate_request.h"

#include <algorithm>
#include <cmath>

#include "magcal/estimation/binned_fit.h"
#include "magcal/estimation/bins.h"
#include "magcal/estimation/vector_calibration.h"

namespace magcal::workflow {

RequestError::RequestError(std::string option, const std::string& reason)
    : InputError(RenderOptionNames(reason, false), option),
      option_(std::move(option)),
      reason_(reason) {}

std::string RequestError::CliMessage() const { return RenderOptionNames(reason_, true); }

std::string RenderOptionNames(const std::string& text, bool cli) {
  std::string out;
  std::size_t at = 0;
  while (true) {
    const std::size_t open = text.find('`', at);
    const std::size_t close = open == std::string::npos ? open : text.find('`', open + 1);
    if (close == std::string::npos) return out + text.substr(at);
    const std::string name = text.substr(open + 1, close - open - 1);
    out += text.substr(at, open - at) + (cli ? OptionFlag(name) : name);
    at = close + 1;
  }
}

std::string OptionFlag(const std::string& option) {
  if (option == "options") return option;  // a relation of several options, no one flag
  if (option == "ref") return "--ref-*";   // the reference switch: one of --ref-column, ...
  std::string flag = "--" + option;
  std::replace(flag.begin(), flag.end(), '_', '-');
  return flag;
}

void ChooseReference(const std::string& column, double constant_nT, bool unknown,
                     const std::string& model, bool required, DatasetOptions* o) {
  const int n = int{!column.empty()} + int{constant_nT != 0.0} + int{unknown} + int{!model.empty()};
  if (n > 1) {
    throw RequestError("ref",
                       "give only one of `ref_column`, `ref_constant` (nT), `ref_unknown`, "
                       "`ref_model`");
  }
  if (model.empty() && !o->tle_file.empty()) {
    throw RequestError("tle", "needs `ref_model` (igrf, wmm or a coefficient file)");
  }
  if (model.empty() && !o->tle_satellite.empty()) {
    throw RequestError("sat", "needs `tle` and `ref_model`");
  }
  if (n == 0 && required) {
    throw RequestError("ref",
                       "no reference magnitude: give `ref_column` NAME, `ref_constant` NT, "
                       "`ref_unknown`, or `ref_model` igrf|wmm|FILE");
  }
  if (!column.empty()) {
    o->reference = ReferenceSource::kColumn;
    o->ref_column = column;
  } else if (constant_nT != 0.0) {
    o->reference = ReferenceSource::kConstant;
    o->ref_constant_nT = constant_nT;
  } else if (unknown) {
    o->reference = ReferenceSource::kUnknownConstant;
  } else if (!model.empty()) {
    o->reference = ReferenceSource::kModel;
    o->ref_model = model;
  } else {
    o->reference = ReferenceSource::kNone;
  }
}

ModelLevel CalibrateRequest::FitLevel(int num_channels) const {
  if (level.empty() || every_level()) return DefaultLevel(num_channels);
  ModelLevel l;
  try {
    l = ParseModelLevel(level);
  } catch (const InputError&) {
    throw RequestError("level",
                       "'" + level + "': expected bias, bias-scale, constant, full or all");
  }
  if (l == ModelLevel::kFull && num_channels == 0) {
    throw RequestError("level", "full needs telemetry channels (`aux`, e.g. i_px,i_nx)");
  }
  return l;
}

namespace {

void ValidateFit(const CalibrateRequest& r) {
  if (r.fit.num_threads < 0) {
    throw RequestError("threads", "must be 0 (every hardware thread) or more");
  }
  std::string why;
  FitOptions plain = r.fit;  // the relations of the terms, before the job adds the staging
  plain.prior.reset();
  plain.hold = {};
  plain.fixed.clear();
  if (plain.num_threads == 0) plain.num_threads = 1;
  if (!plain.IsValid(&why)) throw RequestError("options", why);
  if (r.fit.estimate_bias_drift && r.binned()) {
    throw RequestError("drift", "is an alternative to `bins`/`bin_column`: give one");
  }
  if (!r.fit.estimate_bias_drift && !std::isnan(r.fit.bias_drift_reference_time_s)) {
    throw RequestError("drift_t0", "is used by `drift` only");
  }
}

void ValidateBins(const CalibrateRequest& r) {
  if (!r.binned()) return;
  const int given =
      int{!r.bins.empty()} + int{!r.bin_column.empty()} + int{r.bin_values.has_value()};
  if (given > 1) throw RequestError("bins", "give `bins` or `bin_column`, not both");
  if (r.every_level()) throw RequestError("bins", "a binned fit needs one `level`, not all");
  if (!r.bins.empty()) {
    const BinSpec spec = BinSpec::Parse(r.bins);
    if (spec.kind == BinKind::kColumn) {
      throw RequestError("bins", "'" + r.bins +
                                     "': expected day, week, month or a number of days (bins by "
                                     "a column: `bin_column` NAME)");
    }
    std::string why;
    if (!spec.IsValid(&why)) throw RequestError("bins", why);
  }
  const auto& aux = r.data.aux_columns;
  if (!r.bin_column.empty() && std::find(aux.begin(), aux.end(), r.bin_column) != aux.end()) {
    throw RequestError("bin_column", "'" + r.bin_column + "' is also an `aux` channel");
  }
  BinnedFitOptions bo;
  try {
    bo.per_bin = ParseParameterGroups(r.per_bin);
  } catch (const InputError& e) {
    throw RequestError("per_bin", e.message());
  }
  std::string why;
  if (!bo.IsValid(&why)) throw RequestError("per_bin", why);
}

void ValidateVector(const CalibrateRequest& r) {
  const bool reads_file = !r.input.empty();  // in memory, the attitude comes with the samples
  if (!r.vector) {
    if (!r.data.attitude_columns.empty()) {
      throw RequestError("attitude_columns", "is used by `vector` only");
    }
    return;
  }
  if (reads_file && r.data.attitude_columns.empty()) {
    throw RequestError("vector", "needs `attitude_columns` (e.g. qw,qx,qy,qz)");
  }
  if (reads_file && r.data.reference != ReferenceSource::kModel) {
    throw RequestError("vector", "needs `ref_model` (the reference is the model's field vector)");
  }
  if (r.staged()) {
    throw RequestError("vector",
                       "fits the plain model: no `prior` or `fix` (held parameters are not "
                       "implemented in the vector refinement)");
  }
  if (r.binned()) {
    throw RequestError("vector",
                       "fits one model for all samples: drop `bins`/`bin_column` (a per-bin "
                       "alignment is not implemented)");
  }
  VectorFitOptions vo;
  vo.scalar = r.fit;
  vo.scalar.num_threads = std::max(1, vo.scalar.num_threads);
  vo.mismatch_ratio = r.vector_mismatch_ratio;
  vo.noise_ratio = r.vector_noise_ratio;
  std::string why;
  if (!vo.IsValid(&why)) throw RequestError("vector", why);
}

}  // namespace

void CalibrateRequest::Validate() const {
  if (!level.empty() && !every_level()) {
    try {
      ParseModelLevel(level);
    } catch (const InputError&) {
      throw RequestError("level",
                         "'" + level + "': expected bias, bias-scale, constant, full or all");
    }
  }
  if (level == "full" && data.aux_columns.empty() && !input.empty()) {
    throw RequestError("level", "full needs telemetry channels (`aux`, e.g. i_px,i_nx)");
  }
  ValidateFit(*this);
  ValidateBins(*this);
  ValidateVector(*this);
  std::string why;
  if (!input.empty() && !data.IsValid(&why)) throw RequestError("options", why);
}

}  // namespace magcal::workflow
