#include "magcal/core/dataset.h"

#include <cmath>

#include "magcal/core/error.h"

namespace magcal {

namespace {

using Strides = DatasetView::Strides;

DatasetView::SeriesMap SeriesOf(const Eigen::VectorXd& v) {
  return {v.data(), v.size(), Eigen::InnerStride<>(1)};
}

}  // namespace

DatasetView::DatasetView(const Dataset& d)
    : time_s(SeriesOf(d.time_s)),
      raw_nT(d.raw_nT.data(), 3, d.raw_nT.cols(), Strides(3, 1)),
      aux(d.aux.data(), d.aux.rows(), d.aux.cols(),
          Strides(std::max<Eigen::Index>(1, d.aux.rows()), 1)),
      aux_names(d.aux_names),
      ref_nT(SeriesOf(d.ref_nT)),
      source(d.source) {}

DatasetView::DatasetView(const FieldMap& raw, const ChannelMap& channels,
                         const std::vector<std::string>& names, const SeriesMap& ref,
                         const SeriesMap& time, std::string_view src)
    : time_s(time), raw_nT(raw), aux(channels), aux_names(names), ref_nT(ref), source(src) {}

void Dataset::Validate() const { DatasetView(*this).Validate(); }

void DatasetView::Validate() const {
  const Eigen::Index n = size();
  const std::string src = source.empty() ? std::string("<data set>") : std::string(source);
  if (time_s.size() != 0 && time_s.size() != n) {
    throw InputError("time has " + std::to_string(time_s.size()) + " samples, field has " +
                         std::to_string(n),
                     src);
  }
  if (aux.cols() != n && aux.rows() > 0) {
    throw InputError("telemetry has " + std::to_string(aux.cols()) + " samples, field has " +
                         std::to_string(n),
                     src);
  }
  if (static_cast<Eigen::Index>(aux_names.size()) != aux.rows()) {
    throw InputError("telemetry has " + std::to_string(aux.rows()) + " channels but " +
                         std::to_string(aux_names.size()) + " names",
                     src);
  }
  if (ref_nT.size() != 0 && ref_nT.size() != n) {
    throw InputError("reference magnitude has " + std::to_string(ref_nT.size()) +
                         " samples, field has " + std::to_string(n),
                     src);
  }
  // The common case first, whole arrays at once: x·0 is 0 for every finite x and NaN
  // otherwise, so a sum of them is 0 exactly when all are finite (a vectorised pass instead of
  // a branch per value). Only if one is bad does the loop below find and name the first.
  auto all_finite = [](const auto& a) { return a.size() == 0 || (a.array() * 0.0).sum() == 0.0; };
  if (all_finite(raw_nT) && all_finite(aux) && all_finite(time_s) && all_finite(ref_nT) &&
      (ref_nT.size() == 0 || ref_nT.minCoeff() > 0)) {
    return;
  }
  // Report "sample i" as a 1-based sample number (not a file line: the reader knows lines).
  auto where = [&](Eigen::Index i) { return "sample " + std::to_string(i + 1); };
  static const char* kAxis[] = {"field x", "field y", "field z"};
  for (Eigen::Index i = 0; i < n; ++i) {
    for (int r = 0; r < 3; ++r) {
      if (!std::isfinite(raw_nT(r, i))) {
        throw InputError(where(i) + ": value is not finite", src, 0, kAxis[r]);
      }
    }
    for (Eigen::Index k = 0; k < aux.rows(); ++k) {
      if (!std::isfinite(aux(k, i))) {
        throw InputError(where(i) + ": value is not finite", src, 0,
                         aux_names[static_cast<std::size_t>(k)]);
      }
    }
    if (ref_nT.size() != 0 && !(std::isfinite(ref_nT[i]) && ref_nT[i] > 0)) {
      throw InputError(where(i) + ": reference magnitude must be finite and positive", src, 0,
                       "reference");
    }
    if (time_s.size() != 0 && !std::isfinite(time_s[i])) {
      throw InputError(where(i) + ": time is not finite", src, 0, "time");
    }
  }
}

Dataset DatasetView::ToDataset() const {
  Dataset out;
  out.source = std::string(source);
  out.aux_names = aux_names;
  out.raw_nT = raw_nT;
  out.aux = aux;
  out.time_s = time_s;
  out.ref_nT = ref_nT;
  return out;
}

Dataset Dataset::Slice(Eigen::Index begin, Eigen::Index count) const {
  Dataset out;
  out.source = source;
  out.aux_names = aux_names;
  out.raw_nT = raw_nT.middleCols(begin, count);
  if (aux.rows() > 0) out.aux = aux.middleCols(begin, count);
  if (time_s.size() > 0) out.time_s = time_s.segment(begin, count);
  if (ref_nT.size() > 0) out.ref_nT = ref_nT.segment(begin, count);
  return out;
}

}  // namespace magcal
