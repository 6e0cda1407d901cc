// JSON with limits: nesting depth, size, and errors that name the file, line and column.
#include <gtest/gtest.h>

#include <string>

#include "magcal/core/error.h"
#include "magcal/io/bounded_json.h"

namespace magcal::io {
namespace {

std::string Nested(std::size_t depth) {
  return std::string(depth, '[') + "1" + std::string(depth, ']');
}

// Deep nesting is refused before a tree is built (10^4 to 2x10^5 levels overflowed the stack of
// the code that walks or frees the tree), with the place where the limit was passed.
TEST(BoundedJson, NestingBeyondTheLimitIsRefusedWithThePlace) {
  for (std::size_t depth : {65u, 10000u, 200000u}) {
    try {
      ParseJsonBounded("{\"a\":\n" + Nested(depth) + "}", "deep.json");
      ADD_FAILURE() << depth << " levels accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), "deep.json");
      EXPECT_EQ(e.line(), 2u);
      EXPECT_EQ(e.column(), "64");  // the 65th level opens at the 64th '[' of line 2
      EXPECT_NE(std::string(e.what()).find("deeper than the limit of 64"), std::string::npos)
          << e.what();
    }
  }
  EXPECT_EQ(ParseJsonBounded(Nested(64), "ok.json").dump().size(), 64u * 2 + 1);
  // Brackets inside strings do not count.
  EXPECT_NO_THROW(ParseJsonBounded("[\"" + std::string(1000, '[') + "\\\"[\"]", "s.json"));
}

TEST(BoundedJson, ErrorsNameFileLineAndColumnAndQuoteBriefly) {
  try {
    ParseJsonBounded("{\n  \"x\": 1e999\n}", "big.json");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "big.json");
    EXPECT_EQ(e.line(), 2u);
    EXPECT_NE(std::string(e.what()).find("number overflow"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'1e999'"), std::string::npos) << e.what();
  }
  // A 10 MB string that never ends, with control characters: the message stays short.
  try {
    ParseJsonBounded("[\"\x1b" + std::string(10 << 20, 'z'), "open.json");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 1u);
    EXPECT_LT(std::string(e.what()).size(), 300u) << std::string(e.what()).substr(0, 300);
    EXPECT_EQ(std::string(e.what()).find('\x1b'), std::string::npos);
  }
  try {
    ParseJsonBounded("[1,\n2,\n}", "syntax.json");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 3u);
    EXPECT_EQ(e.column(), "1");
    EXPECT_NE(std::string(e.what()).find("malformed JSON"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ParseJsonBounded("[1] x", "trailing.json"), InputError);
}

// A key twice in one object is refused at its second place (last-wins reading changed a
// calibration's scale factor from 1.03 to 500 with exit 0); the same key in two objects is fine.
TEST(BoundedJson, DuplicateKeysInOneObjectAreRefused) {
  const std::string text = "{\"levels\": [{\"a\": 1.03,\n  \"b\": 1, \"a\": 500.0}]}";
  for (const bool ordered : {false, true}) {
    try {
      if (ordered) {
        ParseOrderedJsonBounded(text, "cal.json");
      } else {
        ParseJsonBounded(text, "cal.json");
      }
      ADD_FAILURE() << "accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("duplicate key 'a'"), std::string::npos) << e.what();
      EXPECT_EQ(e.line(), 2u) << e.what();
    }
  }
  EXPECT_NO_THROW(ParseJsonBounded("{\"a\": {\"a\": 1}, \"b\": [{\"a\": 2}, {\"a\": 3}]}", "ok"));
}

TEST(BoundedJson, FilesAreBoundedInSize) {
  try {
    ReadJsonFileBounded("/dev/zero", "settings file");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("limit of 16 MiB"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ReadJsonFileBounded("/dev/null", "settings file"), InputError);
}

}  // namespace
}  // namespace magcal::io
