#pragma once
// The sample statistics every fit and check shares: the median, the robust σ (MAD) and the
// Bayesian information criterion. One definition each, so that the fits in memory, through
// partial sums, binned and vector, and the application layer's checks agree.

#include <vector>

namespace magcal {

/// σ of a normal distribution per unit of its median absolute deviation, 1/Φ⁻¹(3/4) ≈ 1.4826
/// (Hampel 1974; Rousseeuw & Croux 1993), to the four decimals every magcal release used.
inline constexpr double kMadToSigma = 1.4826;

/// The element of rank ⌊n/2⌋ (the upper of the two middle ones for even n); 0 when empty.
double Median(std::vector<double> values);

/// Robust σ: kMadToSigma · median |v − median v| (the same units as the values); 0 when empty.
double RobustSigma(std::vector<double> values);

/// Robust σ of values centred on zero by construction (vector residual components):
/// kMadToSigma · median |v|.
double RobustSigmaAboutZero(std::vector<double> values);

/// Bayesian information criterion of a least-squares fit with Gaussian residuals (Schwarz
/// 1978): n·ln(SS/n) + p·ln(n), SS floored at 1e-300 (a perfect fit); n ≥ 1.
double Bic(double sum_of_squares, double num_residuals, double num_parameters);

}  // namespace magcal
