#include "engine/imaging/beam_image.h"

#include <gtest/gtest.h>

#include "engine/core/errors.h"
#include "engine/imaging/png.h"

namespace utcell::imaging {
namespace {

BeamFieldSpec PaperSpec() {
  BeamFieldSpec spec;
  spec.probe = {2.25, 12.7};
  spec.medium = *ultrasound::FindMaterial("water");
  return spec;
}

TEST(BeamImageTest, FieldPeaksNearTheLastMaximumOnAxis) {
  BeamFieldSpec spec = PaperSpec();
  spec.x_samples = 61;  // odd: row 30 is centred on x ≈ 0
  const BeamField field = ComputeBeamField(spec);
  ASSERT_EQ(field.rows, 61);
  ASSERT_EQ(field.cols, 580);
  // On-axis row, beyond 40 mm (where the MGB is accurate): maximum near 61 mm.
  const double dz = (spec.z_max_mm - spec.z_min_mm) / field.cols;
  int best = 0;
  double best_value = 0.0;
  for (int c = 0; c < field.cols; ++c) {
    const double z = spec.z_min_mm + (c + 0.5) * dz;
    const double v = field.values[30 * field.cols + c];
    if (z > 40.0 && v > best_value) best_value = v, best = c;
  }
  EXPECT_NEAR(spec.z_min_mm + (best + 0.5) * dz, 61.1, 1.0);
  EXPECT_NEAR(best_value, 2.0, 0.02);
  // Symmetric in x.
  EXPECT_NEAR(field.values[10 * field.cols + 300],
              field.values[50 * field.cols + 300], 1e-12);
}

TEST(BeamImageTest, PngDecodesWithMmAspect) {
  const std::vector<std::uint8_t> png = BeamFieldPng(PaperSpec());
  const cv::Mat img = DecodePng(png);
  ASSERT_FALSE(img.empty());
  // 145 mm × 30 mm at 900 px: data region 900 × 186 px, plus margins.
  EXPECT_EQ(img.cols, 80 + 900 + 110);
  EXPECT_EQ(img.rows, 50 + 186 + 60);
  EXPECT_NE(img.at<cv::Vec3b>(50 + 93, 80 + 300), cv::Vec3b(255, 255, 255));
}

TEST(BeamImageTest, RejectsBadSpecs) {
  BeamFieldSpec spec = PaperSpec();
  spec.z_max_mm = spec.z_min_mm;
  EXPECT_THROW(ComputeBeamField(spec), InvalidArgument);
  spec = PaperSpec();
  spec.x_samples = 1;
  EXPECT_THROW(ComputeBeamField(spec), InvalidArgument);
}

}  // namespace
}  // namespace utcell::imaging
