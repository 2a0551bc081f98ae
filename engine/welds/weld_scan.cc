#include "engine/welds/weld_scan.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <utility>

#include "engine/core/errors.h"
#include "engine/core/require.h"

namespace utcell::welds {
namespace {

using Eigen::Vector3d;

int Count(double begin, double end, double step) {
  return static_cast<int>(std::floor(std::abs(end - begin) / step + 1e-9)) + 1;
}

// Depth within the wall of an unfolded depth, and the leg it belongs to.
double Fold(double unfolded, double wall, int* leg) {
  const double u = std::max(0.0, unfolded);
  const int k = static_cast<int>(std::floor(u / wall));
  *leg = k;
  const double r = u - k * wall;
  return k % 2 == 0 ? r : wall - r;
}

struct Cell {
  float ratio = 0.0f;  // linear amplitude re DAC
  float time_us = 0.0f;
  int probe_y = -1;
};

}  // namespace

std::size_t ValidateWeldScan(const WeldScanSpec& spec) {
  RequireInRange(spec.s_step_mm, 0.1, 10.0, "scan.s_step_mm", "mm");
  RequireInRange(spec.y_step_mm, 0.1, 10.0, "scan.y_step_mm", "mm");
  RequireFinite(spec.s_begin_mm, "scan.s_begin_mm");
  RequireInRange(spec.s_end_mm, spec.s_begin_mm, spec.s_begin_mm + 1e6,
                 "scan.s_end_mm", "mm");
  Require(spec.side == 1 || spec.side == -1, "scan.side",
          [] { return std::string("side must be +1 or -1"); });
  RequireFinite(spec.y_near_mm, "scan.y_near_mm");
  Require(spec.side * spec.y_near_mm > 0.0, "scan.y_near_mm", [&] {
    return ValueMessage("y_near_mm", spec.y_near_mm,
                        " mm must lie on the probe's side of the weld");
  });
  Require(std::isfinite(spec.y_far_mm) &&
              spec.side * (spec.y_far_mm - spec.y_near_mm) >= 0.0,
          "scan.y_far_mm", [&] {
            return ValueMessage("y_far_mm", spec.y_far_mm,
                                " mm must lie beyond y_near_mm, away from the "
                                "weld");
          });
  RequireInRange(spec.recording_level_db, -40.0, 0.0, "scan.recording_level_db",
                 "dB");
  RequireInRange(spec.offset_bin_mm, 0.05, 5.0, "scan.offset_bin_mm", "mm");
  RequireInRange(spec.depth_bin_mm, 0.05, 5.0, "scan.depth_bin_mm", "mm");
  RequireInRange(spec.gate_start_mm, 0.0, 100.0, "scan.gate_start_mm", "mm");
  const double ns =
      std::floor((spec.s_end_mm - spec.s_begin_mm) / spec.s_step_mm + 1e-9) +
      1.0;
  const double ny =
      std::floor(std::abs(spec.y_far_mm - spec.y_near_mm) / spec.y_step_mm +
                 1e-9) +
      1.0;
  Require(ns * ny <= static_cast<double>(kMaxWeldScanAscans), "scan", [&] {
    return "the scan makes " + FormatNumber(ns * ny) + " A-scans, more than " +
           std::to_string(kMaxWeldScanAscans) + "; use larger steps";
  });
  return static_cast<std::size_t>(ns * ny);
}

std::size_t ValidateWeldScan(const WeldGeometry& geometry,
                             const WeldScanSpec& spec) {
  const std::size_t n = ValidateWeldScan(spec);
  const double y_max =
      std::max(std::abs(spec.y_far_mm), std::abs(spec.y_near_mm));
  Require(y_max <= geometry.MaxOffset(), "scan.y_far_mm", [&] {
    return ValueMessage("y_far_mm", spec.y_far_mm,
                        " mm runs the sweeps beyond the elbow's 90-degree "
                        "bend (" +
                            FormatNumber(geometry.MaxOffset()) +
                            " mm on its inner side)");
  });
  return n;
}

WeldScanResult ScanWeld(const WeldGeometry& geometry, const EchoModel& model,
                        const ultrasound::AscanSynthesizer& synth,
                        const DacCurve& dac, const WeldScanSpec& spec,
                        const WeldAscanSink& sink,
                        std::span<const ProbePose> poses) {
  ValidateWeldScan(geometry, spec);
  const WeldPart& part = geometry.part();
  Require(spec.side * spec.y_near_mm >= 0.5 * part.bead.cap_width_mm,
          "scan.y_near_mm", [&] {
            return ValueMessage("y_near_mm", spec.y_near_mm,
                                " mm puts the exit point on the cap (half "
                                "width " +
                                    FormatNumber(0.5 * part.bead.cap_width_mm) +
                                    " mm)");
          });
  Require(spec.side == 1 || !std::holds_alternative<BranchWeld>(part.shape),
          "scan.side", [] {
            return std::string(
                "a branch weld is inspected from the main pipe (side +1)");
          });
  Require(!dac.points.empty(), "dac",
          [] { return std::string("the DAC has no points"); });
  const double wall = part.wall_mm;
  WeldScanResult r;
  r.s_count = Count(spec.s_begin_mm, spec.s_end_mm, spec.s_step_mm);
  r.y_count = Count(spec.y_near_mm, spec.y_far_mm, spec.y_step_mm);
  const double y_max =
      std::max(std::abs(spec.y_far_mm), std::abs(spec.y_near_mm));
  r.offset_origin_mm = -y_max;
  r.offset_bins =
      static_cast<int>(std::ceil(2.0 * y_max / spec.offset_bin_mm)) + 1;
  r.depth_bins = static_cast<int>(std::ceil(wall / spec.depth_bin_mm));
  std::vector<Cell> top(static_cast<std::size_t>(r.s_count) * r.offset_bins);
  std::vector<Cell> side(static_cast<std::size_t>(r.s_count) * r.depth_bins);
  const ultrasound::AscanSettings& st = synth.settings();
  const double scale = st.reference_fraction *
                       std::pow(10.0, st.gain_db / 20.0) *
                       synth.full_scale_counts();
  std::vector<std::int16_t> samples(synth.samples());
  std::vector<ultrasound::Arrival> arrivals;
  const ultrasound::AngleBeam& beam = model.beam();
  auto index_of = [&](int i, int j) {
    return static_cast<std::uint64_t>(i) * r.y_count + j;
  };
  Require(poses.empty() ||
              poses.size() == static_cast<std::size_t>(r.s_count) * r.y_count,
          "poses", [&] {
            return "the scan has " + std::to_string(r.s_count * r.y_count) +
                   " records, not " + std::to_string(poses.size()) + " poses";
          });
  auto pose_of = [&](int i, int j) {
    if (!poses.empty()) return poses[index_of(i, j)];
    return ProbePose{spec.s_begin_mm + i * spec.s_step_mm,
                     spec.y_near_mm + spec.side * j * spec.y_step_mm,
                     spec.side};
  };
  for (int i = 0; i < r.s_count; ++i) {
    for (int j = 0; j < r.y_count; ++j) {
      const ProbePose pose = pose_of(i, j);
      const PoseFrame pf = PoseOnWeld(geometry, pose);
      model.Arrivals(pf.exit_point, pf.normal, pf.across, &arrivals);
      const ultrasound::AscanInfo info =
          synth.Synthesize(arrivals, index_of(i, j), samples);
      ++r.ascans;
      if (info.saturated) ++r.saturated_ascans;
      if (sink) sink(pose, index_of(i, j), samples);
      const BeamPath path = TraceBeam(
          model.wall(), beam, pf.exit_point,
          model.RefractedDirection(pf.normal, pf.across), model.options().legs);
      double end_mm = 0.0;
      for (int k = 0; k < path.legs; ++k) end_mm += path.leg[k].length_mm;
      const int k0 = std::max(
          0, static_cast<int>(std::ceil(
                 (model.TimeOfPath(spec.gate_start_mm) - st.start_delay_us) *
                 st.sample_rate_mhz)));
      const int k1 = std::min(
          synth.samples(), static_cast<int>(std::floor(
                               (model.TimeOfPath(end_mm) - st.start_delay_us) *
                               st.sample_rate_mhz)));
      for (int k = k0; k < k1; ++k) {
        if (samples[k] == 0) continue;
        const double t = st.start_delay_us + k / st.sample_rate_mhz;
        const double ratio = std::abs(static_cast<double>(samples[k])) / scale /
                             dac.AmplitudeAt(t);
        const DacCurve::Reach reach = dac.Locate(t);
        int leg = 0;
        const double depth = Fold(reach.depth_mm, wall, &leg);
        const double y = pose.y_mm - spec.side * reach.horizontal_mm;
        const int ob = static_cast<int>(
            std::lround((y - r.offset_origin_mm) / spec.offset_bin_mm));
        const int db = std::min(r.depth_bins - 1,
                                static_cast<int>(depth / spec.depth_bin_mm));
        if (ob >= 0 && ob < r.offset_bins) {
          Cell& c = top[static_cast<std::size_t>(i) * r.offset_bins + ob];
          if (ratio > c.ratio) {
            c = {static_cast<float>(ratio), static_cast<float>(t), j};
          }
        }
        Cell& c = side[static_cast<std::size_t>(i) * r.depth_bins + db];
        if (ratio > c.ratio) {
          c = {static_cast<float>(ratio), static_cast<float>(t), j};
        }
      }
    }
  }
  auto to_db = [](const Cell& c) {
    return c.ratio > 0.0f
               ? std::max(WeldScanResult::kEmptyDb,
                          static_cast<float>(20.0 * std::log10(c.ratio)))
               : WeldScanResult::kEmptyDb;
  };
  r.top_db.resize(top.size());
  r.side_db.resize(side.size());
  std::transform(top.begin(), top.end(), r.top_db.begin(), to_db);
  std::transform(side.begin(), side.end(), r.side_db.begin(), to_db);

  // Indications: 8-connected components of the top view at or above the
  // recording level.
  const float level =
      static_cast<float>(std::pow(10.0, spec.recording_level_db / 20.0));
  std::vector<int> label(top.size(), -1);
  const WallCylinder cyl = geometry.wall();
  int next = 0;
  for (std::size_t seed = 0; seed < top.size(); ++seed) {
    if (label[seed] >= 0 || top[seed].ratio < level) continue;
    std::vector<std::size_t> stack = {seed}, members;
    label[seed] = next;
    while (!stack.empty()) {
      const std::size_t c = stack.back();
      stack.pop_back();
      members.push_back(c);
      const int ci = static_cast<int>(c / r.offset_bins);
      const int cj = static_cast<int>(c % r.offset_bins);
      for (int di = -1; di <= 1; ++di) {
        for (int dj = -1; dj <= 1; ++dj) {
          const int ni = ci + di, nj = cj + dj;
          if (ni < 0 || ni >= r.s_count || nj < 0 || nj >= r.offset_bins) {
            continue;
          }
          const std::size_t n =
              static_cast<std::size_t>(ni) * r.offset_bins + nj;
          if (label[n] < 0 && top[n].ratio >= level) {
            label[n] = next;
            stack.push_back(n);
          }
        }
      }
    }
    ++next;
    if (members.size() < 2) continue;  // a single cell is noise
    std::size_t peak = members[0];
    std::vector<float> profile(r.s_count, 0.0f);
    for (std::size_t m : members) {
      if (top[m].ratio > top[peak].ratio) peak = m;
      const int mi = static_cast<int>(m / r.offset_bins);
      profile[mi] = std::max(profile[mi], top[m].ratio);
    }
    const int pi = static_cast<int>(peak / r.offset_bins);
    const Cell& pc = top[peak];
    // −6 dB drop along the weld, interpolated between columns.
    const float half = 0.5f * pc.ratio;
    auto crossing = [&](int dir) {
      int k = pi;
      while (k + dir >= 0 && k + dir < r.s_count && profile[k + dir] >= half) {
        k += dir;
      }
      double pos = k;
      if (k + dir >= 0 && k + dir < r.s_count) {
        const double a = profile[k], b = profile[k + dir];
        pos = k + dir * (a - half) / std::max(1e-30, a - b);
      }
      return spec.s_begin_mm + pos * spec.s_step_mm;
    };
    const double s_lo = crossing(-1), s_hi = crossing(1);
    WeldIndication ind;
    ind.id = static_cast<int>(r.indications.size()) + 1;
    ind.length_mm = s_hi - s_lo;
    ind.s_mm = 0.5 * (s_lo + s_hi);
    ind.amplitude_db = 20.0 * std::log10(pc.ratio);
    // The echo dynamic across the weld at the peak's s: the A-scans again
    // (deterministic), the envelope peak tracked from pose to pose from the
    // peaking one outwards until it falls 12 dB; the reflector is located
    // from the middle of its −6 dB extent, as the calibration was.
    const int half_window = static_cast<int>(
        std::ceil(1.0 / beam.probe().frequency_mhz * st.sample_rate_mhz));
    const double drift_us = 2.0 * spec.y_step_mm *
                            std::sin(beam.geometry().refracted_rad) /
                            beam.geometry().solid_velocity_mm_per_us;
    const int drift =
        static_cast<int>(std::ceil(1.5 * drift_us * st.sample_rate_mhz));
    auto envelope_at = [&](int j, double t_guess, int window) {
      const ProbePose pose = pose_of(pi, j);
      const PoseFrame pf = PoseOnWeld(geometry, pose);
      model.Arrivals(pf.exit_point, pf.normal, pf.across, &arrivals);
      synth.Synthesize(arrivals, index_of(pi, j), samples);
      const int centre = static_cast<int>(
          std::lround((t_guess - st.start_delay_us) * st.sample_rate_mhz));
      const EnvelopePeak env =
          FindEnvelopePeak(samples, centre - window, centre + window + 1);
      return std::pair<double, double>{
          st.start_delay_us + env.index / st.sample_rate_mhz,
          env.value / scale};
    };
    const auto [t_peak, a_peak] =
        envelope_at(pc.probe_y, pc.time_us, half_window);
    std::vector<std::array<double, 3>> dyn = {
        {spec.side * (pose_of(pi, pc.probe_y).y_mm), a_peak, t_peak}};
    for (int dir : {-1, 1}) {
      double t = t_peak;
      for (int j = pc.probe_y + dir; j >= 0 && j < r.y_count; j += dir) {
        // Farther from the weld, longer paths.
        const double guess = t + dir * drift_us;
        const auto [tj, aj] = envelope_at(j, guess, drift);
        dyn.push_back({spec.side * pose_of(pi, j).y_mm, aj, tj});
        t = tj;
        if (aj < 0.25 * a_peak) break;
      }
    }
    std::sort(dyn.begin(), dyn.end());
    std::vector<double> dyn_y, dyn_a, dyn_t;
    for (const auto& e : dyn) {
      dyn_y.push_back(e[0]);
      dyn_a.push_back(e[1]);
      dyn_t.push_back(e[2]);
    }
    const SixDbExtent extent = FindSixDbExtent(dyn_y, dyn_a);
    const ProbePose pose{pose_of(pi, 0).s_mm, spec.side * extent.mid(),
                         spec.side};
    ind.probe_s_mm = pose.s_mm;
    ind.probe_y_mm = pose.y_mm;
    ind.time_us = InterpolateAt(dyn_y, dyn_t, extent.mid());
    const PoseFrame pf = PoseOnWeld(geometry, pose);
    const DacCurve::Reach reach = dac.Locate(ind.time_us);
    const double theta = std::atan2(reach.horizontal_mm, reach.depth_mm);
    const double along = std::hypot(reach.horizontal_mm, reach.depth_mm);
    const Vector3d dir =
        (std::cos(theta) * pf.normal + std::sin(theta) * pf.across)
            .normalized();
    const BeamPath path =
        TraceBeam(model.wall(), beam, pf.exit_point, dir, kMaxLegs);
    Vector3d p = pf.exit_point;
    for (int k = 0; k < path.legs; ++k) {
      const BeamLeg& leg = path.leg[k];
      const double rest = along - leg.path_before_mm;
      if (rest <= leg.length_mm || k + 1 == path.legs) {
        p = leg.start + std::clamp(rest, 0.0, leg.length_mm) * leg.dir;
        ind.leg = k;
        break;
      }
    }
    if (geometry.elbow()) {
      const ElbowWall& ew = geometry.elbow_wall();
      const Vector3d at = ElbowWeldCoordinates(ew, p);
      const Vector3d from = ElbowWeldCoordinates(ew, pf.exit_point);
      const double turn = geometry.weld_length_mm();
      const double drift = std::remainder(at.x() - from.x(), turn);
      ind.s_mm += drift;
      ind.y_mm = at.y();
      ind.d_mm = at.z();
      r.indications.push_back(ind);
      continue;
    }
    const Vector3d q = p - cyl.axis_point;
    const Vector3d ax = q.dot(cyl.axis_dir) * cyl.axis_dir;
    const Vector3d radial = q - ax;
    ind.d_mm = cyl.outer_radius_mm - radial.norm();
    const Vector3d foot =
        cyl.axis_point + ax + cyl.outer_radius_mm * radial.normalized();
    ind.y_mm = pose.y_mm - spec.side * (foot - pf.exit_point).norm();
    r.indications.push_back(ind);
  }
  return r;
}

}  // namespace utcell::welds
