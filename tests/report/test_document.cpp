#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "magcal/core/error.h"
#include "magcal/report/coverage.h"
#include "magcal/report/document.h"
#include "magcal/report/summary.h"
#include "report_test_util.h"

namespace magcal::report {
namespace {

TEST(Base64, Rfc4648TestVectors) {
  EXPECT_EQ(Base64Encode(""), "");
  EXPECT_EQ(Base64Encode("f"), "Zg==");
  EXPECT_EQ(Base64Encode("fo"), "Zm8=");
  EXPECT_EQ(Base64Encode("foo"), "Zm9v");
  EXPECT_EQ(Base64Encode("foob"), "Zm9vYg==");
  EXPECT_EQ(Base64Encode("fooba"), "Zm9vYmE=");
  EXPECT_EQ(Base64Encode("foobar"), "Zm9vYmFy");
  EXPECT_EQ(Base64Encode(std::string("\xff\xfe\x00", 3)), "//4A");
}

TEST(HtmlEscape, EscapesMarkup) {
  EXPECT_EQ(HtmlEscape("a<b & \"c\" 'd'>"), "a&lt;b &amp; &quot;c&quot; &#39;d&#39;&gt;");
}

TEST(Document, MarkdownTableRoundTripsThroughTheParser) {
  Document doc;
  Table t;
  t.header = {"name", "value"};
  t.numeric = {false, true};
  t.rows = {{"a|b", "1.5"}, {"c", "-2"}};
  doc.Heading(2, "T").AddTable(t);
  const std::string md = doc.ToMarkdown();
  EXPECT_NE(md.find("## T"), std::string::npos);
  EXPECT_NE(md.find("| --- | ---: |"), std::string::npos);
  const auto parsed = testing::FindTable(md, "name");
  ASSERT_EQ(parsed.size(), 3u);
  EXPECT_EQ(parsed[1][0], "a|b");
  EXPECT_EQ(parsed[2][1], "-2");
}

// A table whose rows disagree with its header is the caller's bug (std::invalid_argument); a
// missing image is the user's (InputError).
TEST(Document, BadTableIsABugAndAMissingImageAnInputError) {
  Document doc;
  Table t;
  t.header = {"a", "b"};
  t.rows = {{"only one"}};
  EXPECT_THROW(doc.AddTable(t), std::invalid_argument);
  Document with_image;
  with_image.Image("missing.png", "caption");
  EXPECT_THROW(with_image.ToHtml("t", "/nonexistent-dir"), InputError);
}

TEST(FormatValue, ShowsTwoSignificantDigitsOfSigma) {
  int d = -1;
  EXPECT_EQ(FormatValue(1.23456, 0.0123, 6, &d), "1.235");
  EXPECT_EQ(d, 3);
  EXPECT_EQ(FormatValue(-4321.7, 37.0, 1, &d), "-4322");
  EXPECT_EQ(d, 0);
  EXPECT_EQ(FormatValue(0.5, 0.0, 4, &d), "0.5000");  // σ 0: the fallback
  EXPECT_EQ(d, 4);
}

TEST(SphereCoverage, UniformDirectionsFillEveryCellEqually) {
  // Equal-area cells: uniformly distributed directions give every cell the same expected count.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g;
  const int n = 288 * 400;
  Eigen::Matrix3Xd v(3, n);
  for (int k = 0; k < n; ++k) v.col(k) = Eigen::Vector3d(g(rng), g(rng), g(rng));
  SphereCoverage cov;
  cov.Add(v);
  EXPECT_EQ(cov.total(), n);
  EXPECT_EQ(cov.occupied_cells(), 288);
  const double expected = 400.0, sd = std::sqrt(expected);
  for (int j = 0; j < cov.num_lat(); ++j) {
    for (int i = 0; i < cov.num_lon(); ++i) {
      EXPECT_NEAR(cov.count(i, j), expected, 5 * sd) << i << " " << j;
    }
  }
}

TEST(SphereCoverage, OneDirectionOccupiesOneCell) {
  Eigen::Matrix3Xd v(3, 3);
  v << 1, 2, 0, 0, 0, 0, 0, 0, 0;  // +x twice, and a zero vector (skipped)
  SphereCoverage cov;
  cov.Add(v);
  EXPECT_EQ(cov.total(), 2);
  EXPECT_EQ(cov.occupied_cells(), 1);
  EXPECT_NEAR(cov.occupied_fraction(), 1.0 / 288, 1e-15);
  // +x: longitude 0 is the start of band 12 of 24; latitude 0 the start of band 6 of 12.
  EXPECT_EQ(cov.count(12, 6), 2);
}

}  // namespace
}  // namespace magcal::report
