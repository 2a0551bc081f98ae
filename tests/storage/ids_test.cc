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

TEST(IdsTest, ContentHashIsXxh3InPiecesOrAtOnce) {
  // XXH3-64 with seed 0 of "" (the reference implementation's vector).
  EXPECT_EQ(ContentHash64(AsBytes("")), 0x2D06800538D394C2ULL);
  // Pieces of every cut give the hash of the whole, across XXH3's internal
  // block and stripe sizes.
  std::string text;
  for (int i = 0; i < 5000; ++i) text += static_cast<char>('a' + (i * 7) % 26);
  const auto whole = AsBytes(text);
  const std::uint64_t at_once = ContentHash64(whole);
  for (const std::size_t cut : {0u, 1u, 63u, 64u, 240u, 1024u, 4999u, 5000u}) {
    ContentHash h;
    h.Update(whole.subspan(0, cut));
    h.Update({});
    h.Update(whole.subspan(cut));
    EXPECT_EQ(h.Digest(), at_once) << cut;
  }
  std::string changed = text;
  changed[2500] ^= 1;
  EXPECT_NE(ContentHash64(AsBytes(changed)), at_once);
  ContentHash empty;
  EXPECT_EQ(empty.Digest(), ContentHash64({}));
}

TEST(IdsTest, EtagIsQuotedAndFollowsTheContent) {
  const std::string a = ContentEtag(AsBytes("hello"));
  EXPECT_EQ(a.front(), '"');
  EXPECT_EQ(a.back(), '"');
  EXPECT_TRUE(std::regex_match(a, std::regex(R"("[0-9a-f]{16}-5")"))) << a;
  EXPECT_EQ(a, ContentEtag(AsBytes("hello")));
  EXPECT_NE(a, ContentEtag(AsBytes("hellp")));
  EXPECT_EQ(ContentEtag({}), "\"2d06800538d394c2-0\"");
}

}  // namespace
}  // namespace utcell::storage
