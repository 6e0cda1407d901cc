// Bounded whole-file reads and bounded, escaped excerpts for messages.
#include "magcal/core/bounded_input.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <thread>

#include "magcal/core/error.h"

namespace magcal {
namespace {

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("magcal_bounded_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

TEST(BoundedInput, ExcerptEscapesControlCharactersAndCuts) {
  EXPECT_EQ(Excerpt("abc"), "'abc'");
  EXPECT_EQ(Excerpt(std::string("a\nb\tc\x1b[2J\x7f'\\", 12)), "'a\\nb\\tc\\x1b[2J\\x7f\\'\\\\'");
  const std::string big(10 << 20, 'h');
  const std::string e = Excerpt(big);
  EXPECT_LT(e.size(), 100u);
  EXPECT_NE(e.find("(10485760 bytes)"), std::string::npos) << e;
  // UTF-8 passes through and is never cut inside a character: "µ" is 2 bytes.
  EXPECT_EQ(Excerpt("\xc2\xb5T"), "'\xc2\xb5T'");
  EXPECT_EQ(Excerpt("a\xc2\xb5T", 2), "'a'... (4 bytes)");
}

TEST(BoundedInput, ReadFileBoundedRefusesEndlessInputWithTheLimit) {
  try {
    ReadFileBounded("/dev/zero", 1 << 20, "test file");
    ADD_FAILURE() << "/dev/zero was read";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "/dev/zero");
    EXPECT_NE(std::string(e.what()).find("larger than the limit of 1 MiB"), std::string::npos)
        << e.what();
  }
  const std::string p = TempPath("exact");
  std::ofstream(p, std::ios::binary) << std::string(1000, 'x');
  EXPECT_EQ(ReadFileBounded(p, 1000, "f").size(), 1000u);
  EXPECT_THROW(ReadFileBounded(p, 999, "f"), InputError);
  std::remove(p.c_str());
  EXPECT_THROW(ReadFileBounded("/nonexistent/x", 10, "f"), InputError);
  EXPECT_THROW(ReadFileBounded(std::filesystem::temp_directory_path().string(), 10, "f"),
               InputError);
}

// A FIFO is read once, to its end (re-opening it would block or see nothing).
TEST(BoundedInput, ReadFileBoundedReadsAFifoInOnePass) {
  const std::string p = TempPath("fifo");
  ASSERT_EQ(::mkfifo(p.c_str(), 0600), 0);
  std::thread writer([&] { std::ofstream(p, std::ios::binary) << std::string(200000, 'q'); });
  const std::string text = ReadFileBounded(p, 1 << 20, "fifo");
  writer.join();
  std::remove(p.c_str());
  EXPECT_EQ(text, std::string(200000, 'q'));
}

TEST(BoundedInput, LineLengthLimitNamesTheLine) {
  CheckLineLengths("ab\ncd\n", 2, "f");
  try {
    CheckLineLengths("ab\ncde\n", 2, "f");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 2u);
    EXPECT_NE(std::string(e.what()).find("limit of 2 bytes"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace magcal
