#include "api/scan_json.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "api/part_json.h"

namespace utcell::api {
namespace {

std::shared_ptr<const parts::Part> PaperBox() {
  auto decoded = DecodePart(nlohmann::json::parse(R"({
    "name": "box", "material": "pmma",
    "shape": {"type": "semi_enclosed_box", "length_mm": 520, "width_mm": 500,
              "height_mm": 400, "thickness_mm": 12}})"));
  return decoded.part;
}

nlohmann::json Job(nlohmann::json scan) {
  return {{"mode", "plan"}, {"part_id", "p"}, {"scan", std::move(scan)}};
}

TEST(ScanJson, DecodesThePapersBoxScan) {
  auto part = PaperBox();
  auto request = Job({{"surface", "x+"},
                      {"region_mm", {{"u", {150, 350}}, {"v", {150, 250}}}},
                      {"pattern", "zigzag"},
                      {"scan_axis", "u"},
                      {"step_pitch_mm", 0.5},
                      {"sampling_pitch_mm", 0.5},
                      {"speed_mm_per_s", 50}});
  Validator v(request);
  auto scan = DecodeScan(v, request, *part);
  ASSERT_TRUE(scan) << v.errors()[0].pointer << " " << v.errors()[0].message;
  auto estimate = EstimateAndCheck(*scan, *part, {});
  EXPECT_EQ(estimate.points, 401 * 201);
  EXPECT_EQ(EstimateJson(estimate)["points"], 80601);
}

TEST(ScanJson, ErrorsNameTheirFields) {
  auto part = PaperBox();
  auto request = Job({{"surface", "z+"},
                      {"step_pitch_mm", -1},
                      {"sampling_pitch_mm", "fine"},
                      {"patern", "zigzag"}});
  Validator v(request);
  EXPECT_FALSE(DecodeScan(v, request, *part));
  std::vector<std::string> pointers;
  for (const auto& e : v.errors()) pointers.push_back(e.pointer);
  EXPECT_THAT(pointers, ::testing::UnorderedElementsAre(
                            "/scan/patern", "/scan/surface",
                            "/scan/step_pitch_mm", "/scan/sampling_pitch_mm"));
  auto outside = Job({{"surface", "x+"},
                      {"region_mm", {{"u", {-10, 100}}, {"v", {0, 100}}}},
                      {"step_pitch_mm", 1},
                      {"sampling_pitch_mm", 1}});
  Validator w(outside);
  EXPECT_FALSE(DecodeScan(w, outside, *part));
  EXPECT_EQ(w.errors()[0].pointer, "/scan/region_mm/u");
}

TEST(ScanJson, BillionsOfPointsAreRefusedWithTheEstimate) {
  auto part = PaperBox();
  auto request = Job({{"surface", "x+"},
                      {"step_pitch_mm", 0.001},
                      {"sampling_pitch_mm", 0.001}});
  Validator v(request);
  auto scan = DecodeScan(v, request, *part);
  ASSERT_TRUE(scan);
  try {
    EstimateAndCheck(*scan, *part, {.max_points = 5'000'000});
    FAIL();
  } catch (const ApiError& e) {
    EXPECT_EQ(e.status(), 422);
    EXPECT_GT(e.members()["estimate"]["points"].get<int64_t>(),
              100'000'000'000LL);
  }
}

}  // namespace
}  // namespace utcell::api
