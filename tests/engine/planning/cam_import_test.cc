#include "engine/planning/cam_import.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "engine/core/errors.h"

namespace utcell::planning {
namespace {

template <class F>
InvalidArgument CatchInvalid(F&& f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e;
  }
  ADD_FAILURE() << "no InvalidArgument thrown";
  return InvalidArgument("", "");
}

bool Contains(const InvalidArgument& e, const std::string& text) {
  return std::string(e.what()).find(text) != std::string::npos;
}

TEST(CamImportTest, ParsesCommaSeparatedWithHeader) {
  const std::vector<CamPoint> points = ParseCamCsv(
      "x,y,z,tx,ty,tz\n"
      "1,2,3,0,0,1\n"
      "4.5, -6e1 , +7.25,0,1,0\n");
  ASSERT_EQ(points.size(), 2u);
  EXPECT_EQ(points[0].p_W, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(points[0].n_W, Eigen::Vector3d(0, 0, 1));
  EXPECT_EQ(points[1].p_W, Eigen::Vector3d(4.5, -60, 7.25));
  EXPECT_EQ(points[1].n_W, Eigen::Vector3d(0, 1, 0));
}

TEST(CamImportTest, AcceptsEverySeparatorCommentsBlankLinesAndCrlf) {
  const std::string text =
      "# exported by CAM\r\n"
      "\r\n"
      "1;2;3;0;0;1\r\n"
      "1\t2\t3\t0\t0\t1\n"
      "   1   2 3  0 0 1   \n"
      "1, 2, 3, 0, 0, 1  # trailing comment\n"
      "\t\n"
      "1 ,2 ,3 ,0 ,0 ,1";  // no final newline
  const std::vector<CamPoint> points = ParseCamCsv(text);
  ASSERT_EQ(points.size(), 5u);
  for (const CamPoint& p : points) {
    EXPECT_EQ(p.p_W, Eigen::Vector3d(1, 2, 3));
    EXPECT_EQ(p.n_W, Eigen::Vector3d(0, 0, 1));
  }
}

TEST(CamImportTest, NormalisesNormals) {
  const std::vector<CamPoint> points =
      ParseCamCsv("0 0 0 0 0 2\n0 0 0 1 1 0\n0 0 0 3e-3 -4e-3 0\n");
  ASSERT_EQ(points.size(), 3u);
  EXPECT_EQ(points[0].n_W, Eigen::Vector3d(0, 0, 1));
  EXPECT_NEAR(
      (points[1].n_W - Eigen::Vector3d(1, 1, 0) / std::sqrt(2.0)).norm(), 0.0,
      1e-15);
  EXPECT_NEAR((points[2].n_W - Eigen::Vector3d(0.6, -0.8, 0)).norm(), 0.0,
              1e-15);
  for (const CamPoint& p : points) EXPECT_NEAR(p.n_W.norm(), 1.0, 1e-15);
}

TEST(CamImportTest, ErrorsNameTheLine) {
  struct Case {
    std::string text;
    std::string field;
    std::string message;
  };
  const Case cases[] = {
      {"x,y,z,tx,ty,tz\n1,2,3,0,0,1\n1,2,3,0,0\n", "line 3", "found 5"},
      {"1,2,3,0,0,1,7\n", "line 1", "more than 6"},
      {"# c\n\n1,2,3,0,0,1\n1,2,abc,0,0,1\n", "line 4", "'abc'"},
      {"1,2,3,0,0,1\n1,2,3,0,0,1\nx,y,z,tx,ty,tz\n", "line 3", "not a number"},
      {"1,2,,0,0,1\n", "line 1", "value z"},
      {"1,2,3,0,0,1\n1,nan,3,0,0,1\n", "line 2", "not a finite"},
      {"1,2,3,0,0,1\n1,2,3,inf,0,1\n", "line 2", "not a finite"},
      {"1,2,3,0,0,0\n", "line 1", "zero length"},
      {"1,2,3,1e-9,0,0\n", "line 1", "zero length"},
      {"1e7,2,3,0,0,1\n", "line 1", "out of range"},
      {"1;2;3;0;0;1\n1;2,5;3;0;0;1\n", "line 2", "'2,5'"},
      {"", "points", "no trajectory point"},
      {"x,y,z,tx,ty,tz\n# nothing else\n", "points", "no trajectory point"},
  };
  for (const Case& c : cases) {
    const InvalidArgument e = CatchInvalid([&] { ParseCamCsv(c.text); });
    EXPECT_EQ(e.field(), c.field) << c.text;
    EXPECT_TRUE(Contains(e, c.message)) << c.text << " → " << e.what();
  }
}

TEST(CamImportTest, MaxPointsEnforcedBeforeTheOutputGrows) {
  std::string text;
  for (int i = 0; i < 1000; ++i) text += "# padding\n";
  text += "0 0 0 0 0 1\n1 0 0 0 0 1\n";
  const std::vector<CamPoint> ok = ParseCamCsv(text, 2);
  EXPECT_EQ(ok.size(), 2u);
  EXPECT_LE(ok.capacity(), 2u);  // reserved by the cap, not by the line count

  // The third point trips the cap before the garbage on the next line is read.
  text += "2 0 0 0 0 1\nnot a point\n";
  const InvalidArgument e = CatchInvalid([&] { ParseCamCsv(text, 2); });
  EXPECT_EQ(e.field(), "points");
  EXPECT_TRUE(Contains(e, "more than 2 points")) << e.what();
}

TEST(CamImportTest, FromArraysValidatesAndNormalises) {
  const std::vector<std::array<double, 6>> input = {{1, 2, 3, 0, 0, 5},
                                                    {4, 5, 6, 0, -3, 4}};
  const std::vector<CamPoint> points = CamPointsFromArrays(input);
  ASSERT_EQ(points.size(), 2u);
  EXPECT_EQ(points[0].n_W, Eigen::Vector3d(0, 0, 1));
  EXPECT_NEAR((points[1].n_W - Eigen::Vector3d(0, -0.6, 0.8)).norm(), 0.0,
              1e-15);
  EXPECT_EQ(points[1].p_W, Eigen::Vector3d(4, 5, 6));
}

TEST(CamImportTest, FromArraysErrorsNameTheIndex) {
  std::vector<std::array<double, 6>> input(5, {0, 0, 0, 0, 0, 1});
  input[3] = {0, 0, 0, 0, 0, 0};
  InvalidArgument e = CatchInvalid([&] { CamPointsFromArrays(input); });
  EXPECT_EQ(e.field(), "points[3]");
  EXPECT_TRUE(Contains(e, "zero length")) << e.what();

  input[3] = {0, 0, 0, 0, 0, 1};
  input[2][1] = std::nan("");
  e = CatchInvalid([&] { CamPointsFromArrays(input); });
  EXPECT_EQ(e.field(), "points[2]");
  EXPECT_TRUE(Contains(e, "value y")) << e.what();

  input[2][1] = -INFINITY;
  e = CatchInvalid([&] { CamPointsFromArrays(input); });
  EXPECT_EQ(e.field(), "points[2]");

  input[2][1] = 0.0;
  e = CatchInvalid([&] { CamPointsFromArrays(input, 4); });
  EXPECT_EQ(e.field(), "points");
  EXPECT_TRUE(Contains(e, "more than 4 points")) << e.what();

  e = CatchInvalid([&] { CamPointsFromArrays({}); });
  EXPECT_EQ(e.field(), "points");
  EXPECT_TRUE(Contains(e, "empty")) << e.what();
}

}  // namespace
}  // namespace utcell::planning
