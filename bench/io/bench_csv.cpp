// CSV ingest throughput (MB/s of file bytes): the streaming reader parsing every numeric cell,
// the full data-set loader, and `apply`'s row-at-a-time path. Input: a RAX-like CSV written by
// the simulator's CSV writer (22 columns, ~250 bytes a row), repeated to ~50 MB in a temp file.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "magcal/io/atomic_file.h"
#include "magcal/io/csv_reader.h"
#include "magcal/sim/simulator.h"
#include "magcal/workflow/apply/apply.h"
#include "magcal/workflow/dataset/dataset_reader.h"
#include "magcal/workflow/file/calibration_file.h"
#include "magcal/workflow/simulate/simulated_csv.h"

namespace {

namespace fs = std::filesystem;

struct Fixture {
  std::string dir, csv;
  std::size_t bytes = 0;
  std::vector<std::string> channels;
  magcal::SensorModel truth;

  Fixture() {
    std::string templ = (fs::temp_directory_path() / "magcal_bench_io_XXXXXX").string();
    dir = ::mkdtemp(templ.data());
    magcal::sim::PassConfig c;
    c.duration_s = 20000;
    const magcal::sim::SimulatedPass pass = magcal::sim::SimulatePass(c);
    channels = pass.data.aux_names;
    truth = pass.truth;
    const std::string one = dir + "/one.csv";
    {
      magcal::io::AtomicOutputFile out(one);
      magcal::workflow::WriteSimulatedCsv(pass, out);
      out.Commit();
    }
    // Repeat the rows to ~50 MB so the figure is not a cache effect.
    std::FILE* in = std::fopen(one.c_str(), "rb");
    std::string text;
    char buf[1 << 16];
    std::size_t got;
    while ((got = std::fread(buf, 1, sizeof buf, in)) > 0) text.append(buf, got);
    std::fclose(in);
    const std::string header = text.substr(0, text.find('\n') + 1);
    const std::string rows = text.substr(header.size());
    csv = dir + "/big.csv";
    std::FILE* out = std::fopen(csv.c_str(), "wb");
    std::fwrite(header.data(), 1, header.size(), out);
    bytes = header.size();
    while (bytes < (50u << 20)) {
      std::fwrite(rows.data(), 1, rows.size(), out);
      bytes += rows.size();
    }
    std::fclose(out);
  }
  ~Fixture() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

Fixture& Data() {
  static Fixture f;
  return f;
}

// Every cell parsed as a number (the time_utc column as ISO 8601).
void BM_CsvReaderAllCells(benchmark::State& state) {
  Fixture& f = Data();
  for (auto _ : state) {
    magcal::io::CsvReader r(f.csv);
    double sum = 0;
    const int n = static_cast<int>(r.num_columns());
    while (r.Next()) {
      sum += r.TimeSeconds(0);
      for (int c = 1; c < n; ++c) sum += r.Number(c);
    }
    benchmark::DoNotOptimize(sum);
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * f.bytes));
}
BENCHMARK(BM_CsvReaderAllCells)->Unit(benchmark::kMillisecond);

// The calibration's read: field, four currents, reference, Unix time (8 of 22 columns).
void BM_LoadDataset(benchmark::State& state) {
  Fixture& f = Data();
  magcal::workflow::DatasetOptions o;
  o.aux_columns = f.channels;
  o.reference = magcal::workflow::ReferenceSource::kColumn;
  o.ref_column = "bref_nT";
  o.compute_checksum = false;
  for (auto _ : state) {
    const magcal::workflow::LoadedDataset d = magcal::workflow::LoadDataset(f.csv, o);
    benchmark::DoNotOptimize(d.data.raw_nT.data());
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * f.bytes));
}
BENCHMARK(BM_LoadDataset)->Unit(benchmark::kMillisecond);

// Line splitting and field views only (no number parsing): the reader's floor.
void BM_CsvReaderSplitOnly(benchmark::State& state) {
  Fixture& f = Data();
  for (auto _ : state) {
    magcal::io::CsvReader r(f.csv);
    std::size_t n = 0;
    while (r.Next()) n += r.field(3).size();
    benchmark::DoNotOptimize(n);
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * f.bytes));
}
BENCHMARK(BM_CsvReaderSplitOnly)->Unit(benchmark::kMillisecond);

// apply: read, correct, write every row (output to /dev/null).
void BM_Apply(benchmark::State& state) {
  Fixture& f = Data();
  const magcal::workflow::CalibrationFile cal =
      magcal::workflow::MakeTruthFile(f.truth, f.channels, {});
  for (auto _ : state) {
    magcal::io::CsvReader in(f.csv);
    magcal::io::AtomicOutputFile out(f.dir + "/applied.csv");
    const auto s = magcal::workflow::ApplyCalibration(cal, in, out);
    out.Commit();
    benchmark::DoNotOptimize(s.rows_out);
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * f.bytes));
}
BENCHMARK(BM_Apply)->Unit(benchmark::kMillisecond);

}  // namespace
