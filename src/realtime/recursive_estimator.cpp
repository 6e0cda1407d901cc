#include "magcal/realtime/recursive_estimator.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <utility>

#include "magcal/core/error.h"
#include "magcal/estimation/magnitude_residual.h"

namespace magcal {
namespace {

// h(x) = |A(x)(y − bias − S·u)| and its gradient for one sample (the batch fit's residual
// kernel, estimation/magnitude_residual.h, with R = 0), on the raw state array so that the
// fixed-size and the dynamic-size filter share it. Returns false if the calibrated field has
// zero length or T is singular. `g_norm2` = |Aᵀn|², the factor of the sensor noise variance in
// var(h).
bool MagnitudeAndJacobian(const double* x, const double* y, const double* u, int k_channels,
                          double* jac, double* h, double* g_norm2) {
  MagnitudeShape shape;
  if (!MagnitudeShape::FromPacked(x, &shape)) return false;
  const double r = EvaluateMagnitudeResidual(shape, x, k_channels, y, u, 0.0, jac, g_norm2);
  if (!std::isfinite(r)) return false;
  *h = r;
  return true;
}

struct NoiseModel {
  double sensor_var_nT2;
  double reference_var_nT2;
  double gate_sigma;
  int iterations;
};

}  // namespace

// The filter proper, with the state size N a compile-time constant or Eigen::Dynamic.
class RecursiveEstimator::Core {
 public:
  virtual ~Core() = default;
  virtual std::unique_ptr<Core> Clone() const = 0;
  virtual UpdateResult Update(const double* raw_nT, const double* u, double reference_nT,
                              double dt_s, const NoiseModel& noise) = 0;
  virtual Eigen::VectorXd State() const = 0;
  virtual Eigen::MatrixXd Covariance() const = 0;
  virtual int NumChannels() const = 0;
};

namespace {

template <int N>
class CoreImpl final : public RecursiveEstimator::Core {
 public:
  using Vec = Eigen::Matrix<double, N, 1>;
  using Mat = Eigen::Matrix<double, N, N>;

  CoreImpl(const Eigen::VectorXd& x0, const Eigen::MatrixXd& p0, const Eigen::VectorXd& q_psd)
      : x_(x0),
        p_(p0),
        q_psd_(q_psd),
        jac_(x0.size()),
        ph_(x0.size()),
        x_prior_(x0.size()),
        k_channels_(static_cast<int>((x0.size() - 9) / 3)),
        has_process_noise_(q_psd.maxCoeff() > 0) {}

  std::unique_ptr<RecursiveEstimator::Core> Clone() const override {
    return std::make_unique<CoreImpl>(*this);
  }

  UpdateResult Update(const double* raw_nT, const double* u, double reference_nT, double dt_s,
                      const NoiseModel& noise) override {
    UpdateResult result;
    // Propagation: constant parameters plus a random walk, P ← P + Q·dt.
    if (has_process_noise_ && dt_s > 0) p_.diagonal().noalias() += dt_s * q_psd_;
    // Iterated EKF (Gauss–Newton on this one sample's MAP problem; iterations = 1 is the plain
    // EKF): relinearise at x_i, x_{i+1} = x⁻ + PH_i·(z − h(x_i) − H_i(x⁻ − x_i)) / s_i.
    x_prior_ = x_;
    double s = 0;
    for (int it = 0; it < noise.iterations; ++it) {
      double h = 0, g_norm2 = 0;
      if (!MagnitudeAndJacobian(x_.data(), raw_nT, u, k_channels_, jac_.data(), &h, &g_norm2)) {
        x_ = x_prior_;
        result.status = UpdateStatus::kRejectedDegenerate;
        return result;
      }
      ph_.noalias() = p_.template selfadjointView<Eigen::Lower>() * jac_;
      const double r_var = noise.sensor_var_nT2 * g_norm2 + noise.reference_var_nT2;
      s = jac_.dot(ph_) + r_var;
      if (!(s > 0) || !std::isfinite(s)) {
        x_ = x_prior_;
        result.status = UpdateStatus::kRejectedDegenerate;
        return result;
      }
      double innovation = reference_nT - h;
      if (it == 0) {
        result.innovation_nT = innovation;
        result.innovation_sigma_nT = std::sqrt(s);
        if (noise.gate_sigma > 0 &&
            std::abs(innovation) > noise.gate_sigma * result.innovation_sigma_nT) {
          result.status = UpdateStatus::kRejectedGate;
          return result;
        }
      } else {
        innovation -= jac_.dot(x_prior_ - x_);
      }
      x_ = x_prior_;
      x_.noalias() += (innovation / s) * ph_;
    }
    // Rank-1 covariance update P ← P − (PH)(PH)ᵀ/s on the lower triangle (the product above
    // reads only the lower triangle).
    p_.template selfadjointView<Eigen::Lower>().rankUpdate(ph_, -1.0 / s);
    return result;
  }

  Eigen::VectorXd State() const override { return x_; }
  Eigen::MatrixXd Covariance() const override {
    Eigen::MatrixXd full = p_.template selfadjointView<Eigen::Lower>();
    return full;
  }
  int NumChannels() const override { return k_channels_; }

 private:
  Vec x_;
  Mat p_;  // lower triangle is authoritative
  Vec q_psd_;
  Vec jac_;
  Vec ph_;
  Vec x_prior_;
  int k_channels_;
  bool has_process_noise_;
};

std::unique_ptr<RecursiveEstimator::Core> MakeCore(const Eigen::VectorXd& x0,
                                                   const Eigen::MatrixXd& p0,
                                                   const Eigen::VectorXd& q) {
  switch (x0.size()) {
    case 9:
      return std::make_unique<CoreImpl<9>>(x0, p0, q);
    case 12:
      return std::make_unique<CoreImpl<12>>(x0, p0, q);
    case 15:
      return std::make_unique<CoreImpl<15>>(x0, p0, q);
    case 18:
      return std::make_unique<CoreImpl<18>>(x0, p0, q);
    case 21:
      return std::make_unique<CoreImpl<21>>(x0, p0, q);
    case 24:
      return std::make_unique<CoreImpl<24>>(x0, p0, q);
    case 27:
      return std::make_unique<CoreImpl<27>>(x0, p0, q);
    case 30:
      return std::make_unique<CoreImpl<30>>(x0, p0, q);
    case 33:
      return std::make_unique<CoreImpl<33>>(x0, p0, q);
    default:
      return std::make_unique<CoreImpl<Eigen::Dynamic>>(x0, p0, q);
  }
}

}  // namespace

bool RecursiveEstimatorOptions::IsValid(std::string* why) const {
  auto fail = [why](const char* reason) {
    if (why) *why = reason;
    return false;
  };
  if (!(sensor_noise_nT > 0 && std::isfinite(sensor_noise_nT))) {
    return fail("sensor_noise_nT must be positive and finite");
  }
  for (double v : {reference_noise_nT, bias_random_walk_nT_per_sqrt_s, s_random_walk_per_sqrt_s,
                   shape_random_walk_per_sqrt_s, innovation_gate_sigma}) {
    if (!(v >= 0 && std::isfinite(v))) {
      return fail("noise densities, reference noise and the gate must be finite and >= 0");
    }
  }
  if (iterations < 1 || iterations > 100) return fail("iterations must lie in [1, 100]");
  if (!(default_sample_interval_s > 0 && std::isfinite(default_sample_interval_s))) {
    return fail("default_sample_interval_s must be positive and finite");
  }
  return true;
}

RecursivePrior RecursivePrior::Default(int num_channels, double bias_sigma_nT,
                                       double s_sigma_nT_per_unit) {
  if (num_channels < 0) throw InputError("number of channels must be >= 0");
  if (!(bias_sigma_nT > 0) || !(s_sigma_nT_per_unit > 0)) {
    throw InputError("prior standard deviations must be positive");
  }
  RecursivePrior prior;
  prior.model = SensorModel::Identity(num_channels);
  const int n = NumParameters(num_channels);
  Eigen::VectorXd sigma(n);
  sigma.head<3>().setConstant(0.1);
  sigma.segment<3>(3).setConstant(0.1);
  sigma.segment<3>(6).setConstant(bias_sigma_nT);
  sigma.tail(3 * num_channels).setConstant(s_sigma_nT_per_unit);
  prior.covariance = sigma.array().square().matrix().asDiagonal();
  return prior;
}

RecursivePrior RecursivePrior::FromCalibration(const SensorModel& model,
                                               const Eigen::MatrixXd& covariance,
                                               double inflation) {
  if (!(inflation >= 1) || !std::isfinite(inflation)) {
    throw InputError("prior inflation must be a finite number >= 1");
  }
  const int n = model.num_parameters();
  if (covariance.rows() != n || covariance.cols() != n) {
    throw InputError("the calibration's covariance is " + std::to_string(covariance.rows()) + "x" +
                     std::to_string(covariance.cols()) + " but the model has " + std::to_string(n) +
                     " parameters");
  }
  const RecursivePrior fallback = Default(model.num_channels());
  RecursivePrior prior;
  prior.model = model;
  prior.covariance = inflation * 0.5 * (covariance + covariance.transpose());
  for (int i = 0; i < n; ++i) {
    if (!(prior.covariance(i, i) > 0)) {
      prior.covariance.row(i).setZero();
      prior.covariance.col(i).setZero();
      prior.covariance(i, i) = fallback.covariance(i, i);
    }
  }
  return prior;
}

bool RecursivePrior::IsValid(std::string* why) const {
  auto fail = [why](const std::string& reason) {
    if (why) *why = reason;
    return false;
  };
  std::string model_why;
  if (!model.IsValid(&model_why)) return fail("prior model: " + model_why);
  const int n = model.num_parameters();
  if (covariance.rows() != n || covariance.cols() != n) {
    return fail("prior covariance must be " + std::to_string(n) + "x" + std::to_string(n));
  }
  if (!covariance.allFinite()) return fail("prior covariance has non-finite entries");
  if ((covariance - covariance.transpose()).norm() > 1e-9 * covariance.norm()) {
    return fail("prior covariance is not symmetric");
  }
  Eigen::LLT<Eigen::MatrixXd> llt(covariance);
  if (llt.info() != Eigen::Success) return fail("prior covariance is not positive definite");
  return true;
}

std::string_view ToString(UpdateStatus status) {
  switch (status) {
    case UpdateStatus::kAccepted:
      return "accepted";
    case UpdateStatus::kRejectedGate:
      return "gated";
    case UpdateStatus::kRejectedNonFinite:
      return "non-finite";
    case UpdateStatus::kRejectedDegenerate:
      return "degenerate";
  }
  return "unknown";
}

RecursiveEstimator::RecursiveEstimator(const RecursivePrior& prior,
                                       const RecursiveEstimatorOptions& options)
    : options_(options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("recursive estimator options: " + why);
  if (!prior.IsValid(&why)) throw InputError("recursive estimator: " + why);
  const int k = prior.model.num_channels();
  const int n = NumParameters(k);
  Eigen::VectorXd q(n);
  const double shape = options.shape_random_walk_per_sqrt_s;
  const double bias = options.bias_random_walk_nT_per_sqrt_s;
  const double s = options.s_random_walk_per_sqrt_s;
  q.head<6>().setConstant(shape * shape);
  q.segment<3>(6).setConstant(bias * bias);
  q.tail(3 * k).setConstant(s * s);
  core_ = MakeCore(prior.model.Pack(), prior.covariance, q);
}

RecursiveEstimator::~RecursiveEstimator() = default;
RecursiveEstimator::RecursiveEstimator(const RecursiveEstimator& other)
    : options_(other.options_), summary_(other.summary_), core_(other.core_->Clone()) {}
RecursiveEstimator& RecursiveEstimator::operator=(const RecursiveEstimator& other) {
  if (this != &other) {
    options_ = other.options_;
    summary_ = other.summary_;
    core_ = other.core_->Clone();
  }
  return *this;
}
RecursiveEstimator::RecursiveEstimator(RecursiveEstimator&&) noexcept = default;
RecursiveEstimator& RecursiveEstimator::operator=(RecursiveEstimator&&) noexcept = default;

UpdateResult RecursiveEstimator::Update(const double* raw_nT, const double* u, double reference_nT,
                                        double dt_s) {
  ++summary_.num_samples;
  const int k = core_->NumChannels();
  bool finite = std::isfinite(raw_nT[0]) && std::isfinite(raw_nT[1]) && std::isfinite(raw_nT[2]) &&
                std::isfinite(reference_nT) && reference_nT > 0;
  for (int i = 0; i < k && finite; ++i) finite = std::isfinite(u[i]);
  if (!finite) {
    ++summary_.num_non_finite;
    UpdateResult r;
    r.status = UpdateStatus::kRejectedNonFinite;
    return r;
  }
  if (!(dt_s >= 0) || !std::isfinite(dt_s)) dt_s = options_.default_sample_interval_s;
  const NoiseModel noise{options_.sensor_noise_nT * options_.sensor_noise_nT,
                         options_.reference_noise_nT * options_.reference_noise_nT,
                         options_.innovation_gate_sigma, options_.iterations};
  const UpdateResult r = core_->Update(raw_nT, u, reference_nT, dt_s, noise);
  switch (r.status) {
    case UpdateStatus::kAccepted: {
      ++summary_.num_accepted;
      const double z = r.innovation_nT / r.innovation_sigma_nT;
      summary_.mean_nis += (z * z - summary_.mean_nis) / static_cast<double>(summary_.num_accepted);
      break;
    }
    case UpdateStatus::kRejectedGate:
      ++summary_.num_gated;
      break;
    case UpdateStatus::kRejectedNonFinite:
      ++summary_.num_non_finite;
      break;
    case UpdateStatus::kRejectedDegenerate:
      ++summary_.num_degenerate;
      break;
  }
  return r;
}

int RecursiveEstimator::num_channels() const { return core_->NumChannels(); }
int RecursiveEstimator::num_parameters() const { return NumParameters(num_channels()); }
SensorModel RecursiveEstimator::model() const { return SensorModel::Unpack(core_->State()); }
Eigen::VectorXd RecursiveEstimator::state() const { return core_->State(); }
Eigen::MatrixXd RecursiveEstimator::covariance() const { return core_->Covariance(); }
Eigen::VectorXd RecursiveEstimator::sigma() const {
  return core_->Covariance().diagonal().cwiseMax(0.0).cwiseSqrt();
}

Eigen::VectorXd RecursiveEstimator::MeasurementJacobian(const Eigen::VectorXd& x,
                                                        const Eigen::Vector3d& raw_nT,
                                                        const Eigen::VectorXd& u, double* h_nT) {
  if (x.size() < 9 || (x.size() - 9) % 3 != 0 || u.size() != (x.size() - 9) / 3) {
    throw InputError("state of 9 + 3K values and K channel values expected");
  }
  Eigen::VectorXd jac(x.size());
  double h = 0, g2 = 0;
  if (!MagnitudeAndJacobian(x.data(), raw_nT.data(), u.data(), static_cast<int>(u.size()),
                            jac.data(), &h, &g2)) {
    throw InputError("calibrated field has zero length at this state");
  }
  if (h_nT) *h_nT = h;
  return jac;
}

}  // namespace magcal
