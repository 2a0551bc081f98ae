#pragma once

// A pulse-echo weld scan: the probe rastered over (s, y) beside the weld (the
// meander of seed 001 visits the same grid), each A-scan synthesised,
// digitised and mapped into the two standard views, then indications found
// and sized.
//
// Views: the top view (weld length s × reflector offset y) and the side view
// (s × depth) hold, per cell, the largest amplitude relative to the DAC (dB)
// of any sample that maps there. A sample's time gives the sound path; the
// calibration (DacCurve::Locate) turns it into the horizontal distance and
// the unfolded depth the probe's beam actually reaches there (measured on the
// block's holes, as an inspector calibrates index point and angle), folded at
// the wall's surfaces for the skips.

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "engine/ultrasound/ascan.h"
#include "engine/welds/weld_echoes.h"

namespace utcell::welds {

struct WeldScanSpec {
  double s_begin_mm = 0.0;
  double s_end_mm = 100.0;
  double s_step_mm = 1.0;
  /// Exit-point offsets from the weld centre line (same sign as `side`).
  double y_near_mm = 12.0;
  double y_far_mm = 40.0;
  double y_step_mm = 1.0;
  int side = 1;
  /// Recording level relative to the DAC (dB): cells at or above it make
  /// indications.
  double recording_level_db = -12.0;
  double offset_bin_mm = 0.5;
  double depth_bin_mm = 0.25;
  /// Gate: sound paths from gate_start_mm to the end of the last leg.
  double gate_start_mm = 3.0;
};

inline constexpr std::size_t kMaxWeldScanAscans = 2'000'000;

/// Throws InvalidArgument("scan.<member>") for steps outside 0.1–10 mm,
/// ranges with s_end < s_begin or y_far on the wrong side of y_near, more than
/// kMaxWeldScanAscans A-scans, bins outside 0.05–5 mm, a level outside
/// −40..0 dB. Returns the number of A-scans (s positions × y positions).
std::size_t ValidateWeldScan(const WeldScanSpec& spec);
/// The same, and the probe's offsets within the geometry's modelled wall
/// (WeldGeometry::MaxOffset: an elbow's sweeps stay on its 90° bend):
/// InvalidArgument("scan.y_far_mm") beyond it.
std::size_t ValidateWeldScan(const WeldGeometry& geometry,
                             const WeldScanSpec& spec);

struct WeldIndication {
  int id = 0;
  double s_mm = 0.0;          // along the weld
  double y_mm = 0.0;          // offset from the centre line
  double d_mm = 0.0;          // depth
  double length_mm = 0.0;     // −6 dB drop along s
  double amplitude_db = 0.0;  // peak, relative to the DAC
  double time_us = 0.0;       // envelope peak
  double probe_s_mm = 0.0;    // the pose that peaks it
  double probe_y_mm = 0.0;
  int leg = 0;  // 0 direct, 1 after the half skip, …
};

struct WeldScanResult {
  int s_count = 0;
  int y_count = 0;  // probe offsets
  int offset_bins = 0;
  int depth_bins = 0;
  double offset_origin_mm = 0.0;  // reflector offset of bin 0's centre
  /// Top view [s][offset bin], side view [s][depth bin]: dB re DAC; cells no
  /// sample reached hold kEmptyDb.
  std::vector<float> top_db;
  std::vector<float> side_db;
  std::vector<WeldIndication> indications;
  std::size_t ascans = 0;
  std::size_t saturated_ascans = 0;
  static constexpr float kEmptyDb = -100.0f;
};

/// One A-scan as it is made: its pose, index and samples.
using WeldAscanSink =
    std::function<void(const ProbePose& pose, std::uint64_t index,
                       std::span<const std::int16_t> samples)>;

/// Runs the scan at the DAC's reference gain (the synthesizer must be built
/// with it). `sink` (may be empty) sees every A-scan. `poses`, when not
/// empty, gives per record (index i · y_count + j) the pose its A-scan is
/// synthesised at (an executed, triggered pose near the grid's); empty: the
/// grid's own. On an elbow weld the indication's point on the traced beam
/// gives its s, y and d exactly (elbow_wall.h's coordinates): the beam
/// leaves the sweep's meridian where the torus' normals turn, so its s is
/// the probe's corrected by the beam's drift along the weld. Throws from
/// ValidateWeldScan, InvalidArgument("scan.y_near_mm")
/// when the probe's exit point would sit on the weld cap and
/// InvalidArgument("poses") for a pose count other than the records'.
WeldScanResult ScanWeld(const WeldGeometry& geometry, const EchoModel& model,
                        const ultrasound::AscanSynthesizer& synth,
                        const DacCurve& dac, const WeldScanSpec& spec,
                        const WeldAscanSink& sink = {},
                        std::span<const ProbePose> poses = {});

}  // namespace utcell::welds
