#pragma once
// A calibration data set from a flight log (PX4 ULog, ArduPilot DataFlash): the magnetometer of
// one topic instance (raw by default), telemetry channels from other topics merged by time as
// CSV telemetry is, and, for a geomagnetic model, the GNSS position and UTC time the log holds.
// docs/logs.md lists what is read, topic by topic and field by field.

#include <string>
#include <vector>

#include "magcal/io/flight_log.h"
#include "magcal/workflow/dataset/dataset_reader.h"

namespace magcal::workflow {

/// LoadDataset for a flight log (LoadDataset calls it when the file is one). Reads
/// options.log_topic / log_instance (default PX4 sensor_mag, ArduPilot MAG, instance 0), the
/// aux_columns as "topic.field" / "topic[instance].field" or "battery_current", and with a model
/// reference the GNSS fixes (3D fix only) for position and UTC. Throws InputError naming the log
/// and topic for a missing topic, instance, field or GNSS time, or options that do not apply to
/// a log (--telemetry, --time-column, --position-columns, --tle with a log is allowed).
LoadedDataset LoadLogDataset(const std::string& path, const DatasetOptions& options);

/// One autopilot parameter: the value a log says is in use beside a newly exported one.
struct ParameterComparison {
  std::string name;
  double exported = 0.0;
  bool in_log = false;  ///< the log holds the parameter
  double in_use = 0.0;  ///< its value at the start of the log (if in_log)
};

/// The parameters of an exported PX4 (QGroundControl "1\t1\tNAME\tVALUE\tTYPE") or ArduPilot
/// ("NAME,VALUE") parameter file beside the values `log` holds for them.
std::vector<ParameterComparison> CompareWithLog(const std::string& exported_text,
                                                const io::FlightLog& log);

/// PX4: the CAL_MAG<n> slot whose CAL_MAG<n>_ID equals the device_id of the sensor_mag instance
/// a calibration was fitted on (`field_column` as recorded, e.g. "sensor_mag[1].x"), or -1 if
/// the log does not say. PX4 matches calibrations to sensors by this id, not by instance.
int Px4CalibrationSlot(const io::FlightLog& log, const std::string& field_column);

}  // namespace magcal::workflow
