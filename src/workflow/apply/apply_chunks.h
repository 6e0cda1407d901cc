#pragma once
// The chunked path of `magcal apply`: the input read in blocks of whole lines (the next block
// read while this one is corrected), each block cut at line ends into chunks corrected on
// several threads, the chunks' output written in input order as soon as each is done. Memory:
// two read blocks and one block's output, whatever the length of the input. Internal to
// magcal_workflow.

#include <cstddef>

#include "apply/apply_row.h"
#include "magcal/core/progress.h"
#include "magcal/io/atomic_file.h"
#include "magcal/io/csv_reader.h"

namespace magcal::workflow::detail {

/// How the chunked path splits the work.
struct ChunkSettings {
  int threads = 2;                                   ///< threads correcting chunks (>= 1)
  std::size_t chunk_bytes = std::size_t{512} << 10;  ///< a block is cut into chunks of about this
  ProgressCallback progress;                         ///< called after each block, if set
};

/// Corrects every remaining row of `in` under `plan` and writes the lines to `out` in input
/// order, with the bytes and the errors (the first in file order, naming file, line, column)
/// of the row-by-row path: the unit check on the first kCheckRows rows is made in file order
/// too. Returns the counts of all rows; `first_mags` holds the magnitudes of fewer than
/// kCheckRows rows not checked yet (the caller checks them at the end).
RowState ApplyInChunks(const ApplyPlan& plan, io::CsvReader& in, io::AtomicOutputFile& out,
                       const ChunkSettings& settings);

}  // namespace magcal::workflow::detail
