// Build-time helper of the C header test: writes, for the simulator's truth model,
//   <dir>/magcal_cal_test.h   the header `magcal export --format c-header` produces (library call)
//   <dir>/reference.txt       inputs (raw nT, channels) and magcal::Corrector's outputs, %.17g
// check_c_header.c (compiled as C99) then compares the header's function and the C API to them.
#include <cstdio>
#include <fstream>
#include <iostream>

#include "magcal/realtime/corrector.h"
#include "magcal/realtime/export.h"
#include "magcal/sim/simulator.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: gen_c_header_reference OUTPUT_DIR\n";
    return 2;
  }
  const std::string dir = argv[1];
  magcal::sim::PassConfig cfg;
  cfg.duration_s = 1000;
  const magcal::sim::SimulatedPass pass = magcal::sim::SimulatePass(cfg);
  magcal::ExportOptions options;
  options.symbol_prefix = "magcal_cal_test";
  options.source = "simulated pass (seed 1)";
  std::ofstream(dir + "/magcal_cal_test.h")
      << magcal::ExportCHeader(pass.truth, pass.data.aux_names, options);
  const magcal::Corrector corrector(pass.truth, pass.data.aux_names);
  std::FILE* f = std::fopen((dir + "/reference.txt").c_str(), "w");
  if (!f) return 1;
  const int k = pass.data.num_channels();
  std::fprintf(f, "%ld %d\n", static_cast<long>(pass.data.size()), k);
  for (Eigen::Index i = 0; i < pass.data.size(); ++i) {
    const double* raw = pass.data.raw_nT.data() + 3 * i;
    const double* u = pass.data.aux.data() + k * i;
    double out[3];
    corrector.Correct(raw, u, out);
    std::fprintf(f, "%.17g %.17g %.17g", raw[0], raw[1], raw[2]);
    for (int c = 0; c < k; ++c) std::fprintf(f, " %.17g", u[c]);
    std::fprintf(f, " %.17g %.17g %.17g\n", out[0], out[1], out[2]);
  }
  return std::fclose(f) == 0 ? 0 : 1;
}
