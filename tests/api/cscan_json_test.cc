#include "api/cscan_json.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <string_view>

namespace utcell::api {
namespace {

imaging::Cscan Grid() {
  imaging::Cscan c;
  c.quantity = imaging::Quantity::kAmplitudeDb;
  c.grid = {.u0_mm = 150,
            .v0_mm = 20,
            .pitch_u_mm = 0.5,
            .pitch_v_mm = 0.75,
            .width = 3,
            .height = 2};
  c.values = {0.0,  -1.23456, std::numeric_limits<double>::quiet_NaN(),
              -6.5, 0.25,     1e-9};
  return c;
}

// A bound on one row's text: 24 characters a value and its comma.
std::size_t RowBytesBound(const imaging::Cscan& c) {
  return 64 + 24 * static_cast<std::size_t>(c.grid.width);
}

TEST(CscanJsonTest, HasTheApiFieldsWithRowsAlongVAndNullForNoData) {
  const nlohmann::json j = CscanJson(Grid());
  EXPECT_EQ(j["quantity"], "amplitude");
  EXPECT_EQ(j["unit"], "dB");
  EXPECT_EQ(j["u0_mm"], 150.0);
  EXPECT_EQ(j["v0_mm"], 20.0);
  EXPECT_EQ(j["pitch_u_mm"], 0.5);
  EXPECT_EQ(j["pitch_v_mm"], 0.75);
  EXPECT_EQ(j["width"], 3);
  EXPECT_EQ(j["height"], 2);
  ASSERT_EQ(j["values"].size(), 2u);
  ASSERT_EQ(j["values"][0].size(), 3u);
  EXPECT_NEAR(j["values"][0][1].get<double>(), -1.2346, 1e-12);
  EXPECT_TRUE(j["values"][0][2].is_null());
  EXPECT_EQ(j["values"][1][0], -6.5);
}

// In pieces, a row at a time: the whole document's compact text, whatever
// the piece size; a grid with many rows, one with none.
TEST(CscanJsonTest, WrittenInPiecesItIsTheWholeDocumentsText) {
  imaging::Cscan big;
  big.quantity = imaging::Quantity::kTimeOfFlightUs;
  big.grid = {.u0_mm = -3,
              .v0_mm = 0,
              .pitch_u_mm = 0.75,
              .pitch_v_mm = 0.75,
              .width = 7,
              .height = 300};
  for (int i = 0; i < 7 * 300; ++i)
    big.values.push_back(i % 13 == 0 ? std::nan("") : 16.0 + 1e-3 * i);
  imaging::Cscan empty = Grid();
  empty.grid.height = 0;
  empty.values.clear();
  for (const imaging::Cscan& c : {Grid(), big, empty}) {
    const std::string whole = CscanJson(c).dump();
    for (const std::size_t piece_bytes :
         {std::size_t{1}, std::size_t{100}, std::size_t{1} << 20}) {
      std::string text;
      std::size_t pieces = 0, longest = 0;
      WriteCscanJson(
          c,
          [&](std::string_view p) {
            text += p;
            ++pieces;
            longest = std::max(longest, p.size());
          },
          piece_bytes);
      EXPECT_EQ(text, whole) << piece_bytes;
      // A piece is at most the size asked and one row.
      EXPECT_LE(longest, piece_bytes + RowBytesBound(c));
    }
  }
}

TEST(CscanJsonTest, RoundTripsToTheSameGrid) {
  const imaging::Cscan back = CscanFromJson(CscanJson(Grid()));
  EXPECT_EQ(back.quantity, imaging::Quantity::kAmplitudeDb);
  EXPECT_EQ(back.grid.width, 3);
  EXPECT_EQ(back.grid.height, 2);
  EXPECT_EQ(back.grid.pitch_v_mm, 0.75);
  EXPECT_TRUE(std::isnan(back.at(2, 0)));
  EXPECT_NEAR(back.at(1, 0), -1.2346, 1e-12);
  EXPECT_EQ(back.at(0, 1), -6.5);
  imaging::Cscan tof = Grid();
  tof.quantity = imaging::Quantity::kTimeOfFlightUs;
  EXPECT_EQ(CscanFromJson(CscanJson(tof)).quantity,
            imaging::Quantity::kTimeOfFlightUs);
}

TEST(CscanJsonTest, RefusesInconsistentDocuments) {
  nlohmann::json j = CscanJson(Grid());
  j["height"] = 3;
  EXPECT_THROW(CscanFromJson(j), std::invalid_argument);
  j = CscanJson(Grid());
  j["values"][1].erase(0);
  EXPECT_THROW(CscanFromJson(j), std::invalid_argument);
  j = CscanJson(Grid());
  j.erase("u0_mm");
  EXPECT_ANY_THROW(CscanFromJson(j));
}

TEST(CscanJsonTest, IndicationsCarryBothSizes) {
  imaging::IndicationReport report;
  report.reference = -0.01;
  imaging::Indication i;
  i.center_u_mm = 270.1;
  i.center_v_mm = 199.9;
  i.extent_u_mm = 9;
  i.extent_v_mm = 8.5;
  i.equivalent_diameter_mm = 4.99;
  i.equivalent_diameter_6db_mm = 0;
  i.area_mm2 = 19.56;
  i.drop_db = 5.06;
  report.items.push_back(i);
  const nlohmann::json j = IndicationsJson(report);
  ASSERT_EQ(j["items"].size(), 1u);
  const auto& item = j["items"][0];
  EXPECT_EQ(item["center_mm"][0], 270.1);
  EXPECT_EQ(item["center_mm"][1], 199.9);
  EXPECT_EQ(item["extent_mm"][1], 8.5);
  EXPECT_EQ(item["equivalent_diameter_mm"], 4.99);
  EXPECT_EQ(item["equivalent_diameter_6db_mm"], 0.0);
  EXPECT_EQ(item["drop_db"], 5.06);
  EXPECT_EQ(item["area_mm2"], 19.56);
  EXPECT_EQ(j["reference_db"], -0.01);
}

TEST(CscanJsonTest, ParsesQuantities) {
  EXPECT_EQ(ParseCscanQuantity("amplitude"), imaging::Quantity::kAmplitudeDb);
  EXPECT_EQ(ParseCscanQuantity("tof"), imaging::Quantity::kTimeOfFlightUs);
  EXPECT_EQ(ParseCscanQuantity("phase"), std::nullopt);
}

}  // namespace
}  // namespace utcell::api
