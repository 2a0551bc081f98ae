#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "engine/imaging/plot.h"
#include "engine/ultrasound/beam.h"

namespace utcell::imaging {

/// The sound field |p| of a probe in the x–z plane (seed 000 Fig. 12): z along
/// the beam (horizontal axis), x lateral (vertical axis), both in mm.
struct BeamFieldSpec {
  ultrasound::Probe probe;
  ultrasound::Material medium;
  ultrasound::MgbSet set = ultrasound::MgbSet::k15;
  double z_min_mm = 5.0;
  double z_max_mm = 150.0;
  double half_width_mm = 15.0;
  int z_samples = 580;
  int x_samples = 121;
};

/// |p| / (rho c v0) on the grid: values[r * z_samples + c] at x_r (r = 0:
/// −half_width, cell centres) and z_c. Throws
/// InvalidArgument("z_min_mm"/"z_max_mm"/
/// "half_width_mm"/"z_samples"/"x_samples") for an empty or oversized grid
/// (samples 2–4000 each), plus the beam model's own errors.
struct BeamField {
  int rows = 0;  // x samples
  int cols = 0;  // z samples
  std::vector<double> values;
  double max_value = 0.0;
};
BeamField ComputeBeamField(const BeamFieldSpec& spec);

/// The picture: colour map of |p| (range 0 … max), axes in mm, colour bar "|p|
/// / rho c v0", a title naming the probe, and the near-field length marked by a
/// tick label in the title. Same throws as ComputeBeamField and RenderHeatMap.
cv::Mat RenderBeamField(const BeamFieldSpec& spec,
                        Palette palette = Palette::kViridis,
                        int data_width_px = 900);

/// RenderBeamField encoded as PNG.
std::vector<std::uint8_t> BeamFieldPng(const BeamFieldSpec& spec,
                                       Palette palette = Palette::kViridis,
                                       int data_width_px = 900);

}  // namespace utcell::imaging
