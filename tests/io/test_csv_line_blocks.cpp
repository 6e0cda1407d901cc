// ReadLineBlocks (whole lines handed out a block at a time, the next read ahead into a second
// buffer) and CsvRowCursor (the rows of a part of a block) against the row-at-a-time reader:
// the same rows, fields, line numbers and errors, with blocks as small as the reader allows.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "common/temp_dir.h"
#include "magcal/core/error.h"
#include "magcal/io/csv_reader.h"
#include "magcal/io/csv_row_cursor.h"
#include "magcal/io/sha256.h"

namespace magcal::io {
namespace {

using magcal::testing::TempDir;

// Quoted fields (delimiters and "" inside), comment and blank lines, CRLF and a UTF-8 BOM, and
// no line end after the last row.
std::string MessyCsv(int rows) {
  std::string s = "\xEF\xBB\xBF# a comment before the header\r\nt,x,label,y\n";
  for (int i = 0; i < rows; ++i) {
    if (i % 7 == 3) s += "# comment, \"quoted\", delimiters\n";
    if (i % 11 == 5) s += "  \t \r\n";
    s += std::to_string(i) + ".25,";
    s += i % 3 == 0 ? "\"" + std::to_string(-i) + "e-1\"" : std::to_string(-i) + "e-1";
    s += ",\"a,b #" + std::to_string(i) + " \"\"q\"\"\"," + std::to_string(i % 13);
    if (i + 1 < rows) s += i % 5 == 0 ? "\r\n" : "\n";
  }
  return s;
}

struct Row {
  std::size_t line;
  std::string text;
  std::vector<std::string> fields;
  bool operator==(const Row&) const = default;
};

std::vector<Row> RowsByNext(const std::string& path) {
  CsvReader in(path);
  std::vector<Row> rows;
  while (in.Next()) {
    Row r{in.line(), std::string(in.row_text()), {}};
    for (std::size_t c = 0; c < in.num_columns(); ++c) {
      r.fields.emplace_back(in.field(static_cast<int>(c)));
    }
    rows.push_back(r);
  }
  return rows;
}

// Each block cut in two at a line end, each part read by a cursor of its own (as the threads
// of `apply` do), its line numbers from the block's lines_before and the first part's lines.
std::vector<Row> RowsByBlocks(const std::string& path, std::size_t buffer_bytes,
                              std::size_t* blocks) {
  CsvOptions o;
  o.buffer_bytes = buffer_bytes;
  CsvReader in(path, o);
  std::vector<Row> rows;
  std::size_t expected_lines_before = 0;
  *blocks = 0;
  in.ReadLineBlocks([&](const CsvLineBlock& b) {
    ++*blocks;
    if (*blocks > 1) {
      EXPECT_EQ(b.lines_before, expected_lines_before);
    }
    const char* mid = static_cast<const char*>(
        std::memchr(b.text.data() + b.text.size() / 2, '\n', b.text.size() - b.text.size() / 2));
    const std::size_t cut = mid ? static_cast<std::size_t>(mid - b.text.data()) + 1 : b.text.size();
    std::size_t lines = b.lines_before;
    for (const std::string_view part : {b.text.substr(0, cut), b.text.substr(cut)}) {
      CsvRowCursor cur(in, part, lines);
      while (cur.Next()) {
        Row r{cur.line(), std::string(cur.row_text()), {}};
        for (std::size_t c = 0; c < in.num_columns(); ++c) {
          r.fields.emplace_back(cur.field(static_cast<int>(c)));
        }
        rows.push_back(r);
      }
      lines = cur.lines();
    }
    expected_lines_before = lines;
  });
  EXPECT_FALSE(in.Next());
  return rows;
}

TEST(CsvLineBlocks, GiveTheRowsFieldsAndLinesOfNext) {
  TempDir dir;
  const std::string path = dir.Write("m.csv", MessyCsv(400));
  const std::vector<Row> want = RowsByNext(path);
  ASSERT_EQ(want.size(), 400u);
  for (const std::size_t buffer :
       {std::size_t{64}, std::size_t{100}, std::size_t{4096}, std::size_t{1} << 20}) {
    std::size_t blocks = 0;
    EXPECT_EQ(RowsByBlocks(path, buffer, &blocks), want) << buffer;
    if (buffer <= 4096) {
      EXPECT_GT(blocks, 3u) << buffer;
    }
  }
}

TEST(CsvLineBlocks, AFileEndingInALineEndAndAHeaderOnlyFile) {
  TempDir dir;
  std::size_t blocks = 0;
  const std::string a = dir.Write("a.csv", "x,y\n1,2\n3,4\n");
  EXPECT_EQ(RowsByBlocks(a, 64, &blocks), RowsByNext(a));
  const std::string h = dir.Write("h.csv", "x,y\n");
  EXPECT_TRUE(RowsByBlocks(h, 64, &blocks).empty());
  EXPECT_EQ(blocks, 0u);
}

// The error a later block's bad row gives, through cursors numbered from lines_before: the
// same message, file, line and column as Next() gives.
std::string ErrorByBlocks(const std::string& path, int number_column) {
  CsvOptions o;
  o.buffer_bytes = 64;
  CsvReader in(path, o);
  try {
    in.ReadLineBlocks([&](const CsvLineBlock& b) {
      CsvRowCursor cur(in, b.text, b.lines_before, {number_column});
      while (cur.Next()) cur.Number(number_column);
    });
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

std::string ErrorByNext(const std::string& path, int number_column) {
  CsvReader in(path);
  try {
    while (in.Next()) in.Number(number_column);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(CsvLineBlocks, ErrorsNameTheSameLineAndColumnAsNext) {
  TempDir dir;
  const std::string good = MessyCsv(200);
  const std::size_t at = good.find("\n150.25,");
  ASSERT_NE(at, std::string::npos);
  struct Case {
    std::string insert;
    const char* expect;
  };
  for (const Case& c :
       {Case{"\n1,2,3", "row has 3 fields"}, Case{"\n1,\"2,x,4", "unterminated quoted field"},
        Case{"\n1,2x,a,4", "malformed number"}}) {
    const std::string path = dir.Write("bad.csv", good.substr(0, at) + c.insert + good.substr(at));
    const std::string want = ErrorByNext(path, 1);
    EXPECT_NE(want.find(c.expect), std::string::npos) << want;
    EXPECT_EQ(ErrorByBlocks(path, 1), want);
  }
}

TEST(CsvLineBlocks, ALineLongerThanTheLimitIsRefused) {
  TempDir dir;
  const std::string path = dir.Write("l.csv", "x,y\n1,2\n" + std::string(5000, '7') + ",1\n");
  CsvOptions o;
  o.buffer_bytes = 64;
  o.max_line_bytes = 1000;
  CsvReader in(path, o);
  try {
    in.ReadLineBlocks([](const CsvLineBlock&) {});
    FAIL() << "accepted a line over the limit";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("max_line_bytes"), std::string::npos) << e.what();
    EXPECT_EQ(e.line(), 3u);
  }
}

TEST(CsvLineBlocks, TheSinksExceptionEndsTheRead) {
  TempDir dir;
  CsvOptions o;
  o.buffer_bytes = 64;
  CsvReader in(dir.Write("m.csv", MessyCsv(100)), o);
  int calls = 0;
  EXPECT_THROW(in.ReadLineBlocks([&](const CsvLineBlock&) {
    if (++calls == 2) throw InputError("stop");
  }),
               InputError);
  EXPECT_EQ(calls, 2);
}

// With a sink that does nothing and the input in memory, blocks are read faster than they are
// hashed: the read runs ahead into spare buffers and must not overwrite one the hash has not
// passed. The digest is that of the bytes (which the sink saw as they are), and a sink that
// throws while the hash trails leaves nothing reading freed memory (the sanitizer build checks).
TEST(CsvLineBlocks, TheHashTrailsTheReadAndSeesEveryByte) {
  std::string text = "t,x,y\n";
  for (int i = 0; text.size() < (std::size_t{64} << 20); ++i) {
    text += std::to_string(i) + "," + std::to_string(i * 7 % 1000) + ".125,-3e" +
            std::to_string(i % 9) + "\n";
  }
  Sha256 expected;
  expected.Update(text);
  const std::string digest = expected.FinalHex();
  CsvOptions o;
  o.buffer_bytes = std::size_t{8} << 20;  // reads of a megabyte or more are hashed on the thread
  o.compute_sha256 = true;
  for (int stop_at : {0, 2, 5}) {
    std::FILE* f = ::fmemopen(text.data(), text.size(), "rb");
    ASSERT_NE(f, nullptr);
    {
      CsvReader in(f, "memory", o);
      std::size_t at = in.header_line_text().size() + 1;
      bool same = true;
      int calls = 0;
      const auto sink = [&](const CsvLineBlock& b) {
        if (++calls == stop_at) throw InputError("stop");
        same = same && text.compare(at, b.text.size(), b.text) == 0;
        at += b.text.size();
      };
      if (stop_at > 0) {
        EXPECT_THROW(in.ReadLineBlocks(sink), InputError);
        continue;
      }
      in.ReadLineBlocks(sink);
      EXPECT_TRUE(same && at == text.size()) << "the blocks are not the input's bytes";
      EXPECT_GT(calls, 6);
      EXPECT_EQ(in.Sha256Hex(), digest);
    }
    std::fclose(f);
  }
}

}  // namespace
}  // namespace magcal::io
