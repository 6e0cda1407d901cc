#pragma once
// The report's figures for the model terms beyond the sensor model: the residual against the
// temperature channel, the profile of the time shift τ, and the parameters of a binned fit over
// time with their 1σ. Each returns nullopt when its term is absent (see report.h).

#include <optional>
#include <string>
#include <vector>

#include "magcal/report/analysis.h"
#include "magcal/report/figure.h"
#include "magcal/report/figures.h"

namespace magcal::report {

/// The temperature channel a report shows: the selected level's temperature-scale channel, else
/// the first calibration channel whose name contains "temp" or "degc" (any case); "" for none.
std::string ReportTemperatureChannel(const ReportInput& input);

/// The selected level's magnitude residual (nT) on the first data set with the temperature
/// scale applied, |A·D⁻¹·(raw − bias − S·u)| − R, D = I + diag(k)(θ − θ₀) (the time shift is
/// not applied). Without k it equals the analysis's residual.
Eigen::VectorXd TemperatureCorrectedResiduals(const ReportInput& input,
                                              const ReportAnalysis& analysis);

/// (7) The selected level's residual (nT) against the temperature channel (°C): the samples and
/// their mean in 20 temperature bins; with an estimated k the residual without k beside it.
/// nullopt without a temperature channel (ReportTemperatureChannel).
std::optional<Figure> TemperatureResidualFigure(const ReportInput& input,
                                                const ReportAnalysis& analysis,
                                                FigureSize size = {});

/// (8) The time-shift profile of the selected level (RMS magnitude residual of the closed-form
/// start at each grid τ, nT, against τ, s) with the estimate τ̂ and its ±1σ band. nullopt when
/// the level has no profile.
std::optional<Figure> TimeShiftProfileFigure(const ReportInput& input, FigureSize size = {});

/// The parameter groups of a binned calibration that have a figure (9): "bias", "scale",
/// "angles", "channels", in that order, those with a per-bin parameter.
std::vector<std::string> BinFigureGroups(const ReportInput& input);

/// (9) The per-bin parameters of `group` (BinFigureGroups) over time (bin centres; column bins
/// at their values) with ±1σ error bars, each about its mean over the bins (the mean in the
/// legend): biases (nT), scale factors (ppm), angles (µrad), S coefficients (nT per unit; at
/// most 12 series). nullopt when the group has no
/// per-bin parameter.
std::optional<Figure> BinParametersFigure(const ReportInput& input, const std::string& group,
                                          FigureSize size = {});

}  // namespace magcal::report
