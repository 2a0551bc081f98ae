#include "engine/imaging/indications.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/require.h"

namespace utcell::imaging {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kRadialStepMm = 0.05;
constexpr double kMaxDiameterMm = 1000.0;

ultrasound::BeamDefect Disc(double diameter_mm, double offset_mm, double z_mm,
                            double tau) {
  ultrasound::BeamDefect d;
  d.shape = ultrasound::BeamDefect::Shape::kDisc;
  d.z_mm = z_mm;
  d.center_x_mm = offset_mm;
  d.center_y_mm = 0.0;
  d.diameter_mm = diameter_mm;
  d.transmission = tau;
  return d;
}

}  // namespace

BeamSizer::BeamSizer(const ultrasound::ShadowKernel& kernel,
                     double defect_transmission)
    : kernel_(&kernel), tau_(defect_transmission) {
  if (!(std::isfinite(tau_) && tau_ >= 0.0 && tau_ < 1.0)) {
    std::ostringstream msg;
    msg << "defect_transmission = " << tau_
        << " must lie in [0, 1): a transparent defect casts no shadow";
    throw InvalidArgument("defect_transmission", msg.str());
  }
  if (kernel.cells_per_side() <= 0 || std::abs(kernel.total_weight()) == 0.0) {
    throw InvalidArgument("kernel",
                          "the shadow kernel is empty; take one from the "
                          "job's ThroughTransmissionModel");
  }
  // Last radius at which more than 0.5 % of the weight lies outside the disc.
  const double step = 0.1;
  const double r_max = kernel.half_width_mm();
  double last_outside = 0.0;
  for (double r = step; r <= r_max; r += step) {
    const ultrasound::BeamDefect d = Disc(2.0 * r, 0.0, kernel.z_mm(), 0.0);
    const std::complex<double> f =
        kernel.BlockedWeight(d) / kernel.total_weight();
    if (std::abs(1.0 - f) > 0.005) last_outside = r;
  }
  support_radius_mm_ = std::min(r_max, last_outside + step);
}

double BeamSizer::Ratio(double diameter_mm, double offset_mm) const {
  if (!(diameter_mm > 0.0)) return 1.0;
  const ultrasound::BeamDefect d =
      Disc(diameter_mm, std::abs(offset_mm), kernel_->z_mm(), tau_);
  return std::abs(kernel_->ShadowFactor(d));
}

double BeamSizer::IntegratedLossMm2(double diameter_mm) const {
  if (!(diameter_mm > 0.0)) return 0.0;
  // Trapezoid in r of 2π r (1 − ratio); beyond D/2 + 2 R_s the loss is below
  // the sizing's noise (< 0.5 % of the beam weight is that far out).
  const double r_end = 0.5 * diameter_mm + 2.0 * support_radius_mm_;
  const int n = static_cast<int>(std::ceil(r_end / kRadialStepMm));
  const double dr = r_end / n;
  double sum = 0.0;
  for (int i = 1; i <= n; ++i) {  // r = 0 contributes 0
    const double r = i * dr;
    const double w = (i == n ? 0.5 : 1.0) * 2.0 * kPi * r;
    sum += w * (1.0 - Ratio(diameter_mm, r));
  }
  return sum * dr;
}

double BeamSizer::DiameterForLoss(double loss_mm2) const {
  if (!std::isfinite(loss_mm2)) {
    throw InvalidArgument("loss_mm2", "the integrated loss must be finite");
  }
  if (loss_mm2 <= 0.0) return 0.0;
  double lo = 0.0, hi = 2.0 * std::sqrt(loss_mm2 / kPi) + 1.0;
  while (IntegratedLossMm2(hi) < loss_mm2) {
    lo = hi;
    hi *= 2.0;
    if (hi > kMaxDiameterMm) {
      std::ostringstream msg;
      msg << "an integrated loss of " << loss_mm2
          << " mm2 is beyond a 1 m disc; check the reference level";
      throw InvalidArgument("loss_mm2", msg.str());
    }
  }
  while (hi - lo > 1e-4) {
    const double mid = 0.5 * (lo + hi);
    (IntegratedLossMm2(mid) < loss_mm2 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

const ultrasound::ShadowKernel& SelectDefectKernel(
    const ultrasound::ThroughTransmissionModel& model, double z_mm) {
  const auto kernels = model.kernels();
  if (kernels.empty()) {
    throw InvalidArgument("defect_planes_mm",
                          "the model has no prepared defect plane; add one to "
                          "defect_planes_mm");
  }
  const ultrasound::ShadowKernel* best = &kernels[0];
  for (const ultrasound::ShadowKernel& k : kernels) {
    if (std::abs(k.z_mm() - z_mm) < std::abs(best->z_mm() - z_mm)) best = &k;
  }
  return *best;
}

namespace {

IndicationReport Analyze(const Cscan& cscan, const BeamSizer& sizer,
                         const IndicationOptions& options, double ref,
                         std::vector<std::uint8_t>* support) {
  const GridSpec& g = cscan.grid;
  const std::size_t n = static_cast<std::size_t>(g.width) * g.height;
  const bool db = cscan.quantity == Quantity::kAmplitudeDb;

  IndicationReport report;
  report.reference = ref;

  // Drop below the reference (dB, > 0 = weaker) and linear loss 1 − A/A_ref.
  std::vector<double> drop(n), loss(n);
  cv::Mat mask(g.height, g.width, CV_8U, cv::Scalar(0));
  for (std::size_t k = 0; k < n; ++k) {
    const double v = cscan.values[k];
    if (!std::isfinite(v)) {
      drop[k] = loss[k] = std::numeric_limits<double>::quiet_NaN();
      continue;
    }
    const double ratio =
        db ? std::pow(10.0, (v - ref) / 20.0) : std::max(v, 0.0) / ref;
    drop[k] = -20.0 * std::log10(std::max(ratio, 1e-12));
    loss[k] = 1.0 - ratio;
    if (drop[k] >= options.threshold_db) {
      mask.data[k] = 1;  // continuous: created with width columns
    }
  }

  cv::Mat labels, stats, centroids;
  const int count = cv::connectedComponentsWithStats(mask, labels, stats,
                                                     centroids, 8, CV_32S);
  const double cell_area = g.pitch_u_mm * g.pitch_v_mm;
  std::vector<int> keep(count, -1);  // component label → indication index
  int kept = 0;
  for (int l = 1; l < count; ++l) {
    if (stats.at<int>(l, cv::CC_STAT_AREA) * cell_area >=
        options.min_area_mm2) {
      keep[l] = kept++;
    }
  }
  if (support != nullptr) support->assign(n, 0);
  if (kept == 0) return report;

  // Share the cells within the margin out to the nearest kept indication: a
  // distance transform from the indications' cells, labelling each cell with
  // its nearest such cell.
  cv::Mat src(g.height, g.width, CV_8U, cv::Scalar(1));
  for (int r = 0; r < g.height; ++r) {
    const int* lr = labels.ptr<int>(r);
    std::uint8_t* sr = src.ptr<std::uint8_t>(r);
    for (int c = 0; c < g.width; ++c) {
      if (lr[c] > 0 && keep[lr[c]] >= 0) sr[c] = 0;
    }
  }
  cv::Mat dist, nearest;
  cv::distanceTransform(src, dist, nearest, cv::DIST_L2, cv::DIST_MASK_5,
                        cv::DIST_LABEL_PIXEL);
  std::vector<int> owner_of_seed;  // nearest-label → indication index
  {
    int max_label = 0;
    for (int r = 0; r < g.height; ++r) {
      const int* nr = nearest.ptr<int>(r);
      for (int c = 0; c < g.width; ++c) max_label = std::max(max_label, nr[c]);
    }
    owner_of_seed.assign(static_cast<std::size_t>(max_label) + 1, -1);
    for (int r = 0; r < g.height; ++r) {
      const int* lr = labels.ptr<int>(r);
      const int* nr = nearest.ptr<int>(r);
      for (int c = 0; c < g.width; ++c) {
        if (lr[c] > 0 && keep[lr[c]] >= 0) owner_of_seed[nr[c]] = keep[lr[c]];
      }
    }
  }
  const double margin_mm = options.support_margin_mm > 0.0
                               ? options.support_margin_mm
                               : sizer.support_radius_mm();
  // Distances are in cells; the finer pitch makes the margin at least
  // margin_mm along both axes.
  const double margin_cells = margin_mm / std::min(g.pitch_u_mm, g.pitch_v_mm);

  struct Acc {
    double loss = 0.0, wsum = 0.0, wu = 0.0, wv = 0.0;
    double max_drop = 0.0;
    int cells = 0, cells_6db = 0;
    int c0 = std::numeric_limits<int>::max(), c1 = -1;
    int r0 = std::numeric_limits<int>::max(), r1 = -1;
    bool truncated = false;
  };
  std::vector<Acc> acc(kept);
  for (int r = 0; r < g.height; ++r) {
    const int* lr = labels.ptr<int>(r);
    const int* nr = nearest.ptr<int>(r);
    const float* dr = dist.ptr<float>(r);
    for (int c = 0; c < g.width; ++c) {
      if (dr[c] > margin_cells) continue;
      const int owner = owner_of_seed[nr[c]];
      if (owner < 0) continue;
      Acc& a = acc[owner];
      const std::size_t k = static_cast<std::size_t>(r) * g.width + c;
      if (support != nullptr) (*support)[k] = 1;
      if (std::isnan(loss[k])) {
        a.truncated = true;
        continue;
      }
      a.loss += loss[k];
      const double w = std::max(0.0, loss[k]);
      a.wsum += w;
      a.wu += w * cscan.u_mm(c);
      a.wv += w * cscan.v_mm(r);
      if (drop[k] >= options.sizing_drop_db) ++a.cells_6db;
      if (lr[c] > 0 && keep[lr[c]] == owner) {
        ++a.cells;
        a.max_drop = std::max(a.max_drop, drop[k]);
        a.c0 = std::min(a.c0, c);
        a.c1 = std::max(a.c1, c);
        a.r0 = std::min(a.r0, r);
        a.r1 = std::max(a.r1, r);
      }
    }
  }
  for (int i = 0; i < kept; ++i) {
    Acc& a = acc[i];
    // The margin reaches past the grid's border.
    const double mu = margin_mm / g.pitch_u_mm, mv = margin_mm / g.pitch_v_mm;
    if (a.c0 - mu < 0.0 || a.c1 + mu > g.width - 1 || a.r0 - mv < 0.0 ||
        a.r1 + mv > g.height - 1) {
      a.truncated = true;
    }
    Indication ind;
    ind.cells = a.cells;
    ind.center_u_mm =
        a.wsum > 0.0 ? a.wu / a.wsum
                     : cscan.u_mm(a.c0) + 0.5 * (a.c1 - a.c0) * g.pitch_u_mm;
    ind.center_v_mm =
        a.wsum > 0.0 ? a.wv / a.wsum
                     : cscan.v_mm(a.r0) + 0.5 * (a.r1 - a.r0) * g.pitch_v_mm;
    ind.extent_u_mm = (a.c1 - a.c0 + 1) * g.pitch_u_mm;
    ind.extent_v_mm = (a.r1 - a.r0 + 1) * g.pitch_v_mm;
    ind.drop_db = a.max_drop;
    ind.integrated_loss_mm2 = a.loss * cell_area;
    ind.area_threshold_mm2 = a.cells * cell_area;
    ind.area_6db_mm2 = a.cells_6db * cell_area;
    ind.equivalent_diameter_6db_mm = std::sqrt(4.0 * ind.area_6db_mm2 / kPi);
    ind.moment_diameter_mm =
        std::sqrt(4.0 * std::max(0.0, ind.integrated_loss_mm2) / kPi);
    ind.equivalent_diameter_mm = sizer.DiameterForLoss(ind.integrated_loss_mm2);
    ind.area_mm2 =
        0.25 * kPi * ind.equivalent_diameter_mm * ind.equivalent_diameter_mm;
    ind.truncated = a.truncated;
    report.items.push_back(ind);
  }
  std::sort(report.items.begin(), report.items.end(),
            [](const Indication& x, const Indication& y) {
              return x.integrated_loss_mm2 > y.integrated_loss_mm2;
            });
  return report;
}

}  // namespace

IndicationReport FindIndications(const Cscan& cscan, const BeamSizer& sizer,
                                 const IndicationOptions& options) {
  const GridSpec& g = cscan.grid;
  ValidateGridSpec(g);
  if (cscan.quantity == Quantity::kTimeOfFlightUs) {
    throw InvalidArgument("quantity",
                          "indications need an amplitude C-scan, not tof");
  }
  const std::size_t n = static_cast<std::size_t>(g.width) * g.height;
  if (cscan.values.size() != n) {
    throw InvalidArgument(
        "values", "the C-scan holds " + std::to_string(cscan.values.size()) +
                      " values for " + std::to_string(n) + " cells");
  }
  RequirePositive(options.threshold_db, "threshold_db");
  RequireNonNegative(options.min_area_mm2, "min_area_mm2");
  RequirePositive(options.sizing_drop_db, "sizing_drop_db");
  RequireNonNegative(options.support_margin_mm, "support_margin_mm");
  const bool db = cscan.quantity == Quantity::kAmplitudeDb;
  auto check_reference = [db](double ref) {
    if (!std::isfinite(ref) || (!db && ref <= 0.0)) {
      std::ostringstream msg;
      msg << "reference = " << ref << " must be finite"
          << (db ? "" : " and > 0 % FSH");
      throw InvalidArgument("reference", msg.str());
    }
  };
  if (options.reference) {
    check_reference(*options.reference);
    return Analyze(cscan, sizer, options, *options.reference, nullptr);
  }
  const double median = FiniteMedian(cscan.values);
  if (std::isnan(median)) {
    throw InvalidArgument("values", "the C-scan has no finite cell");
  }
  check_reference(median);
  // The loss integral over a beam-wide margin is sensitive to the reference
  // (0.01 dB over 700 mm² is 0.8 mm² of loss), and the shadows' tails pull
  // the median of the whole grid down. So the sound area is taken again,
  // outside every indication's margin, and the segmentation redone with its
  // median.
  std::vector<std::uint8_t> support;
  IndicationReport first = Analyze(cscan, sizer, options, median, &support);
  if (first.items.empty()) return first;
  std::vector<double> sound;
  sound.reserve(n);
  for (std::size_t k = 0; k < n; ++k) {
    if (!support[k] && std::isfinite(cscan.values[k])) {
      sound.push_back(cscan.values[k]);
    }
  }
  if (sound.size() < 16) return first;  // no sound area left: keep the median
  const double ref = FiniteMedian(sound);
  check_reference(ref);
  return Analyze(cscan, sizer, options, ref, nullptr);
}

}  // namespace utcell::imaging
