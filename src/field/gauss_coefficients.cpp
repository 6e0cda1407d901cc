#include "magcal/field/gauss_coefficients.h"

#include <cmath>

namespace magcal::field {

GaussCoefficients GaussCoefficients::Zero(int degree) {
  GaussCoefficients c;
  c.degree = degree;
  c.g.assign(NumPacked(degree), 0.0);
  c.h.assign(NumPacked(degree), 0.0);
  return c;
}

int GaussCoefficients::EffectiveDegree() const {
  for (int n = degree; n >= 1; --n) {
    for (int m = 0; m <= n; ++m) {
      if (g[PackedIndex(n, m)] != 0.0 || h[PackedIndex(n, m)] != 0.0) return n;
    }
  }
  return 0;
}

void GaussCoefficients::TrimToEffectiveDegree() {
  degree = EffectiveDegree();
  g.resize(NumPacked(degree));
  h.resize(NumPacked(degree));
}

bool ModelData::IsValid(std::string* why) const {
  auto fail = [&](const std::string& reason) {
    if (why != nullptr) *why = reason;
    return false;
  };
  auto check_coefficients = [&](const GaussCoefficients& c, const std::string& what) {
    if (c.degree < 0 || c.degree > kMaxDegree) {
      return fail(what + ": degree " + std::to_string(c.degree) + " outside 0.." +
                  std::to_string(kMaxDegree));
    }
    if (c.g.size() != std::size_t(NumPacked(c.degree)) ||
        c.h.size() != std::size_t(NumPacked(c.degree))) {
      return fail(what + ": coefficient arrays do not match the degree");
    }
    for (std::size_t i = 0; i < c.g.size(); ++i) {
      if (!std::isfinite(c.g[i]) || !std::isfinite(c.h[i])) {
        return fail(what + ": a coefficient is not finite");
      }
    }
    return true;
  };
  if (!(reference_radius_km > 0.0) || !std::isfinite(reference_radius_km)) {
    return fail("the reference radius must be finite and > 0 km");
  }
  if (epochs_year.empty()) return fail("a model needs at least one epoch");
  if (epochs_year.size() != epochs.size()) return fail("one coefficient set per epoch is needed");
  for (std::size_t i = 0; i < epochs_year.size(); ++i) {
    if (!std::isfinite(epochs_year[i])) return fail("an epoch is not finite");
    if (i > 0 && !(epochs_year[i] > epochs_year[i - 1])) {
      return fail("epochs must increase strictly");
    }
    if (!check_coefficients(epochs[i], "epoch " + std::to_string(epochs_year[i]))) return false;
  }
  if (!check_coefficients(secular_variation, "secular variation")) return false;
  if (!std::isfinite(valid_from_year) || !std::isfinite(valid_to_year) ||
      !(valid_to_year >= valid_from_year)) {
    return fail("the validity interval must be finite and not reversed");
  }
  return true;
}

}  // namespace magcal::field
