#pragma once
// The "alignment" object of a calibration level (attitude-aided vector calibration): written
// only when the alignment was estimated, read when present. Internal to magcal_workflow.
#include <nlohmann/json.hpp>
#include <string>

#include "magcal/estimation/calibrate.h"

namespace magcal::workflow::detail {

/// {"rotation_vector_rad", "rotation_sigma_rad", "rotation_vector_deg", "sensor_from_body",
///  "reference_frame", "attitude_convention", "vector_rmse_nT", "vector_rmse_start_nT",
///  "convention"}.
nlohmann::ordered_json AlignmentToJson(const Alignment& alignment);
/// The inverse; throws InputError naming `path` (e.g. "levels[0].alignment") and `source`.
Alignment AlignmentFromJson(const nlohmann::ordered_json& j, const std::string& path,
                            const std::string& source);

}  // namespace magcal::workflow::detail
