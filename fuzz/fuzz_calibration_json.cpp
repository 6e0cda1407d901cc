// The calibration file reader: JSON text -> CalibrationFile (every command that takes one).
#include "fuzz_util.h"
#include "magcal/workflow/file/calibration_json.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  magcal::fuzz::Refusable([&] {
    const magcal::workflow::CalibrationFile f =
        magcal::workflow::CalibrationFromJsonText(magcal::fuzz::AsText(data, size), "fuzz.json");
    // What is accepted must write back and read again.
    magcal::workflow::CalibrationFromJsonText(magcal::workflow::CalibrationToJsonText(f),
                                              "again.json");
  });
  return 0;
}
