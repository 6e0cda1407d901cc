// The one trim and split of text read from files and flags (core/text.h).
#include "magcal/core/text.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace magcal {
namespace {

TEST(Text, TrimBlanksTrimsSpaceAndTabOnly) {
  EXPECT_EQ(TrimBlanks(" \t bx_nT \t"), "bx_nT");
  EXPECT_EQ(TrimBlanks("a b"), "a b");
  EXPECT_EQ(TrimBlanks("\r\n x \r"), "\r\n x \r");  // line ends are the reader's, not a blank
  EXPECT_EQ(TrimBlanks("   "), "");
  EXPECT_EQ(TrimBlanks(""), "");
}

TEST(Text, TrimSpaceTrimsEveryWhiteSpace) {
  EXPECT_EQ(TrimSpace("\r\n\v\f 1 25544U \r\n"), "1 25544U");
  EXPECT_EQ(TrimSpace("\n"), "");
}

TEST(Text, SplitListTrimsAndDropsEmptyItems) {
  EXPECT_EQ(SplitList("i_px, i_nx ,,i_py"), (std::vector<std::string>{"i_px", "i_nx", "i_py"}));
  EXPECT_EQ(SplitList(""), std::vector<std::string>{});
  EXPECT_EQ(SplitList(" , "), std::vector<std::string>{});
  EXPECT_EQ(SplitList("a;b", ';'), (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(SplitList("qw,qx,qy,qz,"), (std::vector<std::string>{"qw", "qx", "qy", "qz"}));
}

}  // namespace
}  // namespace magcal
