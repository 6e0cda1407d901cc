#pragma once
// Progress of long work (reading a large file, applying a calibration to a stream), reported
// through a callback so that the library never prints: a command line shows it on a terminal,
// the Python module hands it to a Python function.

#include <cstddef>
#include <functional>
#include <string>

namespace magcal {

/// One progress report. Plain struct.
struct Progress {
  std::string phase;       ///< what is being done, e.g. "reading data.csv"
  std::size_t done = 0;    ///< units done so far
  std::size_t total = 0;   ///< units in all; 0 if unknown (a pipe)
  const char* unit = "bytes";  ///< "bytes" or "samples"
  bool finished = false;   ///< the last report of this phase
};

/// Called from the thread doing the work, a few times per second at most is up to the caller;
/// the library calls it after each block of work (e.g. every 4 MiB read). Must not throw.
using ProgressCallback = std::function<void(const Progress&)>;

}  // namespace magcal
