#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <iterator>
#include <string>
#include <vector>

#include "common/temp_dir.h"
#include "magcal/core/error.h"
#include "magcal/io/csv_reader.h"

namespace magcal::io {
namespace {

using testing::TempDir;

// Expects `f` to throw an InputError whose what() contains every piece of `parts`.
template <typename F>
void ExpectInputError(F f, std::initializer_list<std::string> parts) {
  try {
    f();
    FAIL() << "no InputError thrown";
  } catch (const InputError& e) {
    const std::string what = e.what();
    for (const auto& p : parts)
      EXPECT_NE(what.find(p), std::string::npos) << what << "\n  lacks: " << p;
  }
}

TEST(CsvReader, ReadsHeaderCommentsBlankLinesAndCrlf) {
  TempDir dir;
  const std::string path = dir.Write("a.csv",
                                     "# a comment before the header\r\n"
                                     "\r\n"
                                     "time, BX ,by\r\n"
                                     "0,1.5,-2\r\n"
                                     "   # indented comment\r\n"
                                     "\r\n"
                                     "1,+3e2,4.25");  // last line without line end
  CsvReader r(path);
  ASSERT_EQ(r.num_columns(), 3u);
  EXPECT_EQ(r.header()[1], "BX");
  EXPECT_EQ(r.FindColumn("bx"), 1);  // case-insensitive
  EXPECT_EQ(r.FindColumn(" By "), 2);
  EXPECT_EQ(r.FindColumn("bz"), -1);
  ASSERT_TRUE(r.Next());
  EXPECT_EQ(r.line(), 4u);
  EXPECT_EQ(r.Number(1), 1.5);
  EXPECT_EQ(r.Number(2), -2.0);
  ASSERT_TRUE(r.Next());
  EXPECT_EQ(r.line(), 7u);
  EXPECT_EQ(r.Number(1), 300.0);
  EXPECT_EQ(r.Number(2), 4.25);
  EXPECT_FALSE(r.Next());
  EXPECT_EQ(r.rows_read(), 2u);
}

TEST(CsvReader, QuotedFieldsWithEscapesAndDelimiters) {
  TempDir dir;
  const std::string path =
      dir.Write("q.csv", "\"name\",\"value\"\n\"a, \"\"quoted\"\" b\", \"12.5\" \n");
  CsvReader r(path);
  EXPECT_EQ(r.header()[0], "name");
  ASSERT_TRUE(r.Next());
  EXPECT_EQ(r.field(0), "a, \"quoted\" b");
  EXPECT_EQ(r.Number(1), 12.5);
}

TEST(CsvReader, ManyShortEscapedFieldsOnOneLine) {
  // Found by fuzzing: the storage of unescaped fields grew while views into the short
  // (in-place) strings already unescaped on the line were held (heap-use-after-free under
  // ASan, garbled names without it). Twelve escaped fields grow it past several capacities.
  TempDir dir;
  std::string header, row;
  for (int i = 0; i < 12; ++i) {
    header += std::string(i ? "," : "") + "\"c\"\"" + std::to_string(i) + "\"";
    row += std::string(i ? "," : "") + "\"v\"\"" + std::to_string(i) + "\"";
  }
  const std::string path = dir.Write("e.csv", header + "\n" + row + "\n");
  CsvReader r(path);
  ASSERT_EQ(r.header().size(), 12u);
  ASSERT_TRUE(r.Next());
  for (int i = 0; i < 12; ++i) {
    EXPECT_EQ(r.header()[static_cast<std::size_t>(i)], "c\"" + std::to_string(i));
    EXPECT_EQ(r.field(i), "v\"" + std::to_string(i));
  }
}

TEST(CsvReader, LinesLongerThanTheBufferAndAcrossRefills) {
  TempDir dir;
  std::string text = "x,y\n";
  for (int i = 0; i < 500; ++i) {
    text += std::to_string(i) + "." + std::string(static_cast<std::size_t>(i % 90), '5') + "," +
            std::to_string(-i) + "\n";
  }
  const std::string path = dir.Write("long.csv", text);
  CsvOptions o;
  o.buffer_bytes = 64;  // every line crosses a refill; some need the buffer to grow
  CsvReader r(path, o);
  int i = 0;
  while (r.Next()) {
    const double expect =
        std::stod(std::to_string(i) + "." + std::string(static_cast<std::size_t>(i % 90), '5'));
    EXPECT_EQ(r.Number(0), expect) << i;
    EXPECT_EQ(r.Number(1), -i);
    EXPECT_EQ(r.line(), static_cast<std::size_t>(i + 2));
    ++i;
  }
  EXPECT_EQ(i, 500);
}

TEST(CsvReader, MalformedNumberNamesFileLineAndColumn) {
  TempDir dir;
  const std::string path = dir.Write("m.csv", "t,bx,by\n0,1,2\n1,1.2.3,4\n");
  CsvReader r(path);
  ASSERT_TRUE(r.Next());
  ASSERT_TRUE(r.Next());
  ExpectInputError([&] { r.Number(1); },
                   {path + ":3:", "bx (column 2)", "malformed number '1.2.3'", "expected"});
}

TEST(CsvReader, NanInfAndEmptyCellsAreRefused) {
  TempDir dir;
  const std::string path = dir.Write("n.csv", "a,b,c,d\nnan,-inf,,1e999\n");
  CsvReader r(path);
  ASSERT_TRUE(r.Next());
  ExpectInputError([&] { r.Number(0); }, {":2:", "a (column 1)", "not finite"});
  ExpectInputError([&] { r.Number(1); }, {"b (column 2)", "not finite"});
  ExpectInputError([&] { r.Number(2); }, {"c (column 3)", "empty cell"});
  ExpectInputError([&] { r.Number(3); }, {"d (column 4)", "out of the range"});
}

TEST(CsvReader, UnequalRowLength) {
  TempDir dir;
  const std::string path = dir.Write("u.csv", "a,b,c\n1,2,3\n# fine\n4,5\n");
  CsvReader r(path);
  ASSERT_TRUE(r.Next());
  ExpectInputError([&] { r.Next(); }, {path + ":4:", "2 fields", "header has 3"});
}

TEST(CsvReader, EmptyFileAndCommentOnlyFile) {
  TempDir dir;
  const std::string empty = dir.Write("e.csv", "");
  ExpectInputError([&] { CsvReader r(empty); }, {empty, "empty"});
  const std::string comments = dir.Write("c.csv", "# nothing\n\n# here\n");
  ExpectInputError([&] { CsvReader r(comments); }, {comments, "no header row"});
}

TEST(CsvReader, MissingColumnListsTheHeader) {
  TempDir dir;
  const std::string path = dir.Write("h.csv", "a,b\n1,2\n");
  CsvReader r(path);
  ExpectInputError([&] { r.RequireColumn("i_px", "telemetry channel"); },
                   {path, "missing column 'i_px'", "telemetry channel", "a,b"});
}

TEST(CsvReader, DuplicateAndEmptyColumnNames) {
  TempDir dir;
  const std::string dup = dir.Write("d.csv", "bx,BX\n1,2\n");
  ExpectInputError([&] { CsvReader r(dup); }, {"duplicate column name"});
  const std::string empty = dir.Write("n.csv", "bx,,bz\n1,2,3\n");
  ExpectInputError([&] { CsvReader r(empty); }, {"empty column name", "column 2"});
}

// Every refused header leaves no open file behind: a constructor that throws runs no destructor,
// and a loop of refused files (a fuzzer, a Python script over a directory) ran out of
// descriptors after about a thousand.
TEST(CsvReader, RefusedHeadersCloseTheirFile) {
  TempDir dir;
  const std::vector<std::string> bad = {
      dir.Write("empty.csv", ""), dir.Write("comments.csv", "# only\n\n"),
      dir.Write("dup.csv", "a,b,a\n1,2,3\n"), dir.Write("blank.csv", "a,,c\n1,2,3\n"),
      dir.Write("quote.csv", "a,\"b\n1,2\n")};
  const auto open_fds = [] {
    return std::distance(std::filesystem::directory_iterator("/proc/self/fd"),
                         std::filesystem::directory_iterator{});
  };
  const auto before = open_fds();
  for (int round = 0; round < 50; ++round) {
    for (const std::string& path : bad) {
      EXPECT_THROW(CsvReader r(path), InputError) << path;
    }
  }
  EXPECT_EQ(open_fds(), before);
}

TEST(CsvReader, UnterminatedQuote) {
  TempDir dir;
  const std::string path = dir.Write("q.csv", "a,b\n\"1,2\n");
  CsvReader r(path);
  ExpectInputError([&] { r.Next(); }, {":2:", "unterminated quoted field"});
}

TEST(CsvReader, TimeCellsInSecondsOrIso8601) {
  TempDir dir;
  const std::string path =
      dir.Write("t.csv", "t\n1291161600.5\n2010-12-01T00:00:01Z\n2010-12-01 00:00:02.25\nnoon\n");
  CsvReader r(path);
  ASSERT_TRUE(r.Next());
  EXPECT_EQ(r.TimeSeconds(0), 1291161600.5);
  ASSERT_TRUE(r.Next());
  EXPECT_EQ(r.TimeSeconds(0), 1291161601.0);  // 2010-12-01T00:00:00Z is Unix 1291161600
  ASSERT_TRUE(r.Next());
  EXPECT_EQ(r.TimeSeconds(0), 1291161602.25);
  ASSERT_TRUE(r.Next());
  ExpectInputError([&] { r.TimeSeconds(0); }, {":5:", "t (column 1)", "malformed time 'noon'"});
}

TEST(CsvReader, MissingFile) {
  ExpectInputError([] { CsvReader r("/nonexistent/dir/x.csv"); },
                   {"/nonexistent/dir/x.csv", "cannot open"});
}

TEST(ParseFiniteDouble, AcceptsOnlyWholeFiniteNumbers) {
  double v = 0;
  EXPECT_TRUE(ParseFiniteDouble(" -12.5e3 ", &v));
  EXPECT_EQ(v, -12500.0);
  EXPECT_TRUE(ParseFiniteDouble("+7", &v));
  EXPECT_EQ(v, 7.0);
  EXPECT_FALSE(ParseFiniteDouble("12abc", &v));
  EXPECT_FALSE(ParseFiniteDouble("", &v));
  EXPECT_FALSE(ParseFiniteDouble("nan", &v));
  EXPECT_FALSE(ParseFiniteDouble("inf", &v));
  EXPECT_FALSE(ParseFiniteDouble("1 2", &v));
  EXPECT_FALSE(ParseFiniteDouble("+-9728", &v));  // one sign only
  EXPECT_FALSE(ParseFiniteDouble("++1", &v));
}

}  // namespace
}  // namespace magcal::io
