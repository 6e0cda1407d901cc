#pragma once
// The fit as sums over chunks of samples: one chunk, the chunks of a file larger than memory, or
// partitions spread over machines give the same result as Calibrate() on the concatenated data.
//
// Calibrate() needs six passes over the data, each one a request answered by every chunk and
// reduced with operator+= (associative; the order of the reduction does not matter beyond
// rounding):
//   kData            sample counts, Σ|raw| and the channel moments (mean and centred co-moment,
//                    merged with Chan, Golub & LeVeque's pairwise update), checked inputs;
//   kStartSample     the rows of the closed-form start's deterministic subsample (every
//                    stride-th selected sample, global index): at most
//                    max(kClosedFormMaxSamples, kClosedFormSamplesPerUnknown × unknowns) rows;
//   kResidualSample  the residuals at x on the robust-σ subsample (every stride-th global sample,
//                    at most ≈ 20 000 values): the robust σ is a median, not a sum, so the
//                    distributed rule gathers the same bounded subsample the in-memory rule uses
//                    and takes its median centrally (exactly the in-memory value);
//   kNormal / kCost  ½Σρ(r²), JᵀWJ, JᵀWr, Σρ', Σρ'r² and counts at x (Gauss–Newton with IRLS
//                    weights W = ρ'(r²)), with or without the Jacobian;
//   kFinal           residual sums of squares, outliers (global indices), the direction coverage
//                    cells and scatter on the coverage subsample.
// Every pass is bounded in size by p², K² or the subsample sizes above, never by N.
//
// Calibrate() itself runs through this API on one chunk, so the chunked fit is the in-memory fit.

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "magcal/core/dataset.h"
#include "magcal/estimation/calibrate.h"

namespace magcal {

/// The passes over the data a fit makes (see the file comment).
enum class SumPass { kData = 0, kStartSample, kResidualSample, kNormal, kCost, kFinal };

/// What one pass asks every chunk for. Plain data; ToVector/FromVector serialise it to a flat
/// array of doubles (for pickling or sending to another process).
struct SumRequest {
  SumPass pass = SumPass::kData;
  ModelLevel level = ModelLevel::kFull;
  ReferenceMode reference = ReferenceMode::kGiven;
  LossFunction loss = LossFunction::kSquared;
  double loss_scale_nT = 1.0;  ///< s of the robust loss (nT), kNormal/kCost
  int num_channels = 0;        ///< K
  /// Extended parameter vector [SensorModel::Pack() (9 + 3K), R (nT)]; R is the unknown
  /// constant reference magnitude (kUnknownConstant), ignored otherwise.
  Eigen::VectorXd x;
  /// Free parameters (kNormal): indices into x, in the order of the rows of JᵀWJ.
  std::vector<int> free;
  Eigen::Index total_samples = 0;  ///< N of the whole data set (from the kData pass)
  /// Subsample stride: kStartSample counts selected samples, kResidualSample and the coverage of
  /// kFinal count global sample indices.
  Eigen::Index stride = 1;
  double outlier_limit_nT = 0.0;  ///< kFinal: |r| beyond this is an outlier (0: none)
  double mean_raw_norm_nT = 0.0;  ///< kFinal: mean |raw| (the "before" residual, unknown R)
  /// Hold-out selection: 0 uses every sample, else blocks of this many consecutive (global)
  /// samples, of which those with block index % 2 == parity are used.
  Eigen::Index block_length = 0;
  int parity = 0;
  /// FitOptions::noise_variance_nT2: every chunk's reference R is read as NoisyMagnitude(R, σ²)
  /// (AccumulateChunk); 0 = as given.
  double noise_variance_nT2 = 0.0;

  Eigen::VectorXd ToVector() const;
  static SumRequest FromVector(const Eigen::Ref<const Eigen::VectorXd>& v);
};

/// The sums one chunk (or a reduction of chunks) returns for a request. Only the fields of the
/// request's pass are filled.
struct PartialSums {
  SumPass pass = SumPass::kData;
  int num_channels = 0;
  Eigen::Index count = 0;  ///< samples used (kData: selected; kNormal/kCost: finite residuals)
  bool finite = true;      ///< kNormal/kCost: false if a selected residual was not finite

  // kData
  Eigen::Index total = 0;            ///< samples in the chunk(s), selected or not
  double sum_raw_norm_nT = 0.0;      ///< Σ|raw| over the selected samples (nT)
  Eigen::VectorXd channel_mean;      ///< K, mean of each channel over the selected samples (unit)
  Eigen::MatrixXd channel_comoment;  ///< K×K, Σ(u − ū)(u − ū)ᵀ (unit²)

  // kStartSample (rows sorted by global index once reduced)
  std::vector<Eigen::Index> sample_index;  ///< global indices
  Eigen::Matrix3Xd sample_raw_nT = Eigen::Matrix3Xd(3, 0);
  Eigen::MatrixXd sample_aux;     ///< K × rows
  Eigen::VectorXd sample_ref_nT;  ///< rows (empty: unknown reference)

  // kResidualSample: residuals (nT) at x on the robust-σ subsample, any order
  std::vector<double> residuals_nT;

  // kNormal / kCost
  Eigen::MatrixXd jtj;           ///< p×p, both triangles
  Eigen::VectorXd jtr;           ///< p
  double cost = 0.0;             ///< ½Σρ(r²) (nT²)
  double sum_weight = 0.0;       ///< Σρ'
  double sum_weighted_r2 = 0.0;  ///< Σρ'r² (nT²)

  // kFinal
  /// ref_ss: ΣR² over the selected samples, in kData too (the plausibility checks' RMS |B|).
  double ss_all = 0.0, ss_inliers = 0.0, ss_before = 0.0, ref_ss = 0.0;  ///< nT²
  Eigen::Index num_inliers = 0;
  std::vector<Eigen::Index> outliers;  ///< global indices
  /// Direction coverage: 72 cell counts, then Σn (3), Σnnᵀ (9, column-major), count.
  Eigen::VectorXd coverage;

  /// Adds `other` (same pass and K). Throws InputError if they disagree.
  PartialSums& operator+=(const PartialSums& other);
  Eigen::VectorXd ToVector() const;
  static PartialSums FromVector(const Eigen::Ref<const Eigen::VectorXd>& v);
};

/// The sums of one chunk of a data set for `request`. `offset` is the global index of the
/// chunk's first sample (chunks are numbered in the order of the concatenated data). Throws
/// InputError (naming chunk.source) for a chunk that fails Dataset::Validate, lacks a
/// reference magnitude that the request needs, or has the wrong number of channels.
PartialSums AccumulateChunk(const DatasetView& chunk, Eigen::Index offset,
                            const SumRequest& request, int num_threads = 1);

/// Returns the sums over all the data for a request (e.g. a map over chunks and a reduction).
using SumFunction = std::function<PartialSums(const SumRequest&)>;

/// The fit Calibrate() makes, driven by `sums` instead of an in-memory data set: same options,
/// same result, to rounding. `channel_names` are the K channel names; the data's source name
/// is not known here, so InputErrors come from the chunks. The summary's time covers the
/// passes.
FitResult CalibrateFromSums(const SumFunction& sums, const std::vector<std::string>& channel_names,
                            const FitOptions& options = {});

/// CompareModelLevels() driven by `sums`: every level up to options.level, in order, each with
/// its hold-out RMSE (two more fits per level on alternating blocks and a pass on the others),
/// the same results as CompareModelLevels on the concatenated data, to rounding.
std::vector<FitResult> CompareModelLevelsFromSums(const SumFunction& sums,
                                                  const std::vector<std::string>& channel_names,
                                                  const FitOptions& options = {});

/// Levenberg–Marquardt on a callable: `normal(x)` returns JᵀWJ, JᵀWr and the cost over the free
/// parameters `free` of the extended vector x (a kNormal pass). The driver Calibrate() uses.
/// x0 holds at least 9 + 3K + 1 values; further entries (e.g. the alignment rotation of the
/// vector fit, vector_calibration.h) are free or held like the others and never checked.
/// Throws InputError for invalid options and std::invalid_argument (a bug of the caller) for an
/// x0 shorter than 9 + 3K + 1.
struct LmResult {
  Eigen::VectorXd x;   ///< extended vector at the solution
  PartialSums normal;  ///< kNormal sums at the solution
  FitSummary summary;
  int reflected_steps = 0;  ///< trial steps rejected as non-admissible
};
LmResult MinimizeLevenbergMarquardt(
    const std::function<PartialSums(const Eigen::VectorXd&)>& normal, const Eigen::VectorXd& x0,
    const std::vector<int>& free, int num_channels, bool unknown_reference,
    const FitOptions& options);

}  // namespace magcal
