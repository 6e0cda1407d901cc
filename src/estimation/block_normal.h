#pragma once
// Block-sparse normal equations of a binned fit and their solution by block elimination.
// Internal to magcal_estimation.
//
// With shared parameters s and the parameters l_j of bin j, the Gauss–Newton matrix is
// block-arrow shaped: a dense shared block H_ss, one block H_ll_j per bin and the couplings
// H_ls_j; bins do not couple with each other. Eliminating the bin blocks (Schur complement)
//     S = H_ss − Σ_j H_sl_j·H_ll_j⁻¹·H_ls_j,   S·δs = −g_s + Σ_j H_sl_j·H_ll_j⁻¹·g_l_j,
//     δl_j = −H_ll_j⁻¹·(g_l_j + H_ls_j·δs)
// costs O(B·(p_l³ + p_l²·p_s) + p_s³) instead of the O((B·p_l + p_s)³) of the dense system, and
// the same factors give the covariance blocks:
//     C_ss = S⁻¹,   C_ls_j = −H_ll_j⁻¹·H_ls_j·C_ss,   C_ll_j = H_ll_j⁻¹ − C_ls_j·(H_ll_j⁻¹·H_ls_j)ᵀ.

#include <Eigen/Core>
#include <vector>

namespace magcal::estimation_detail {

/// ½Σρ(r²), JᵀWJ and JᵀWr of a binned fit, in blocks.
struct BlockNormal {
  Eigen::MatrixXd hss;                ///< p_s × p_s
  Eigen::VectorXd gs;                 ///< p_s
  std::vector<Eigen::MatrixXd> hll;   ///< per bin, p_l × p_l
  std::vector<Eigen::MatrixXd> hls;   ///< per bin, p_l × p_s
  std::vector<Eigen::VectorXd> gl;    ///< per bin, p_l
  double cost = 0.0;                  ///< ½Σρ(r²) (nT²)
  double sum_weight = 0.0;            ///< Σρ'
  double sum_weighted_r2 = 0.0;       ///< Σρ'r² (nT²)
  Eigen::Index count = 0;
  bool finite = true;
  int num_bins() const { return static_cast<int>(hll.size()); }
  int ps() const { return static_cast<int>(gs.size()); }
  int pl() const { return hll.empty() ? 0 : static_cast<int>(hll[0].rows()); }
  /// The dense (p_s + B·p_l)² matrix and gradient, ordered [s, l_0, l_1, ...] (tests only).
  Eigen::MatrixXd DenseMatrix() const;
  Eigen::VectorXd DenseGradient() const;
};

/// The step δ of (H + μ·diag(H))·δ = −g by block elimination. Returns false if a damped block
/// or the Schur complement is not positive definite.
bool SolveBlockNormal(const BlockNormal& ne, double mu, Eigen::VectorXd* ds,
                      std::vector<Eigen::VectorXd>* dl);

/// Covariance blocks σ²·H⁻¹ from the same elimination, and the condition number of the
/// diagonally scaled blocks (the largest of S's and the bins'; infinity if one is singular).
struct BlockCovariance {
  Eigen::MatrixXd ss;               ///< p_s × p_s
  std::vector<Eigen::MatrixXd> ll;  ///< per bin, p_l × p_l
  std::vector<Eigen::MatrixXd> ls;  ///< per bin, p_l × p_s
  double condition = 0.0;
  bool ok = false;
};
BlockCovariance InvertBlockNormal(const BlockNormal& ne, double sigma2);

}  // namespace magcal::estimation_detail
