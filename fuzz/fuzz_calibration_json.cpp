// The calibration file reader: JSON text -> CalibrationFile (every command that takes one).
#include "fuzz_util.h"
#include "magcal/io/calibration_json.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  magcal::fuzz::Refusable([&] {
    const magcal::io::CalibrationFile f =
        magcal::io::CalibrationFromJsonText(magcal::fuzz::AsText(data, size), "fuzz.json");
    // What is accepted must write back and read again.
    magcal::io::CalibrationFromJsonText(magcal::io::CalibrationToJsonText(f), "again.json");
  });
  return 0;
}
