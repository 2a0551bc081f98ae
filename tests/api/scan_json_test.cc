#include "api/scan_json.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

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

// The plan spec of `request` checked on `part`, as POST /jobs admits it.
std::optional<PlanJobSpec> DecodeScan(Validator& v,
                                      const nlohmann::json& request,
                                      const parts::Part& part) {
  (void)request;  // the validator's root
  PlanJobSpec spec;
  const bool decoded = DecodeJobSpec(v, spec);
  if (!CheckScanOnPart(v, spec.scan, part) || !decoded) return std::nullopt;
  return spec;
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

// Past 10^7 lines the estimate is computed in doubles (O(1), nothing
// allocated): the 422 still carries it, marked approximate, and a pitch of
// 1e-300 saturates at DBL_MAX instead of overflowing.
TEST(ScanJson, PitchesGivingBeyondTenMillionLinesStillCarryTheEstimate) {
  auto part = PaperBox();
  for (double pitch : {1e-9, 1e-300}) {
    auto request = Job({{"surface", "x+"},
                        {"region_mm", {{"u", {150, 350}}, {"v", {150, 250}}}},
                        {"step_pitch_mm", pitch},
                        {"sampling_pitch_mm", pitch}});
    Validator v(request);
    auto scan = DecodeScan(v, request, *part);
    ASSERT_TRUE(scan) << pitch;
    try {
      EstimateAndCheck(*scan, *part, {});
      FAIL() << pitch;
    } catch (const ApiError& e) {
      EXPECT_EQ(e.status(), 422);
      const nlohmann::json& estimate = e.members()["estimate"];
      EXPECT_EQ(estimate["approximate"], true);
      ASSERT_TRUE(estimate["points"].is_number()) << estimate.dump();
      ASSERT_TRUE(estimate["ascan_bytes"].is_number()) << estimate.dump();
      // 200 mm x 100 mm: (100 / p + 1) lines of (200 / p + 1) points.
      const double expected = (100 / pitch + 1) * (200 / pitch + 1);
      if (std::isfinite(expected)) {
        EXPECT_NEAR(estimate["points"].get<double>(), expected,
                    1e-6 * expected);
      } else {
        EXPECT_EQ(estimate["points"].get<double>(),
                  std::numeric_limits<double>::max());
      }
    }
  }
}

}  // namespace
}  // namespace utcell::api
