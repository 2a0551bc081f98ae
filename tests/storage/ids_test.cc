#include "storage/ids.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <regex>
#include <set>
#include <string>
#include <vector>

namespace utcell::storage {
namespace {

std::span<const std::byte> AsBytes(std::string_view s) {
  return std::as_bytes(std::span<const char>(s));
}

TEST(IdsTest, NewIdIsSixteenHexCharactersAndUnique) {
  std::set<std::string> seen;
  const std::regex hex16("[0-9a-f]{16}");
  for (int i = 0; i < 2000; ++i) {
    std::string id = NewId();
    EXPECT_TRUE(std::regex_match(id, hex16)) << id;
    seen.insert(id);
  }
  EXPECT_EQ(seen.size(), 2000u);
}

TEST(IdsTest, CursorRoundTripsOverRandomSequences) {
  std::mt19937_64 rng(42);
  std::uniform_int_distribution<std::int64_t> dist(1, INT64_MAX);
  for (int i = 0; i < 1000; ++i) {
    const std::int64_t seq =
        i < 3 ? std::vector<std::int64_t>{1, 16, INT64_MAX}[i] : dist(rng);
    EXPECT_EQ(DecodeCursor(EncodeCursor(seq)), seq);
  }
}

TEST(IdsTest, ForeignCursorsAreRejected) {
  EXPECT_EQ(DecodeCursor(""), std::nullopt);
  EXPECT_EQ(DecodeCursor("12"), std::nullopt);
  EXPECT_EQ(DecodeCursor("c1."), std::nullopt);
  EXPECT_EQ(DecodeCursor("c1.0"), std::nullopt);
  EXPECT_EQ(DecodeCursor("c1.xyz"), std::nullopt);
  EXPECT_EQ(DecodeCursor("c1.1A"), std::nullopt);  // upper case is not ours
  EXPECT_EQ(DecodeCursor("c1.-1"), std::nullopt);
  EXPECT_EQ(DecodeCursor("c1.8000000000000000"), std::nullopt);  // > INT64_MAX
  EXPECT_EQ(DecodeCursor("c1.10000000000000000"), std::nullopt);
  EXPECT_EQ(DecodeCursor("c1.ff"), 255);
}

TEST(IdsTest, Fnv1aMatchesPublishedVectors) {
  // Reference values of 64-bit FNV-1a (Fowler/Noll/Vo test suite).
  EXPECT_EQ(Fnv1a64(AsBytes("")), 0xcbf29ce484222325ULL);
  EXPECT_EQ(Fnv1a64(AsBytes("a")), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(Fnv1a64(AsBytes("foobar")), 0x85944171f73967e8ULL);
}

TEST(IdsTest, EtagIsQuotedAndFollowsTheContent) {
  const std::string a = ContentEtag(AsBytes("hello"));
  EXPECT_EQ(a.front(), '"');
  EXPECT_EQ(a.back(), '"');
  EXPECT_TRUE(std::regex_match(a, std::regex(R"("[0-9a-f]{16}-5")"))) << a;
  EXPECT_EQ(a, ContentEtag(AsBytes("hello")));
  EXPECT_NE(a, ContentEtag(AsBytes("hellp")));
  EXPECT_EQ(ContentEtag({}), "\"cbf29ce484222325-0\"");
}

}  // namespace
}  // namespace utcell::storage
