// The simulator settings reader (simulate --config): JSON text -> PassConfig.
#include "fuzz_util.h"
#include "magcal/workflow/simulate/pass_config_json.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  magcal::fuzz::Refusable([&] {
    const magcal::sim::PassConfig c = magcal::workflow::PassConfigFromJsonText(
        magcal::fuzz::AsText(data, size), "fuzz.json", magcal::sim::PassConfig{});
    if (c.IsValid()) {
      magcal::workflow::PassConfigFromJsonText(magcal::workflow::PassConfigToJsonText(c),
                                               "again.json", magcal::sim::PassConfig{});
    }
  });
  return 0;
}
