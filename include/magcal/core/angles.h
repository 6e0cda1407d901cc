#pragma once
// Angle units: the one pair of conversion constants (radians inside, degrees at the edges).

#include <numbers>

namespace magcal {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kTwoPi = 2.0 * std::numbers::pi;
inline constexpr double kHalfPi = 0.5 * std::numbers::pi;
/// Radians per degree: angle_rad = angle_deg * kRadPerDeg.
inline constexpr double kRadPerDeg = std::numbers::pi / 180.0;
/// Degrees per radian: angle_deg = angle_rad * kDegPerRad.
inline constexpr double kDegPerRad = 180.0 / std::numbers::pi;

}  // namespace magcal
