#include "terms.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace magcal::estimation_detail {

TermValues TermValues::FromExt(const Eigen::VectorXd& ext, const ExtLayout& layout) {
  TermValues v;
  if (ext.size() >= layout.size()) {
    v.time_shift_s = ext[layout.Tau()];
    v.temperature_scale_per_degC = ext.segment<3>(layout.K(0));
  }
  return v;
}

bool TimesUsableForShift(const DatasetView& data) {
  const DatasetView::SeriesMap& t = data.time_s;
  if (t.size() != data.size() || t.size() < 2) return false;
  for (Eigen::Index i = 0; i < t.size(); ++i) {
    if (!std::isfinite(t[i])) return false;
    if (i > 0 && !(t[i] > t[i - 1])) return false;
  }
  return true;
}

void InterpolateChannels(const DatasetView& data, Eigen::Index hint, double target_s, double* u,
                         double* u_dot) {
  const DatasetView::SeriesMap& time_s = data.time_s;
  const Eigen::Index n = time_s.size();
  const int k = data.num_channels();
  // Segment j with t_j <= target < t_{j+1}, j in [0, n − 2].
  Eigen::Index j = std::min<Eigen::Index>(std::max<Eigen::Index>(hint, 0), n - 2);
  while (j > 0 && time_s[j] > target_s) --j;
  while (j < n - 2 && time_s[j + 1] <= target_s) ++j;
  const Eigen::Index j0 = std::max<Eigen::Index>(j - 1, 0),
                     j3 = std::min<Eigen::Index>(j + 2, n - 1);
  const double t0 = time_s[j0], t1 = time_s[j], t2 = time_s[j + 1], t3 = time_s[j3];
  const double h = t2 - t1;
  const double x = (target_s - t1) / h;
  for (int c = 0; c < k; ++c) {
    const double p0 = data.aux(c, j0), p1 = data.aux(c, j), p2 = data.aux(c, j + 1),
                 p3 = data.aux(c, j3);
    const double m1 = (p2 - p0) / (t2 - t0);  // unit/s; one-sided at the first segment
    const double m2 = (p3 - p1) / (t3 - t1);
    double value, slope;
    if (x < 0) {  // before the first sample: linear extrapolation along the end tangent
      value = p1 + m1 * (target_s - t1);
      slope = m1;
    } else if (x > 1) {
      value = p2 + m2 * (target_s - t2);
      slope = m2;
    } else {
      const double x2 = x * x, x3 = x2 * x;
      value = (2 * x3 - 3 * x2 + 1) * p1 + (x3 - 2 * x2 + x) * h * m1 + (-2 * x3 + 3 * x2) * p2 +
              (x3 - x2) * h * m2;
      slope = ((6 * x2 - 6 * x) * p1 + (3 * x2 - 4 * x + 1) * h * m1 + (-6 * x2 + 6 * x) * p2 +
               (3 * x2 - 2 * x) * h * m2) /
              h;
    }
    if (u) u[c] = value;
    if (u_dot) u_dot[c] = slope;
  }
}

TermResidual::TermResidual(const SensorModel& model, const TermSetup& setup,
                           const TermValues& values, const DatasetView& data)
    : model_(model),
      setup_(setup),
      values_(values),
      data_(data),
      plain_(model),
      a_(model.Correction()) {}

void TermResidual::Channels(Eigen::Index i, double* u, double* u_dot) const {
  const int k = data_.num_channels();
  if (setup_.time_shift()) {
    InterpolateChannels(data_, i, data_.time_s[i] - values_.time_shift_s, u, u_dot);
    return;
  }
  for (int c = 0; c < k; ++c) {
    if (u) u[c] = data_.aux(c, i);
    if (u_dot) u_dot[c] = 0.0;
  }
}

double TermResidual::Evaluate(Eigen::Index i, double ref_nT, Eigen::Vector3d* corrected) const {
  const int k = data_.num_channels();
  if (!setup_.any()) {
    Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 64, 1> u_buf(k);  // no allocation for K ≤ 64
    data_.Channels(i, u_buf.data());
    const double* u = k > 0 ? u_buf.data() : nullptr;
    const Eigen::Vector3d y = data_.Raw(i);
    const double r = plain_.Evaluate(y.data(), u, ref_nT, nullptr);
    if (corrected) {
      Eigen::Vector3d z = y - model_.bias_nT;
      for (int c = 0; c < k; ++c) z -= model_.s_nT_per_unit.col(c) * u[c];
      *corrected = a_.triangularView<Eigen::Lower>() * z;
    }
    return r;
  }
  Eigen::VectorXd u(k);
  Channels(i, u.data(), nullptr);
  Eigen::Vector3d z = data_.raw_nT.col(i) - model_.bias_nT;
  if (k > 0) z -= model_.s_nT_per_unit * u;
  if (setup_.temperature()) {
    const double dtheta = u[setup_.temperature_channel] - setup_.temperature_reference_degC;
    for (int a = 0; a < 3; ++a) z[a] /= 1.0 + values_.temperature_scale_per_degC[a] * dtheta;
  }
  const Eigen::Vector3d v = a_.triangularView<Eigen::Lower>() * z;
  if (corrected) *corrected = v;
  const double norm = v.norm();
  if (!(norm > 0)) return std::numeric_limits<double>::quiet_NaN();
  return norm - ref_nT;
}

}  // namespace magcal::estimation_detail
