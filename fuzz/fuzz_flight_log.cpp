// Flight logs (PX4 ULog, ArduPilot DataFlash): bytes -> topics, parameters and messages.
#include <span>

#include "fuzz_util.h"
#include "magcal/io/flight_log.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  magcal::fuzz::Refusable(
      [&] { magcal::io::ParseFlightLog(std::span<const std::uint8_t>(data, size), "fuzz.log"); });
  return 0;
}
