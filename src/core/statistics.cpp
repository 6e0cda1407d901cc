#include "magcal/core/statistics.h"

#include <algorithm>
#include <cmath>
#include <iterator>

namespace magcal {

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

double RobustSigma(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const double med = Median(v);
  for (double& x : v) x = std::abs(x - med);
  return kMadToSigma * Median(std::move(v));
}

double RobustSigmaAboutZero(std::vector<double> v) {
  for (double& x : v) x = std::abs(x);
  return kMadToSigma * Median(std::move(v));
}

double Bic(double ss, double n, double p) {
  return n * std::log(std::max(ss, 1e-300) / n) + p * std::log(n);
}

}  // namespace magcal
