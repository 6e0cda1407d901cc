#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <thread>

#include "common/temp_dir.h"
#include "magcal/core/error.h"
#include "magcal/io/atomic_file.h"
#include "magcal/io/sha256.h"

namespace magcal::io {
namespace {

TEST(AtomicOutputFile, AppearsOnlyOnCommit) {
  testing::TempDir dir;
  const std::string p = dir.File("out.csv");
  {
    AtomicOutputFile f(p);
    f.Write("half a ");
    EXPECT_FALSE(std::filesystem::exists(p));
    EXPECT_EQ(dir.Count(), 1);  // the temporary
  }                             // destroyed without Commit: the temporary goes, no output appears
  EXPECT_FALSE(std::filesystem::exists(p));
  EXPECT_EQ(dir.Count(), 0);
  {
    AtomicOutputFile f(p);
    f.Write("complete\n");
    f.Commit();
  }
  EXPECT_EQ(testing::ReadAll(p), "complete\n");
  EXPECT_EQ(dir.Count(), 1);
}

TEST(AtomicOutputFile, FailureLeavesAnExistingFileUntouched) {
  testing::TempDir dir;
  const std::string p = dir.Write("keep.json", "old\n");
  try {
    AtomicOutputFile f(p);
    f.Write("new but failing");
    throw InputError("simulated failure in the middle of writing");
  } catch (const InputError&) {
  }
  EXPECT_EQ(testing::ReadAll(p), "old\n");
  EXPECT_EQ(dir.Count(), 1);
}

TEST(AtomicOutputFile, NonRegularTargetIsWrittenInPlaceNotReplaced) {
  // A FIFO stands for any device (/dev/null, a terminal): renaming a temporary over it would
  // replace the device with a regular file.
  testing::TempDir dir;
  const std::string fifo = dir.File("pipe");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::string got;
  std::thread reader([&] {
    std::ifstream in(fifo, std::ios::binary);
    got.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  });
  {
    AtomicOutputFile f(fifo);
    f.Write("through the pipe\n");
    f.Commit();
  }
  reader.join();
  EXPECT_EQ(got, "through the pipe\n");
  struct stat st {};
  ASSERT_EQ(::lstat(fifo.c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));
  EXPECT_EQ(dir.Count(), 1);
}

TEST(AtomicOutputFile, SymbolicLinkIsFollowedAndKept) {
  testing::TempDir dir;
  const std::string real = dir.Write("real.csv", "old\n");
  const std::string link = dir.File("link.csv");
  std::filesystem::create_symlink(real, link);
  {
    AtomicOutputFile f(link);
    f.Write("new\n");
    f.Commit();
  }
  EXPECT_TRUE(std::filesystem::is_symlink(link));
  EXPECT_EQ(testing::ReadAll(real), "new\n");
  EXPECT_EQ(dir.Count(), 2);
}

TEST(AtomicOutputFile, DirectoryTargetIsRefused) {
  testing::TempDir dir;
  EXPECT_THROW(AtomicOutputFile(dir.path().string()), InputError);
}

TEST(AtomicOutputFile, UnwritableDirectory) {
  EXPECT_THROW(AtomicOutputFile("/nonexistent/dir/out.csv"), InputError);
}

TEST(Sha256, PublishedTestVectors) {
  // FIPS 180-2, Appendix B.1 ("abc") and the digest of the empty message.
  Sha256 a;
  a.Update("abc");
  EXPECT_EQ(a.FinalHex(), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  Sha256 e;
  EXPECT_EQ(e.FinalHex(), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  // FIPS 180-2, Appendix B.2, fed in two pieces.
  Sha256 b;
  b.Update("abcdbcdecdefdefgefghfghighijhijk");
  b.Update("ijkljklmklmnlmnomnopnopq");
  EXPECT_EQ(b.FinalHex(), "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  // FIPS 180-2, Appendix B.3: one million 'a', in pieces of every alignment, by both
  // implementations (the SHA extensions where the CPU has them, and the portable code).
  const std::string a1000(1000, 'a');
  for (auto impl : {Sha256::Implementation::kFastest, Sha256::Implementation::kPortable}) {
    Sha256 m(impl);
    std::size_t done = 0, piece = 1;
    while (done < 1000000) {
      const std::size_t n = std::min({piece, a1000.size(), 1000000 - done});
      m.Update(std::string_view(a1000).substr(0, n));
      done += n;
      piece = piece * 7 % 997 + 1;
    }
    EXPECT_EQ(m.FinalHex(), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
    Sha256 p(impl);  // 56 bytes: the length needs a second padding block
    p.Update("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq");
    EXPECT_EQ(p.FinalHex(), "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  }
  testing::TempDir dir;
  EXPECT_EQ(Sha256HexOfFile(dir.Write("abc.txt", "abc")),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

}  // namespace
}  // namespace magcal::io
