#pragma once
// Recursive (on-board) estimation of the 9 + 3K sensor parameters: an extended Kalman filter
// after Crassidis, Lai & Harman, "Real-time attitude-independent three-axis magnetometer
// calibration", JGCD 28(1), 2005, in the Foster–Elkaim parametrisation of SensorModel and with
// the time-varying bias terms S of Springmann & Cutler added to the state.
//
// State x = SensorModel::Pack() (a b c rho phi lambda bias_nT S), constant in time up to an
// optional random walk (process noise) for slow drift. Each sample is one scalar measurement,
// the field magnitude R (nT), modelled as
//
//     R = h(x) + v,   h(x) = |A(x)·(y − bias − S·u)|,   A = T⁻¹,
//
// i.e. the magnitude residual of the batch fit (magnitude_residual.h) rather than Crassidis et al.'s
// squared form: its noise is, to first order, v = eᵀA·n with n the per-axis sensor noise and
// e the unit calibrated field, so var(v) = σ²·|Aᵀe|² (+ the reference's own variance). With a
// scalar measurement the update is a rank-1 covariance downdate, P ← P − (PH)(PH)ᵀ / s: no
// matrix inverse. Fixed-size Eigen types are used for K ≤ 8 channels.

#include <Eigen/Core>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "magcal/core/sensor_model.h"

namespace magcal {

/// Tuning of the recursive estimator. Plain struct with documented defaults.
struct RecursiveEstimatorOptions {
  /// White sensor noise, 1σ per axis (nT), quantisation included (sqrt(σ² + q²/12)).
  double sensor_noise_nT = 70.0;
  /// 1σ of the reference magnitude R itself (nT): field-model error, 0 if R is exact.
  double reference_noise_nT = 0.0;
  /// Random-walk densities for slow drift; the variance added per second of data time.
  /// Bias (nT/√s), applied to bias_x, bias_y, bias_z.
  double bias_random_walk_nT_per_sqrt_s = 0.0;
  /// S coefficients ((nT/unit)/√s).
  double s_random_walk_per_sqrt_s = 0.0;
  /// Scale factors (1/√s) and angles (rad/√s).
  double shape_random_walk_per_sqrt_s = 0.0;
  /// Reject a sample whose innovation exceeds this many of its predicted σ (0 = never reject).
  double innovation_gate_sigma = 0.0;
  /// Gauss–Newton iterations of each update (iterated EKF); 1 is the plain EKF. More
  /// iterations relinearise within the update and help while the state is far from the truth.
  int iterations = 1;
  /// Time step (s) assumed between samples when no times are given (process noise only).
  double default_sample_interval_s = 1.0;

  /// True if every option is finite and in range; otherwise false with the reason in `why`.
  bool IsValid(std::string* why = nullptr) const;
};

/// The starting point of the filter: a model and the covariance of its packed parameters.
struct RecursivePrior {
  SensorModel model;
  Eigen::MatrixXd covariance;  ///< (9+3K)², over SensorModel::Pack()

  /// The default prior for K channels: the identity model with 1σ of 0.1 on the scales,
  /// 0.1 rad on the angles, `bias_sigma_nT` on the bias and `s_sigma_nT_per_unit` on S;
  /// uncorrelated.
  static RecursivePrior Default(int num_channels, double bias_sigma_nT = 10000.0,
                                double s_sigma_nT_per_unit = 5000.0);
  /// A previous calibration (e.g. a batch fit) with its covariance, inflated by `inflation`
  /// (variance multiplier ≥ 1) to allow for change since it was made. A parameter with zero
  /// variance (one the fit held fixed, e.g. S of a constant-level fit) gets the default prior's
  /// variance instead, uncorrelated, so the filter can estimate it.
  static RecursivePrior FromCalibration(const SensorModel& model, const Eigen::MatrixXd& covariance,
                                        double inflation = 1.0);

  /// True if sizes agree, the model is valid and the covariance is symmetric positive definite.
  bool IsValid(std::string* why = nullptr) const;
};

/// What happened to one sample.
enum class UpdateStatus {
  kAccepted,            ///< the state was updated
  kRejectedGate,        ///< innovation beyond RecursiveEstimatorOptions::innovation_gate_sigma
  kRejectedNonFinite,   ///< a non-finite input value
  kRejectedDegenerate,  ///< calibrated field of zero length or a non-positive innovation variance
};
std::string_view ToString(
    UpdateStatus status);  ///< "accepted", "gated", "non-finite", "degenerate"

/// Outcome of one update.
struct UpdateResult {
  UpdateStatus status = UpdateStatus::kAccepted;
  double innovation_nT = 0.0;        ///< R − h(x⁻), before the update
  double innovation_sigma_nT = 0.0;  ///< its predicted 1σ, sqrt(H·P⁻·Hᵀ + var(v))
};

/// Running counts of the filter.
struct RecursiveSummary {
  long long num_samples = 0;   ///< samples offered
  long long num_accepted = 0;  ///< samples that updated the state
  long long num_gated = 0;
  long long num_non_finite = 0;
  long long num_degenerate = 0;
  /// Mean normalised innovation squared over accepted samples (≈ 1 when the noise is right).
  double mean_nis = 0.0;
};

/// The extended Kalman filter. Fed one sample at a time; estimates and 1σ at any moment.
/// Thread-safety: the filter is a state machine (Update mutates it): one object belongs to one
/// thread at a time; distinct objects share nothing and may run in parallel.
class RecursiveEstimator {
 public:
  /// Throws InputError if the prior or the options are not valid.
  explicit RecursiveEstimator(const RecursivePrior& prior,
                              const RecursiveEstimatorOptions& options = {});
  ~RecursiveEstimator();
  RecursiveEstimator(const RecursiveEstimator&);
  RecursiveEstimator& operator=(const RecursiveEstimator&);
  RecursiveEstimator(RecursiveEstimator&&) noexcept;
  RecursiveEstimator& operator=(RecursiveEstimator&&) noexcept;

  /// One sample: raw reading (nT, 3 values), channel values (K values, model order; may be
  /// null when K = 0), reference magnitude (nT, > 0), and the data time elapsed since the
  /// previous sample (s; < 0 means RecursiveEstimatorOptions::default_sample_interval_s), used
  /// only for the process noise. Allocation-free for K ≤ 8.
  UpdateResult Update(const double* raw_nT, const double* u, double reference_nT,
                      double dt_s = -1.0);

  int num_channels() const;
  int num_parameters() const;
  /// The current estimate as a model (invariants are not enforced between updates).
  SensorModel model() const;
  /// The packed estimate (SensorModel::Pack order).
  Eigen::VectorXd state() const;
  Eigen::MatrixXd covariance() const;
  /// 1σ of each packed parameter.
  Eigen::VectorXd sigma() const;
  const RecursiveSummary& summary() const { return summary_; }
  const RecursiveEstimatorOptions& options() const { return options_; }

  /// The measurement Jacobian ∂h/∂x (9 + 3K) and h (nT) at state x for one sample; exposed for
  /// tests (finite differences) and diagnostics.
  static Eigen::VectorXd MeasurementJacobian(const Eigen::VectorXd& x,
                                             const Eigen::Vector3d& raw_nT,
                                             const Eigen::VectorXd& u, double* h_nT);

  class Core;  // fixed- or dynamic-size implementation

 private:
  RecursiveEstimatorOptions options_;
  RecursiveSummary summary_;
  std::unique_ptr<Core> core_;
};

}  // namespace magcal
