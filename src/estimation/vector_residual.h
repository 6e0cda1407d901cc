#pragma once
// The vector residual of the attitude-aided fit, its Jacobian, its normal equations, and the
// rotations it needs (exponential map, left Jacobian, Wahba's problem). Internal to
// magcal_estimation.
//
// Extended vector of the vector fit: [SensorModel::Pack() (9 + 3K), R slot (unused, 0),
// θ (3, rad)], so that the Levenberg–Marquardt driver of the scalar fit (partial_sums.h) runs it.
#include <Eigen/Core>
#include <vector>

#include "magcal/core/dataset.h"
#include "magcal/core/sensor_model.h"
#include "magcal/estimation/partial_sums.h"

namespace magcal::estimation_detail {

/// Index of θ_x in the extended vector of the vector fit (θ_y, θ_z follow).
inline int RotationIndex(int num_channels) { return NumParameters(num_channels) + 1; }

/// exp([θ]×): the rotation by |θ| rad about θ.
Eigen::Matrix3d RotationFromVector(const Eigen::Vector3d& theta_rad);
/// The rotation vector of a rotation matrix (log map; |θ| ≤ π).
Eigen::Vector3d VectorFromRotation(const Eigen::Matrix3d& rotation);
/// The left Jacobian J_l(θ): exp([θ + δ]×) ≈ exp([J_l(θ)·δ]×)·exp([θ]×) for small δ.
Eigen::Matrix3d LeftJacobian(const Eigen::Vector3d& theta_rad);

/// The residual r = T·R(θ)·v_body + bias + S·u − raw (nT) of one sample and, if `jac` is given,
/// its Jacobian (3 × (9 + 3K + 4)) over the extended vector (zero column at the R slot).
Eigen::Vector3d VectorResidual(const Eigen::VectorXd& ext, int num_channels,
                               const Eigen::Vector3d& v_body_nT, const Eigen::Vector3d& raw_nT,
                               const double* u, Eigen::MatrixXd* jac);

/// Normal equations of the squared vector residuals over the free entries `free` of `ext`:
/// JᵀJ, Jᵀr, cost ½Σ|r|², count = N, sum_weight = 3N, sum_weighted_r2 = Σ|r|² (a kNormal
/// PartialSums, as the Levenberg–Marquardt driver takes it).
PartialSums VectorNormalEquations(const Eigen::VectorXd& ext, const std::vector<int>& free,
                                  const Dataset& data,
                                  const Eigen::Ref<const Eigen::Matrix3Xd>& b_body_nT);

/// The rotation R minimising Σ|c_i − R·v_i|² (orthogonal Procrustes / Wahba, by the SVD of
/// Σ c_i v_iᵀ with det R = +1), and the RMS per axis (nT) of c_i − R·v_i through `rms_nT`.
Eigen::Matrix3d WahbaRotation(const Eigen::Ref<const Eigen::Matrix3Xd>& c_nT,
                              const Eigen::Ref<const Eigen::Matrix3Xd>& v_nT, double* rms_nT);

}  // namespace magcal::estimation_detail
