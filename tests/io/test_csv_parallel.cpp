// ReadColumns (chunks of lines parsed on several threads) against the row-at-a-time reader, the
// SHA-256 computed on the read pass, FIFO input, and the documented limits.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "common/temp_dir.h"
#include "magcal/core/error.h"
#include "magcal/io/csv_reader.h"
#include "magcal/io/sha256.h"

namespace magcal::io {
namespace {

using magcal::testing::TempDir;

// The block memory: every size class (malloc, populated pages, 2 MiB-aligned huge-page
// ranges) gives writable memory of the size asked for, and frees it (ASan and the kernel check
// the rest: a short mapping or a bad munmap faults).
TEST(CsvBlockMemory, EverySizeClassIsWritableAndFreed) {
  constexpr std::size_t kMiB = std::size_t{1} << 20;
  for (const std::size_t bytes :
       {std::size_t{0}, std::size_t{1}, std::size_t{65535}, std::size_t{65536}, kMiB - 1, kMiB,
        2 * kMiB - 1, 2 * kMiB, 2 * kMiB + 1, 9 * kMiB + 123}) {
    char* p = static_cast<char*>(csv_detail::AllocatePages(bytes));
    ASSERT_NE(p, nullptr) << bytes;
    if (bytes >= kMiB) {  // on whole huge pages
      EXPECT_EQ(reinterpret_cast<std::uintptr_t>(p) % (2 * kMiB), 0u) << bytes;
    }
    for (std::size_t i = 0; i < bytes; i += 4096) p[i] = static_cast<char>(i);
    for (std::size_t i = 0; i < bytes; i += 4096) ASSERT_EQ(p[i], static_cast<char>(i)) << bytes;
    if (bytes > 0) p[bytes - 1] = 1;  // the last byte asked for is mapped
    csv_detail::FreePages(p, bytes);
  }
}

// A file that puts quoted fields (with delimiters, '#' and "" inside), comment lines, blank
// lines and CRLF line ends everywhere, so that chunk boundaries fall inside and next to them.
std::string MessyCsv(int rows) {
  std::string s = "# a comment before the header\r\nt, x ,label,y\n";
  for (int i = 0; i < rows; ++i) {
    if (i % 7 == 3) s += "# comment, with \"quotes\" and, delimiters\n";
    if (i % 11 == 5) s += "   \n";
    s += std::to_string(i) + ".5,";
    s += (i % 3 == 0) ? "\" " + std::to_string(-i) + "e-1 \"" : std::to_string(-i) + "e-1";
    s += ",\"a,b #" + std::to_string(i) + " \"\"q\"\"\",";
    s += std::to_string(i % 13) + (i % 5 == 0 ? "\r\n" : "\n");
  }
  return s;
}

struct Rows {
  std::vector<double> t, x, y;
  std::vector<std::size_t> lines;
};

Rows ReadSequentially(const std::string& path) {
  CsvReader r(path);
  Rows out;
  while (r.Next()) {
    out.t.push_back(r.TimeSeconds(0));
    out.x.push_back(r.Number(1) * 2.0);
    out.y.push_back(r.Number(3));
    out.lines.push_back(r.line());
  }
  return out;
}

Rows ReadInParallel(const std::string& path, const CsvOptions& o) {
  CsvReader r(path, o);
  const CsvColumns c =
      r.ReadColumns({{0, true, 1.0, false}, {1, false, 2.0, false}, {3, false, 1.0, false}});
  Rows out;
  EXPECT_EQ(c.width, 3u);
  for (const CsvBlock& b : c.blocks) {
    for (std::size_t i = 0; i < b.rows; ++i) {
      out.t.push_back(b.values[3 * i]);
      out.x.push_back(b.values[3 * i + 1]);
      out.y.push_back(b.values[3 * i + 2]);
      out.lines.push_back(b.lines[i]);
    }
  }
  EXPECT_EQ(out.t.size(), c.rows);
  return out;
}

TEST(CsvParallel, ChunksSplitAnywhereGiveTheRowsOfTheSequentialReader) {
  TempDir dir;
  const std::string path = dir.Write("m.csv", MessyCsv(1500));
  const Rows want = ReadSequentially(path);
  ASSERT_EQ(want.t.size(), 1500u);
  // Small blocks cut into many chunks: boundaries land in quoted fields, comments and CRLFs.
  for (std::size_t buffer : {97u, 1000u, 4096u, 1u << 20}) {
    for (int threads : {1, 2, 7}) {
      CsvOptions o;
      o.buffer_bytes = buffer;
      o.threads = threads;
      o.parallel_min_bytes = 0;
      const Rows got = ReadInParallel(path, o);
      ASSERT_EQ(got.t.size(), want.t.size()) << buffer << " " << threads;
      EXPECT_EQ(got.t, want.t);
      EXPECT_EQ(got.x, want.x);
      EXPECT_EQ(got.y, want.y);
      EXPECT_EQ(got.lines, want.lines);
    }
  }
}

// Random rows (fields of 0..40 characters so that boundaries fall everywhere in and across the
// 16-byte steps of the unquoted fast path, blanks, empty fields, the odd quoted field, rows with
// a field too many or too few, wanted columns ending anywhere): ReadColumns gives the row-at-a-time
// reader's values, or its error at the same line with the same message.
TEST(CsvParallel, RandomRowsReadAsTheRowAtATimeReaderReadsThem) {
  TempDir dir;
  std::mt19937 rng(7);
  auto pick = [&](int n) { return static_cast<int>(rng() % static_cast<unsigned>(n)); };
  for (int trial = 0; trial < 60; ++trial) {
    const int columns = 1 + pick(30);
    std::string text;
    for (int c = 0; c < columns; ++c) text += (c ? "," : "") + std::string("c") + std::to_string(c);
    text += "\n";
    const bool ragged = trial % 3 == 0;  // one row somewhere with a field too many or too few
    const int ragged_row = pick(200);
    for (int row = 0; row < 200; ++row) {
      int fields = columns;
      if (ragged && row == ragged_row) fields += pick(2) == 0 ? 1 : -1;
      for (int f = 0; f < fields; ++f) {
        if (f) text += ',';
        std::string cell = std::to_string(pick(100000)) + "." + std::string(pick(30), '7');
        if (pick(10) == 0) cell = " " + cell + "\t";
        if (pick(50) == 0) cell = "\"" + cell + "\"";
        text += cell;
      }
      text += pick(5) == 0 ? "\r\n" : "\n";
    }
    const std::string path = dir.Write("r" + std::to_string(trial) + ".csv", text);
    // At least one column; the last wanted one anywhere, so that the fast path's counting of
    // the fields after it (quotes and ragged rows among them) is read too.
    std::vector<CsvColumn> want;
    const int must = pick(columns);
    for (int c = 0; c < columns; ++c) {
      if ((pick(3) == 0 && c < must + pick(3)) || c == must) want.push_back({c, false, 1.0, false});
    }
    std::vector<double> seq;
    std::string seq_error;
    std::size_t seq_line = 0;
    try {
      CsvReader r(path);
      while (r.Next()) {
        for (const CsvColumn& c : want) seq.push_back(r.Number(c.column));
      }
    } catch (const InputError& e) {
      seq_error = e.what();
      seq_line = e.line();
    }
    CsvOptions o;
    o.buffer_bytes = 8000 + static_cast<std::size_t>(pick(20000));
    o.threads = 2;
    o.parallel_min_bytes = 0;
    try {
      CsvReader r(path, o);
      const CsvColumns got = r.ReadColumns(want);
      EXPECT_TRUE(seq_error.empty()) << "trial " << trial << ": no error, expected " << seq_error;
      std::vector<double> par;
      for (const CsvBlock& b : got.blocks) par.insert(par.end(), b.values.begin(), b.values.end());
      EXPECT_EQ(par, seq) << "trial " << trial;
    } catch (const InputError& e) {
      EXPECT_EQ(e.what(), seq_error) << "trial " << trial;
      EXPECT_EQ(e.line(), seq_line) << "trial " << trial;
    }
  }
}

// ReadColumnBlocks hands over the blocks ReadColumns would keep, in the same order; an
// exception from the sink ends the read.
TEST(CsvParallel, BlockSinkGetsTheBlocksInFileOrderAndMayStopTheRead) {
  TempDir dir;
  const std::string path = dir.Write("m.csv", MessyCsv(3000));
  CsvOptions o;
  o.buffer_bytes = 4096;
  o.threads = 3;
  o.parallel_min_bytes = 0;
  const std::vector<CsvColumn> want{{0, true, 1.0, false}, {3, false, 1.0, false}};
  CsvReader all(path, o);
  const CsvColumns kept = all.ReadColumns(want);
  std::vector<double> values;
  std::vector<std::size_t> lines;
  CsvReader streamed(path, o);
  const CsvColumns summary = streamed.ReadColumnBlocks(want, [&](CsvBlock&& b) {
    values.insert(values.end(), b.values.begin(), b.values.end());
    lines.insert(lines.end(), b.lines.begin(), b.lines.end());
  });
  EXPECT_TRUE(summary.blocks.empty());
  EXPECT_EQ(summary.rows, kept.rows);
  std::vector<double> kept_values;
  std::vector<std::size_t> kept_lines;
  for (const CsvBlock& b : kept.blocks) {
    kept_values.insert(kept_values.end(), b.values.begin(), b.values.end());
    kept_lines.insert(kept_lines.end(), b.lines.begin(), b.lines.end());
  }
  EXPECT_EQ(values, kept_values);
  EXPECT_EQ(lines, kept_lines);
  ASSERT_GT(kept.blocks.size(), 2u);
  CsvReader stopped(path, o);
  int calls = 0;
  EXPECT_THROW(stopped.ReadColumnBlocks(want,
                                        [&](CsvBlock&&) {
                                          if (++calls == 2) throw std::runtime_error("full");
                                        }),
               std::runtime_error);
  EXPECT_EQ(calls, 2);
}

// The error of the first bad row, in file order, with its line, whatever the chunk it is in.
TEST(CsvParallel, FirstBadRowInFileOrderNamesItsLineAndColumn) {
  TempDir dir;
  std::string s = MessyCsv(2000);
  s += "1,2,\"unterminated,3\n";  // later than the bad number below: never reported
  const std::string good = MessyCsv(2000);
  const std::size_t bad_line =
      static_cast<std::size_t>(std::count(good.begin(), good.end(), '\n') + 1);
  const std::string path = dir.Write("b.csv", good + "7,2,z,1x\n" + "8,oops,z,1\n");
  const std::string path2 = dir.Write("q.csv", s);
  for (int threads : {1, 2, 5}) {
    CsvOptions o;
    o.buffer_bytes = 5000;
    o.threads = threads;
    o.parallel_min_bytes = 0;
    CsvReader r(path, o);
    try {
      r.ReadColumns({{1, false, 1.0, false}, {3, false, 1.0, false}});
      FAIL() << "no error";
    } catch (const InputError& e) {
      EXPECT_EQ(e.line(), bad_line);
      EXPECT_EQ(e.column(), "y (column 4)");
      EXPECT_NE(std::string(e.what()).find("malformed number '1x'"), std::string::npos);
    }
    CsvReader q(path2, o);
    try {
      q.ReadColumns({{1, false, 1.0, false}});
      FAIL() << "no error";
    } catch (const InputError& e) {
      EXPECT_EQ(e.line(), bad_line);
      EXPECT_NE(std::string(e.what()).find("unterminated quoted field"), std::string::npos);
    }
  }
}

TEST(CsvParallel, OptionalColumnIsDroppedAtItsFirstBadCell) {
  TempDir dir;
  const std::string path = dir.Write("o.csv", "date,x\n5,1\n6,2\n12/01/2010,3\n8,4\n");
  CsvReader r(path);
  const CsvColumns c = r.ReadColumns({{0, true, 1.0, true}, {1, false, 1.0, false}});
  EXPECT_EQ(c.rows, 4u);
  ASSERT_EQ(c.dropped.size(), 2u);
  EXPECT_NE(c.dropped[0].find(":4:"), std::string::npos) << c.dropped[0];
  EXPECT_TRUE(c.dropped[1].empty());
  EXPECT_EQ(c.blocks[0].values[7], 4.0);
}

std::string HashOf(const std::string& bytes) {
  Sha256 h;
  h.Update(bytes);
  return h.FinalHex();
}

TEST(CsvParallel, Sha256OfTheBytesReadEqualsTheFilesAndDrainsTheRest) {
  TempDir dir;
  const std::string text = MessyCsv(500);
  const std::string path = dir.Write("h.csv", text);
  for (std::size_t buffer : {64u, 8192u, 8u << 20}) {
    CsvOptions o;
    o.buffer_bytes = buffer;
    o.compute_sha256 = true;
    CsvReader all(path, o);
    all.ReadColumns({{1, false, 1.0, false}});
    EXPECT_EQ(all.Sha256Hex(), Sha256HexOfFile(path));
    CsvReader part(path, o);  // stops after one row: the rest is hashed, not parsed
    ASSERT_TRUE(part.Next());
    EXPECT_EQ(part.Sha256Hex(), HashOf(text));
    EXPECT_FALSE(part.Next());
    EXPECT_EQ(part.bytes_read(), text.size());
  }
}

// Blocks of a megabyte or more are hashed on their own thread, still running while the next
// block is read and the last one parsed: the digest is that of the file, also with many
// blocks, and a sink that throws while a hash runs ends the read cleanly (the sanitizer build
// checks that nothing reads freed memory).
TEST(CsvParallel, HashRunsBesideTheReadAndEndsWithIt) {
  TempDir dir;
  const std::string text = MessyCsv(120000);
  ASSERT_GT(text.size(), std::size_t{5} << 20);
  const std::string path = dir.Write("big.csv", text);
  CsvOptions o;
  o.buffer_bytes = std::size_t{1} << 20;
  o.compute_sha256 = true;
  o.threads = 2;
  CsvReader all(path, o);
  std::size_t blocks = 0;
  all.ReadColumnBlocks({{1, false, 1.0, false}}, [&](CsvBlock&&) { ++blocks; });
  EXPECT_GT(blocks, 4u);
  EXPECT_EQ(all.Sha256Hex(), Sha256HexOfFile(path));
  for (int stop_at : {1, 2, 3}) {
    CsvReader stopped(path, o);
    int calls = 0;
    EXPECT_THROW(stopped.ReadColumnBlocks({{1, false, 1.0, false}},
                                          [&](CsvBlock&&) {
                                            if (++calls == stop_at) throw std::runtime_error("x");
                                          }),
                 std::runtime_error);
  }
}

// A FIFO is read once: the rows and the hash of what was written into it, no hang.
TEST(CsvParallel, FifoInputIsReadOnceAndHashed) {
  TempDir dir;
  const std::string fifo = dir.File("in.fifo");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string text = MessyCsv(20000);
  std::thread writer([&] {
    std::FILE* f = std::fopen(fifo.c_str(), "wb");
    ASSERT_NE(f, nullptr);
    std::fwrite(text.data(), 1, text.size(), f);
    std::fclose(f);
  });
  CsvOptions o;
  o.buffer_bytes = 1 << 16;
  o.parallel_min_bytes = 0;
  o.compute_sha256 = true;
  CsvReader r(fifo, o);
  const CsvColumns c = r.ReadColumns({{3, false, 1.0, false}});
  const std::string hash = r.Sha256Hex();
  writer.join();
  EXPECT_EQ(c.rows, 20000u);
  EXPECT_EQ(hash, HashOf(text));
}

template <typename F>
std::string ErrorOf(F f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "no InputError";
}

TEST(CsvLimits, LineLongerThanTheLimitIsRefusedNamingIt) {
  TempDir dir;
  CsvOptions o;
  o.max_line_bytes = 100;
  o.buffer_bytes = 64;
  const std::string head = dir.Write("h.csv", std::string(150, 'a') + "\n1\n");
  EXPECT_NE(ErrorOf([&] { CsvReader r(head, o); }).find("max_line_bytes"), std::string::npos);
  const std::string row = dir.Write("r.csv", "a,b\n1,2\n" + std::string(300, '1') + ",2\n");
  CsvReader r(row, o);
  ASSERT_TRUE(r.Next());
  const std::string e = ErrorOf([&] { r.Next(); });
  EXPECT_NE(e.find("max_line_bytes"), std::string::npos) << e;
  EXPECT_NE(e.find(":3:"), std::string::npos) << e;
  CsvReader p(row, o);
  const std::string e2 = ErrorOf([&] { p.ReadColumns({{0, false, 1.0, false}}); });
  EXPECT_NE(e2.find("max_line_bytes"), std::string::npos) << e2;
  EXPECT_NE(e2.find(":3:"), std::string::npos) << e2;
}

// An input without line ends (as /dev/zero) stops at the line limit instead of filling memory.
TEST(CsvLimits, EndlessLineStopsAtTheLimit) {
  CsvOptions o;
  o.max_line_bytes = 1 << 16;
  std::FILE* zero = std::fopen("/dev/zero", "rb");
  ASSERT_NE(zero, nullptr);
  const std::string e = ErrorOf([&] { CsvReader r(zero, "/dev/zero", o); });
  std::fclose(zero);
  EXPECT_NE(e.find("max_line_bytes"), std::string::npos) << e;
}

TEST(CsvLimits, TooManyColumnsAreRefusedNamingTheLimit) {
  TempDir dir;
  CsvOptions o;
  o.max_columns = 10;
  const std::string path = dir.Write("c.csv", "a,b,c,d,e,f,g,h,i,j,k\n");
  const std::string e = ErrorOf([&] { CsvReader r(path, o); });
  EXPECT_NE(e.find("max_columns"), std::string::npos) << e;
}

// 100,000 columns: the duplicate-name check is linear (a quadratic one takes tens of seconds).
TEST(CsvLimits, DuplicateNameAmongManyColumns) {
  TempDir dir;
  std::string header;
  for (int i = 0; i < 100000; ++i) header += "c" + std::to_string(i) + ",";
  const std::string unique = dir.Write("u.csv", header + "last\n");
  CsvReader r(unique);
  EXPECT_EQ(r.num_columns(), 100001u);
  EXPECT_EQ(r.FindColumn(" C99999 "), 99999);
  const std::string dup = dir.Write("d.csv", header + "C5\n");
  const std::string e = ErrorOf([&] { CsvReader d(dup); });
  EXPECT_NE(e.find("columns 6 and 100001"), std::string::npos) << e;
}

}  // namespace
}  // namespace magcal::io
