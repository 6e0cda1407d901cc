// AsyncSha256 (the digest fed on a thread of its own) against the one-shot Sha256 of the same
// bytes, whatever the sizes of the spans, and its waits: a span is hashed when WaitFor returns.
#include <gtest/gtest.h>

#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "../../src/io/async_sha256.h"
#include "magcal/io/sha256.h"

namespace magcal::io::detail {
namespace {

std::string RandomBytes(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::string s(n, '\0');
  for (char& c : s) c = static_cast<char>(rng() & 0xFF);
  return s;
}

std::string OneShot(const std::string& bytes) {
  Sha256 h;
  h.Update(bytes);
  return h.FinalHex();
}

// Spans below and above the inline limit, in random order: the digest is the whole string's,
// and WaitFor(end) leaves at least `end` bytes hashed.
TEST(AsyncSha256, DigestOfTheSpansInOrderAndWaitsForEachEnd) {
  const std::string bytes = RandomBytes(std::size_t{24} << 20, 7);
  std::mt19937 rng(3);
  for (int trial = 0; trial < 3; ++trial) {
    Sha256 sha;
    {
      AsyncSha256 async(&sha);
      std::size_t at = 0;
      while (at < bytes.size()) {
        const std::size_t max = rng() % 2 ? AsyncSha256::kInlineBytes * 3 : 4096;
        const std::size_t n = std::min<std::size_t>(1 + rng() % max, bytes.size() - at);
        async.Add(std::string_view(bytes).substr(at, n));
        at += n;
        EXPECT_EQ(async.added(), at);
        if (rng() % 4 == 0) {
          const std::size_t end = rng() % (at + 1);
          async.WaitFor(end);
          EXPECT_GE(async.hashed(), end);
        }
        EXPECT_LE(async.hashed(), async.added());
      }
      async.WaitAll();
      EXPECT_EQ(async.hashed(), bytes.size());
      async.WaitFor(bytes.size() + 1);  // past what was given: returns, no hang
    }
    EXPECT_EQ(sha.FinalHex(), OneShot(bytes)) << "trial " << trial;
  }
}

// The destructor hashes what is still queued before it returns.
TEST(AsyncSha256, DestructorHashesWhatIsQueued) {
  const std::string bytes = RandomBytes(std::size_t{8} << 20, 11);
  Sha256 sha;
  {
    AsyncSha256 async(&sha);
    for (std::size_t at = 0; at < bytes.size(); at += std::size_t{2} << 20) {
      async.Add(std::string_view(bytes).substr(at, std::size_t{2} << 20));
    }
  }
  EXPECT_EQ(sha.FinalHex(), OneShot(bytes));
}

// A failure of the hash (here: updating a finished digest) reaches the waiting caller, for a
// span hashed at once and for one hashed on the thread; Drain does not throw.
TEST(AsyncSha256, FailureOfTheHashIsRethrownByTheWait) {
  for (std::size_t n : {std::size_t{100}, AsyncSha256::kInlineBytes * 2}) {
    Sha256 sha;
    sha.FinalHex();
    AsyncSha256 async(&sha);
    const std::string bytes(n, 'x');
    async.Add(bytes);
    async.Drain();
    EXPECT_THROW(async.WaitAll(), std::logic_error) << n;
    async.Add(bytes);  // the digest is void: the rest is released, not hashed
    EXPECT_THROW(async.WaitAll(), std::logic_error) << n;
  }
}

}  // namespace
}  // namespace magcal::io::detail
