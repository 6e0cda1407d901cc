// Coefficient files (IGRF text, SHC, WMM .COF): the first byte picks the parser (or format
// detection), the rest is the file; an accepted model is evaluated once.
#include "fuzz_util.h"
#include "magcal/field/magnetic_model.h"
#include "magcal/field/model_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  using magcal::field::ModelFileFormat;
  const ModelFileFormat formats[] = {ModelFileFormat::kAuto, ModelFileFormat::kIgrfText,
                                     ModelFileFormat::kShc, ModelFileFormat::kWmmCof};
  const ModelFileFormat format = formats[data[0] % 4];
  magcal::fuzz::Refusable([&] {
    const magcal::field::MagneticModel m = magcal::field::MagneticModel::FromText(
        magcal::fuzz::AsText(data + 1, size - 1), "fuzz.cof", format);
    const double year = m.data().epochs_year.front();
    magcal::fuzz::Refusable([&] { m.FieldEcef(year, Eigen::Vector3d(6000.0, 1000.0, 2000.0)); });
  });
  return 0;
}
