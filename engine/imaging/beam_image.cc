#include "engine/imaging/beam_image.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/imaging/png.h"

namespace utcell::imaging {

BeamField ComputeBeamField(const BeamFieldSpec& spec) {
  if (!(spec.z_min_mm >= 0.0) || !std::isfinite(spec.z_min_mm)) {
    throw InvalidArgument("z_min_mm",
                          "z_min_mm must be a finite distance >= 0");
  }
  if (!(spec.z_max_mm > spec.z_min_mm) || !std::isfinite(spec.z_max_mm)) {
    throw InvalidArgument("z_max_mm", "z_max_mm must exceed z_min_mm");
  }
  if (!(spec.half_width_mm > 0.0) || !std::isfinite(spec.half_width_mm)) {
    throw InvalidArgument("half_width_mm", "half_width_mm must be > 0");
  }
  if (spec.z_samples < 2 || spec.z_samples > 4000) {
    throw InvalidArgument("z_samples", "z_samples must lie in [2, 4000]");
  }
  if (spec.x_samples < 2 || spec.x_samples > 4000) {
    throw InvalidArgument("x_samples", "x_samples must lie in [2, 4000]");
  }
  const ultrasound::MgbBeam beam(spec.probe, spec.medium, spec.set);
  BeamField field;
  field.rows = spec.x_samples;
  field.cols = spec.z_samples;
  field.values.resize(static_cast<std::size_t>(field.rows) * field.cols);
  std::vector<double> xs(field.rows);
  const double dx = 2.0 * spec.half_width_mm / field.rows;
  for (int r = 0; r < field.rows; ++r)
    xs[r] = -spec.half_width_mm + (r + 0.5) * dx;
  const double y0[] = {0.0};
  std::vector<std::complex<double>> scratch(ultrasound::kMaxMgbTerms *
                                            (xs.size() + 1));
  std::vector<std::complex<double>> column(xs.size());
  const double dz = (spec.z_max_mm - spec.z_min_mm) / field.cols;
  for (int c = 0; c < field.cols; ++c) {
    const double z = spec.z_min_mm + (c + 0.5) * dz;
    ultrasound::MgbBeam::EvaluateGrid(beam.Plane(z), xs, y0, scratch, column);
    for (int r = 0; r < field.rows; ++r) {
      const double v = std::abs(column[r]);
      field.values[static_cast<std::size_t>(r) * field.cols + c] = v;
      field.max_value = std::max(field.max_value, v);
    }
  }
  return field;
}

cv::Mat RenderBeamField(const BeamFieldSpec& spec, Palette palette,
                        int data_width_px) {
  const BeamField field = ComputeBeamField(spec);
  HeatMap map;
  map.rows = field.rows;
  map.cols = field.cols;
  map.values = field.values;
  map.x_min_mm = spec.z_min_mm;
  map.x_max_mm = spec.z_max_mm;
  map.y_min_mm = -spec.half_width_mm;
  map.y_max_mm = spec.half_width_mm;
  map.palette = palette;
  map.value_min = 0.0;
  map.value_max = field.max_value > 0.0 ? field.max_value : 1.0;
  char title[160];
  std::snprintf(title, sizeof title,
                "Sound field |p|, %.2f MHz, D = %.1f mm in %s (N = %.1f mm)",
                spec.probe.frequency_mhz, spec.probe.element_diameter_mm,
                spec.medium.name.c_str(),
                ultrasound::NearFieldLengthMm(spec.probe, spec.medium));
  map.title = title;
  map.unit_label = "|p|/rho c v0";
  map.x_label = "z (mm)";
  map.y_label = "x (mm)";
  map.data_width_px = data_width_px;
  return RenderHeatMap(map);
}

std::vector<std::uint8_t> BeamFieldPng(const BeamFieldSpec& spec,
                                       Palette palette, int data_width_px) {
  return EncodePng(RenderBeamField(spec, palette, data_width_px));
}

}  // namespace utcell::imaging
