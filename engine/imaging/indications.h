#pragma once

#include <optional>
#include <vector>

#include "engine/imaging/cscan.h"
#include "engine/ultrasound/shadow.h"
#include "engine/ultrasound/through_transmission.h"

namespace utcell::imaging {

/// Beam-aware sizing of through-transmission indications.
///
/// Model (the one the emulator's physics uses, ultrasound/shadow.h): with the
/// probes coaxial and scanned together, a flat defect of indicator χ in a plane
/// normal to the beam turns the received amplitude at scan position s into
///   A(s) / A_ref = |1 − (1 − τ) ∫ χ(x) ŵ(x − s) dx|,
/// ŵ = p_T p_R / ∫ p_T p_R the beam pair's normalised lateral weight at the
/// defect plane (∫ ŵ = 1) and τ the defect's pressure transmission. So the
/// C-scan loss 1 − A/A_ref is, to first order, the defect's shadow χ blurred
/// by ŵ, and its integral over the scan plane (the zeroth moment, which a
/// convolution with a unit-integral kernel preserves) is (1 − τ) × the
/// defect's area, whatever the beam. The −6 dB contour, in contrast, follows
/// the defect's edge only where the defect is much wider than ŵ: a defect no
/// wider than the beam never blocks half of it and shows no −6 dB region.
///
/// The inversion: measure the integrated loss L = Σ (1 − A/A_ref) · cell area
/// over the indication and the beam-wide margin around it, then find the
/// diameter D of the disc whose predicted loss, computed with the beam's own
/// kernel (the exact |1 − …| above, not the first-order form), equals L. The
/// first-order moment alone, √(4 L / π), is reported beside it. A non-circular
/// defect gets the diameter of the disc of the same loss, i.e. (to first
/// order) of the same area.
///
/// Assumptions, each a limit of the method: the defect lies in the kernel's
/// plane (through transmission carries no depth information; the planes of a
/// thin wall give nearly the same ŵ, the default is mid-wall); it is flat,
/// normal to the beam and of the given τ (a partly transmitting defect is
/// sized as the smaller fully blocking one of equal loss); the probes are
/// coaxial; and its whole shadow lies inside the scanned, valid grid (else it
/// is reported as truncated and under-sized).
class BeamSizer {
 public:
  /// `kernel` (the weight p_T p_R at the defect plane, e.g. from
  /// SelectDefectKernel) must outlive the sizer. Throws
  /// InvalidArgument("defect_transmission") unless in [0, 1), ("kernel") for a
  /// default-constructed kernel.
  explicit BeamSizer(const ultrasound::ShadowKernel& kernel,
                     double defect_transmission = 0.0);

  const ultrasound::ShadowKernel& kernel() const { return *kernel_; }
  double defect_transmission() const { return tau_; }
  /// Radius (mm) of the centred disc outside which less than 1 % of the beam
  /// weight lies (|1 − blocked/total| <= 0.01): the margin around an
  /// indication over which its loss is integrated.
  double support_radius_mm() const { return support_radius_mm_; }

  /// Predicted A/A_ref for a disc of `diameter_mm` whose centre is `offset_mm`
  /// off the beam axis.
  double Ratio(double diameter_mm, double offset_mm) const;
  /// Predicted integrated loss ∫ (1 − A/A_ref) ds over the scan plane (mm²) of
  /// a disc of `diameter_mm` (axisymmetric, so a radial integral).
  double IntegratedLossMm2(double diameter_mm) const;
  /// The inverse: the disc diameter (mm) whose predicted loss is `loss_mm2`
  /// (bisection to 1e-4 mm); 0 for loss_mm2 <= 0. Throws
  /// InvalidArgument("loss_mm2") when non-finite or beyond a 1 m disc.
  double DiameterForLoss(double loss_mm2) const;

 private:
  const ultrasound::ShadowKernel* kernel_;
  double tau_;
  double support_radius_mm_ = 0.0;
};

/// The model's prepared defect plane nearest to `z_mm` (distance from the
/// transmitter face along the beam, nominal geometry; e.g. water path + half
/// the wall for mid-wall). Throws InvalidArgument("defect_planes_mm") when the
/// model has no plane.
const ultrasound::ShadowKernel& SelectDefectKernel(
    const ultrasound::ThroughTransmissionModel& model, double z_mm);

struct IndicationOptions {
  /// Sound-area level, in the grid's own unit (dB, or % FSH). Default: the
  /// median of the finite cells outside every indication's integration
  /// margin (found with the whole grid's median first), so that the shadows'
  /// tails do not pull it down: the loss integral is sensitive to it (0.01 dB
  /// over a 700 mm² margin is 0.8 mm² of loss).
  std::optional<double> reference;
  /// A cell is part of an indication when its amplitude lies at least this
  /// far below the reference (dB).
  double threshold_db = 1.5;
  /// Smaller connected regions (8-connected cells above the threshold) are
  /// dropped, mm².
  double min_area_mm2 = 2.0;
  /// The plain sizing level: equivalent_diameter_6db_mm is the diameter of the
  /// disc of the area whose drop reaches this (dB).
  double sizing_drop_db = 6.0;
  /// Margin (mm) around an indication over which its loss is integrated; 0:
  /// the sizer's support_radius_mm. Cells within it are shared out to the
  /// nearest indication.
  double support_margin_mm = 0.0;
};

/// One indication, in the grid's (u, v) mm.
struct Indication {
  double center_u_mm = 0.0;  ///< loss-weighted centroid (the defect's centroid
  double center_v_mm = 0.0;  ///<  for a symmetric beam)
  double extent_u_mm = 0.0;  ///< bounding box of the cells above threshold
  double extent_v_mm = 0.0;
  /// Beam-aware area: π D² / 4 of equivalent_diameter_mm.
  double area_mm2 = 0.0;
  double drop_db = 0.0;  ///< largest drop below the reference (> 0)
  double equivalent_diameter_mm = 0.0;      ///< beam-aware (BeamSizer)
  double equivalent_diameter_6db_mm = 0.0;  ///< disc of the −6 dB area
  double moment_diameter_mm = 0.0;   ///< √(4 L / π), first order, no beam
  double integrated_loss_mm2 = 0.0;  ///< L
  double area_threshold_mm2 = 0.0;   ///< cells above the threshold
  double area_6db_mm2 = 0.0;         ///< cells whose drop reaches 6 dB
  int cells = 0;                     ///< cells above the threshold
  /// The integration margin leaves the grid or meets no-data cells: the
  /// shadow is cut, sizes are low.
  bool truncated = false;
};

struct IndicationReport {
  double reference = 0.0;         ///< in the grid's unit
  std::vector<Indication> items;  ///< by decreasing integrated loss
};

/// Segments signal drops of an amplitude C-scan (dB or % FSH) against the
/// sound-area reference (8-connected components of the cells at least
/// threshold_db below it, no-data cells never part of one), drops those
/// smaller than min_area_mm2, and measures and sizes each (see BeamSizer).
/// Throws InvalidArgument("quantity") for a time-of-flight C-scan, ("values")
/// for a size mismatch or no finite cell, ("reference") for a non-finite one
/// (or <= 0 in % FSH), ("threshold_db"/"min_area_mm2"/"sizing_drop_db"/
/// "support_margin_mm") for non-positive (margin: negative) or non-finite
/// values.
IndicationReport FindIndications(const Cscan& cscan, const BeamSizer& sizer,
                                 const IndicationOptions& options = {});

}  // namespace utcell::imaging
