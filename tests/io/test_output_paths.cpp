// Output guards: an output is never one of the inputs (by device and inode), two outputs are
// never one file, and several outputs are committed all or none.
#include "magcal/io/output_paths.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "common/temp_dir.h"
#include "magcal/core/error.h"
#include "magcal/io/atomic_file.h"

namespace magcal::io {
namespace {

void ExpectRefused(const std::vector<std::string>& out, const std::vector<std::string>& in,
                   const std::string& why) {
  try {
    CheckOutputPaths(out, in);
    ADD_FAILURE() << "accepted " << out.front();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
  }
}

TEST(OutputPaths, AnInputIsNeverAnOutputUnderAnyName) {
  testing::TempDir dir;
  const std::string in = dir.File("in.csv");
  std::ofstream(in) << "x\n";
  ASSERT_EQ(::link(in.c_str(), dir.File("hard.csv").c_str()), 0);
  ASSERT_EQ(::symlink("in.csv", dir.File("soft.csv").c_str()), 0);
  for (const std::string& out :
       {in, dir.File("hard.csv"), dir.File("soft.csv"), dir.File("./in.csv"),
        (dir.path() / ".." / dir.path().filename() / "in.csv").string()}) {
    ExpectRefused({out}, {in}, "also an input");
  }
  EXPECT_NO_THROW(CheckOutputPaths({dir.File("new.csv"), "-", "/dev/null"}, {in, "-", ""}));
  // Two outputs: the same name spelt twice, existing or not.
  ExpectRefused({dir.File("a.json"), dir.File("./a.json")}, {}, "two outputs are the same file");
  ExpectRefused({in, dir.File("hard.csv")}, {}, "two outputs are the same file");
  EXPECT_NO_THROW(CheckOutputPaths({dir.File("a.csv"), dir.File("a.json")}, {}));
}

TEST(OutputPaths, CommitAllWritesEveryFileOrNone) {
  testing::TempDir dir;
  {
    AtomicOutputFile a(dir.File("a.csv")), full("/dev/full");
    a.Write("a\n");
    full.Write("b\n");
    EXPECT_THROW(CommitAll({&a, &full}), InputError);
  }
  EXPECT_FALSE(std::filesystem::exists(dir.File("a.csv")));
  EXPECT_EQ(dir.Count(), 0);  // no temporary left
  {
    AtomicOutputFile a(dir.File("a.csv")), b(dir.File("b.csv"));
    a.Write("a\n");
    b.Write("b\n");
    CommitAll({&a, nullptr, &b});
  }
  EXPECT_TRUE(std::filesystem::exists(dir.File("a.csv")));
  EXPECT_TRUE(std::filesystem::exists(dir.File("b.csv")));
}

}  // namespace
}  // namespace magcal::io
