#pragma once
// Which parameters a fit estimates and the values of those it holds: the level, the held groups,
// the single fixed parameters, the prior calibration and the model terms. Internal to
// magcal_estimation.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "magcal/core/dataset.h"
#include "magcal/estimation/calibrate.h"
#include "normal_equations.h"
#include "terms.h"

namespace magcal::estimation_detail {

/// Free parameters of a level, as indices into [packed model, R] (the extended vector before holds
/// and fixes): a is held at 1 with an unknown reference, whose R is then the last free entry.
std::vector<int> LevelParameters(ModelLevel level, int k, bool unknown_reference);

/// The parameter set of one fit.
struct ParameterPlan {
  ExtLayout layout;
  std::vector<int> free;               ///< free indices into the extended vector, ascending
  Eigen::VectorXd held_values;         ///< extended vector: the value of every parameter not free
  std::vector<std::string> ext_names;  ///< names of the extended vector's entries
  TermSetup terms;
  bool IsFree(int j) const;
};

/// Names of the extended vector: SensorModel::ParameterNames, "reference_nT", "tau_s",
/// "k_x_per_degC", "k_y_per_degC", "k_z_per_degC".
std::vector<std::string> ExtendedNames(const std::vector<std::string>& channel_names);

/// The plan for `options` on `data` over the selected samples (θ₀ is the selection's mean when
/// not given). Throws InputError naming the problem for an unknown fixed name, a prior with the
/// wrong channel count, a temperature channel the data do not have, a time shift on data
/// without strictly increasing times, or nothing left to fit (every parameter held).
ParameterPlan MakePlan(const DatasetView& data, const FitOptions& options,
                       const SampleSelection& selection);

/// Overwrites every non-free entry of `ext` with the plan's held value.
void ApplyHeld(const ParameterPlan& plan, Eigen::VectorXd* ext);

/// Index of channel `name` in `data`, or −1.
int ChannelIndex(const DatasetView& data, const std::string& name);

}  // namespace magcal::estimation_detail
