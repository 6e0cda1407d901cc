// TLE files: text -> element sets, then SGP4 initialisation and one propagation of each.
#include <sstream>

#include "fuzz_util.h"
#include "magcal/orbit/sgp4.h"
#include "magcal/orbit/tle.h"
#include "magcal/orbit/track.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  magcal::fuzz::Refusable([&] {
    std::istringstream in{std::string(magcal::fuzz::AsText(data, size))};
    const std::vector<magcal::orbit::Tle> sets = magcal::orbit::ReadTleStream(in, "fuzz.tle");
    for (const magcal::orbit::Tle& t : sets) {
      const magcal::orbit::Sgp4 sgp4(t);
      if (sgp4.init_status() != magcal::orbit::Sgp4Status::kOk) continue;
      magcal::fuzz::Refusable([&] { magcal::orbit::TrackPointAt(sgp4, t.epoch_unix_s + 600.0); });
    }
  });
  return 0;
}
