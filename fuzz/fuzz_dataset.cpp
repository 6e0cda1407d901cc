// The dataset loader with a telemetry merge: the input is split at the first 0xFF byte into a
// data CSV and a telemetry CSV; both are loaded as `calibrate --aux i_a --telemetry` would, with
// a reference column when the data has one.
#include <cstring>

#include "fuzz_util.h"
#include "magcal/workflow/dataset/dataset_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const magcal::fuzz::ScratchFile data_file("data.csv"), telemetry_file("tm.csv");
  const std::string_view text = magcal::fuzz::AsText(data, size);
  const std::size_t cut = text.find('\xff');
  data_file.Write(text.substr(0, cut));
  const bool merge = cut != std::string_view::npos;
  if (merge) telemetry_file.Write(text.substr(cut + 1));
  magcal::workflow::DatasetOptions o;
  o.compute_checksum = true;
  o.aux_columns = {"i_a"};
  if (merge) o.telemetry_file = telemetry_file.path();
  o.reference = magcal::workflow::ReferenceSource::kColumn;
  o.ref_column = "bref_nT";
  magcal::fuzz::Refusable([&] { magcal::workflow::LoadDataset(data_file.path(), o); });
  o.aux_columns.clear();
  o.telemetry_file.clear();
  o.reference = magcal::workflow::ReferenceSource::kConstant;
  o.ref_constant_nT = 48500.0;
  magcal::fuzz::Refusable([&] { magcal::workflow::LoadDataset(data_file.path(), o); });
  return 0;
}
