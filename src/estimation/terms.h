#pragma once
// The model terms beyond the sensor model (time shift, temperature scale) and the extended
// parameter vector the refinement works on. Internal to magcal_estimation.
//
// Extended vector: [packed sensor model (9 + 3K), R, τ, k_x, k_y, k_z]
//   R   unknown constant reference magnitude (nT; kUnknownConstant only)
//   τ   time shift (s): the channels enter as u(t_i − τ)
//   k   temperature scale coefficients (1/°C): z' = D⁻¹z, D = I + diag(k)(θ − θ₀)
//
// With both terms the residual is r = |A·D⁻¹·(y − b − S·u(t − τ))| − R and, with v = A·z',
// n = v/|v|, w = Aᵀn, w' = D⁻¹w (per axis):
//   ∂r/∂θ_T = −wᵀ(∂T/∂θ_T)v,  ∂r/∂b = −w'ᵀ,  ∂r/∂S(:,c) = −w'ᵀu_c,
//   ∂r/∂τ = w'ᵀ·S·u̇(t − τ) + Σ_j w'_j·z'_j·k_j·θ̇(t − τ),   ∂r/∂k_j = −w'_j·z'_j·(θ − θ₀)
// (θ is a channel, so with both terms it is shifted too).

#include <Eigen/Core>
#include <string>
#include <vector>

#include "magcal/core/dataset.h"
#include "magcal/core/sensor_model.h"
#include "magcal/estimation/magnitude_residual.h"

namespace magcal::estimation_detail {

/// Layout of the extended vector for K channels.
struct ExtLayout {
  int np = 9;  ///< 9 + 3K
  int R() const { return np; }
  int Tau() const { return np + 1; }
  int K(int axis) const { return np + 2 + axis; }
  int size() const { return np + 5; }
};

/// Which terms a problem has (fixed during a fit).
struct TermSetup {
  bool shift = false;                           ///< the time-shift term is on (data.time_s)
  int temperature_channel = -1;                 ///< ≥ 0: the temperature-scale term is on
  double temperature_reference_degC = 0.0;      ///< θ₀
  double temperature_max_abs_delta_degC = 0.0;  ///< max |θ − θ₀| over the data (admissible k)
  double time_shift_max_s = 2.0;                ///< admissible |τ|
  bool time_shift() const { return shift; }
  bool temperature() const { return temperature_channel >= 0; }
  bool any() const { return time_shift() || temperature(); }
};

/// Current values of the terms.
struct TermValues {
  double time_shift_s = 0.0;
  Eigen::Vector3d temperature_scale_per_degC = Eigen::Vector3d::Zero();
  static TermValues FromExt(const Eigen::VectorXd& ext, const ExtLayout& layout);
};

/// Channel values at time `target_s` by cubic Hermite interpolation with Catmull–Rom tangents
/// over the (strictly increasing) `data.time_s`, linear extrapolation beyond the ends; `hint` is a
/// sample index near the target (the search walks from it). Writes K values and their time
/// derivatives (unit/s) to `u` and `u_dot` (either may be null).
void InterpolateChannels(const DatasetView& data, Eigen::Index hint, double target_s, double* u,
                         double* u_dot);

/// Per-sample evaluation of the residual with the terms (the slow, general path used outside
/// the normal equations: robust σ, residual statistics, hold-out, diagnostics). Without terms
/// it is MagnitudeResidual exactly.
class TermResidual {
 public:
  TermResidual(const SensorModel& model, const TermSetup& setup, const TermValues& values,
               const DatasetView& data);
  /// r_i (nT) against `ref_nT`; `corrected` (if non-null) receives A·D⁻¹·z (nT).
  double Evaluate(Eigen::Index i, double ref_nT, Eigen::Vector3d* corrected = nullptr) const;
  /// The channel values the model sees at sample i (shifted when the term is on), K long.
  void Channels(Eigen::Index i, double* u, double* u_dot) const;

 private:
  const SensorModel& model_;
  TermSetup setup_;
  TermValues values_;
  DatasetView data_;  // a view (copied: cheap), so a temporary view cannot dangle
  MagnitudeResidual plain_;
  Eigen::Matrix3d a_;
};

/// True if `time_s` is N long, finite and strictly increasing.
bool TimesUsableForShift(const DatasetView& data);

}  // namespace magcal::estimation_detail
