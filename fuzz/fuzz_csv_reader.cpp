// The CSV reader: header, quoting, every row, and each column as a number.
#include "fuzz_util.h"
#include "magcal/io/csv_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const magcal::fuzz::ScratchFile file("data.csv");
  const std::string& path = file.Write(magcal::fuzz::AsText(data, size));
  magcal::fuzz::Refusable([&] {
    magcal::io::CsvReader csv(path);
    while (csv.Next()) {
      for (int c = 0; c < static_cast<int>(csv.num_columns()); ++c) {
        magcal::fuzz::Refusable([&] { csv.Number(c); });
        magcal::fuzz::Refusable([&] { csv.TimeSeconds(c); });
      }
    }
  });
  return 0;
}
