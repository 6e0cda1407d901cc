#pragma once
// Guards for output files: a command never writes over one of its own inputs, never writes two
// outputs to one file, and commits several outputs all or nothing.

#include <string>
#include <vector>

namespace magcal::io {

class AtomicOutputFile;

/// Throws InputError if an output is one of the inputs (the same file by device and inode, so
/// links, "./x" and "../dir/x" are caught), or two outputs are the same file (by inode if it
/// exists, else by the absolute, normalised path). "-" (stdout/stdin), empty names and outputs
/// that are not regular files (/dev/null, a FIFO) are not compared. `inputs` may name files that
/// do not exist.
void CheckOutputPaths(const std::vector<std::string>& outputs,
                      const std::vector<std::string>& inputs);

/// Commits every file or none: each is flushed and closed first (where a full disk shows), and
/// only when all succeeded are they renamed into place. On failure all are abandoned and the
/// InputError of the first failure is thrown. Null entries are skipped.
void CommitAll(const std::vector<AtomicOutputFile*>& files);

}  // namespace magcal::io
