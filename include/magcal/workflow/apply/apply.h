#pragma once
// Applying a calibration to a CSV stream, row by row in constant memory: every input column is
// kept and bx_cal_nT, by_cal_nT, bz_cal_nT, b_cal_nT (the calibrated field and its magnitude, nT)
// are appended (bx_cal_xunit, ... for a calibration against an unknown constant |B|, whose scale
// is the raw x axis's). Any number of channels; a level without S needs none.

#include <cstddef>
#include <string>
#include <vector>

#include "magcal/core/progress.h"
#include "magcal/io/atomic_file.h"
#include "magcal/io/csv_reader.h"
#include "magcal/workflow/file/calibration_file.h"

namespace magcal::workflow {

struct ApplyOptions {
  /// Model level to apply: "" = the file's selected level, else bias, bias-scale, constant, full.
  std::string level;
  /// Field columns x,y,z; empty = detect (as DatasetOptions).
  std::vector<std::string> field_columns;
  /// Field unit; "" = the columns' unit suffix, else the unit recorded in the calibration.
  std::string units;
  double counts_scale_nT = 0.0;
  /// The CSV columns holding the calibration's channels, in its order; empty = its names.
  std::vector<std::string> aux_columns;
  /// Telemetry CSV for channels the data file lacks (merged by time, never extrapolated; rows
  /// without telemetry are dropped and counted). It is held in memory; the data is streamed.
  std::string telemetry_file;
  std::string time_column;
  std::string telemetry_time_column;
  /// Unit of numeric times ("" = from the column names) and UTC of time zero ("" = none), for
  /// the telemetry merge (both files).
  std::string time_units;
  std::string time_offset;
  double max_gap_s = 0.0;  ///< 0 = 3 × the median telemetry spacing
  /// Digits after the point of the calibrated values (nT).
  int decimals = 3;
  /// Refuse a median raw |B| of the first 1000 rows outside the plausible range (units.h), as
  /// the data-set loader does; the output is then abandoned.
  bool check_units = true;
  /// Threads correcting the rows: 0 = every hardware thread; 1 = row by row on the calling
  /// thread. With more, the input is read in blocks of whole lines (CsvReader::ReadLineBlocks,
  /// the reader's buffer_bytes each; the next block is read while one is corrected), each cut
  /// into chunks of about chunk_bytes corrected in parallel and written in input order: the
  /// same bytes, and the same first error, as row by row. Memory: two read blocks and about one
  /// block of output.
  int threads = 0;
  /// Bytes of input per chunk of the parallel path (512 KiB).
  std::size_t chunk_bytes = std::size_t{512} << 10;
  /// Progress, if set: bytes of the input done (phase "applying to SOURCE", total =
  /// CsvReader::input_size), after each block (each 64 KiB of output row by row).
  ProgressCallback progress;

  bool IsValid(std::string* why = nullptr) const;
};

struct ApplySummary {
  std::size_t rows_in = 0;
  std::size_t rows_out = 0;
  std::size_t rows_dropped = 0;       ///< rows without telemetry
  std::vector<std::string> warnings;  ///< for stderr
};

/// Streams `in` to `out` (which the caller commits). Throws InputError for bad input.
ApplySummary ApplyCalibration(const CalibrationFile& calibration, io::CsvReader& in,
                              io::AtomicOutputFile& out, const ApplyOptions& options = {});

}  // namespace magcal::workflow
