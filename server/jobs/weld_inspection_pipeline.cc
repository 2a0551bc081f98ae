#include "server/jobs/weld_inspection_pipeline.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "engine/imaging/png.h"
#include "engine/welds/weld_plan_scan.h"
#include "engine/welds/weld_views.h"
#include "hw/emulated_ultrasound.h"
#include "server/jobs/estimates.h"
#include "server/jobs/weld_ascan_store.h"
#include "server/jobs/weld_execution.h"
#include "storage/acquisition_settings.h"
#include "storage/artifact_repository.h"

namespace utcell::jobs {
namespace {

nlohmann::json DacJson(const welds::DacCurve& dac,
                       const welds::CalibrationBlock& block) {
  nlohmann::json points = nlohmann::json::array();
  for (const welds::DacPoint& p : dac.points) {
    points.push_back({{"depth_mm", p.depth_mm},
                      {"sound_path_mm", p.sound_path_mm},
                      {"time_us", p.time_us},
                      {"amplitude", p.amplitude},
                      {"model_amplitude", p.model_amplitude},
                      {"peak_counts", p.peak_counts},
                      {"peak_offset_mm", p.peak_offset_mm},
                      {"centre_offset_mm", p.centre_offset_mm}});
  }
  return {{"block",
           {{"thickness_mm", block.thickness_mm},
            {"hole_diameter_mm", block.hole_diameter_mm},
            {"hole_depths_mm", block.hole_depths_mm}}},
          {"reference_gain_db", dac.reference_gain_db},
          {"points", points}};
}

nlohmann::json IndicationsJson(const welds::WeldScanResult& r) {
  nlohmann::json out = nlohmann::json::array();
  for (const welds::WeldIndication& i : r.indications) {
    out.push_back({{"id", i.id},
                   {"s_mm", i.s_mm},
                   {"y_mm", i.y_mm},
                   {"d_mm", i.d_mm},
                   {"length_mm", i.length_mm},
                   {"amplitude_db_dac", i.amplitude_db},
                   {"time_us", i.time_us},
                   {"probe_s_mm", i.probe_s_mm},
                   {"probe_y_mm", i.probe_y_mm},
                   {"leg", i.leg}});
  }
  return {{"indications", out}};
}

// The acquisition settings of the stored A-scans (what the A-scan routes and
// the NDE export read), with the weld's own in "weld".
std::string WeldScanSettingsJson(const api::WeldInspectionSpec& spec,
                                 const ultrasound::AngleBeam& beam,
                                 const ultrasound::AscanSynthesizer& synth,
                                 const welds::WeldScanSpec& raster) {
  storage::AcquisitionSettings a;
  a.mode = "pulse_echo_weld";
  a.transmitter = "probe";
  a.frequency_mhz = spec.probe.frequency_mhz;
  a.element_diameter_mm = spec.probe.element_diameter_mm;
  a.bandwidth = spec.probe.fractional_bandwidth;
  const welds::WallMaterial& m = spec.part.material;
  a.wall_material = {m.name, m.longitudinal_m_per_s, m.density_kg_per_m3};
  a.wall_thickness_mm = spec.part.wall_mm;
  a.surface = "outside";
  a.gain_db = synth.settings().gain_db;
  a.sample_rate_mhz = synth.settings().sample_rate_mhz;
  a.record_length_us = synth.settings().record_length_us;
  a.start_us = synth.settings().start_delay_us;
  a.samples_per_record = synth.samples();
  a.sampling_pitch_mm = raster.y_step_mm;
  a.step_pitch_mm = raster.s_step_mm;
  a.bits = synth.settings().bits;
  a.full_scale_counts = synth.full_scale_counts();
  nlohmann::json json =
      nlohmann::json::parse(storage::EncodeAcquisitionSettings(a));
  json["weld"] = WeldSettingsJson(spec.probe, beam);
  json["weld"]["material"] = {{"name", m.name},
                              {"longitudinal_m_per_s", m.longitudinal_m_per_s},
                              {"shear_m_per_s", m.shear_m_per_s},
                              {"density_kg_per_m3", m.density_kg_per_m3}};
  const welds::WeldBead& bead = spec.part.bead;
  json["weld"]["bead"] = {{"cap_width_mm", bead.cap_width_mm},
                          {"root_width_mm", bead.root_width_mm},
                          {"bevel_angle_deg", bead.bevel_angle_deg},
                          {"reinforcement_mm", bead.reinforcement_mm},
                          {"haz_width_mm", bead.haz_width_mm}};
  json["weld"]["beam_velocity_m_per_s"] =
      beam.geometry().solid_velocity_mm_per_us * 1000.0;
  // The raster the records lie on: record i · y_count + j at (s_begin + i ·
  // s_step, y_near + j · y_step).
  json["weld"]["raster"] = {
      {"s_begin_mm", raster.s_begin_mm}, {"s_end_mm", raster.s_end_mm},
      {"s_step_mm", raster.s_step_mm},   {"y_near_mm", raster.y_near_mm},
      {"y_far_mm", raster.y_far_mm},     {"y_step_mm", raster.y_step_mm}};
  return json.dump();
}

std::vector<double> Finite(const std::vector<float>& v) {
  std::vector<double> out(v.begin(), v.end());
  return out;
}

}  // namespace

void WeldInspectionPipeline::Run(JobContext& context) {
  const api::WeldInspectionSpec spec = InStage("queue", [&] {
    return api::ParseWeldInspection(context.request(), 100'000'000);
  });
  context.SetState(storage::JobState::kPlanning);
  const welds::WeldGeometry geometry(spec.part);
  const ultrasound::AngleBeam beam(
      spec.probe, api::SolidOf(spec.part.material, spec.probe.frequency_mhz));
  const welds::DacCurve dac = InStage("planning", [&] {
    return welds::CalibrateDac(beam, spec.block, spec.settings);
  });
  const welds::PlannedWeldScan planned = InStage("planning", [&] {
    return welds::PlanWeldScan(geometry, spec.plan, spec.levels);
  });
  const welds::EchoModel model(
      welds::WallOf(geometry), beam,
      welds::DiscretizeDefects(geometry, beam.wavelength_mm() / 4.0, 400000),
      spec.echo);
  ultrasound::AscanSettings settings = spec.settings;
  settings.gain_db = dac.reference_gain_db + spec.gain_offset_db;
  const ultrasound::AscanSynthesizer synth(
      settings, {spec.probe.frequency_mhz, spec.probe.fractional_bandwidth});

  context.SetState(storage::JobState::kScanning);
  // The plan run through the emulated RRPR controller and its board: the
  // A-scans at the executed, triggered poses.
  const ExecutedWeldScan executed = InStage("scanning", [&] {
    return ExecuteWeldScan(geometry, planned, spec.plan, hw::kPulserMaxPrfHz);
  });
  const std::int64_t total = static_cast<std::int64_t>(planned.joints.size());
  std::int64_t done = 0;
  // Per record: s, y, the four executed joints, the singularity distance,
  // the largest |count|, the trigger time.
  std::vector<std::array<double, 9>> records(planned.joints.size());
  // The A-scans, stored a chunk at a time as they are made.
  std::optional<WeldAscanStore> store;
  InStage("scanning", [&] {
    store.emplace(context,
                  WeldScanSettingsJson(spec, beam, synth, planned.spec),
                  synth.samples(), total, options_.compression,
                  options_.max_db_bytes, ChunkRecords(synth.samples(), 1024));
  });
  const welds::WeldScanResult result = InStage("scanning", [&] {
    auto scanned = welds::ScanWeld(
        geometry, model, synth, dac, planned.spec,
        [&](const welds::ProbePose& pose, std::uint64_t index,
            std::span<const std::int16_t> samples) {
          if (context.ShouldStop()) throw Stopped();
          int peak = 0;
          for (std::int16_t x : samples) peak = std::max(peak, std::abs(x));
          const auto& q = executed.joints[index];
          store->Add(
              WeldScanRecord(pose, welds::PoseOnWeld(geometry, pose),
                             static_cast<int>(std::lround(
                                 (pose.s_mm - planned.spec.s_begin_mm) /
                                 planned.spec.s_step_mm)),
                             {q[0], q[1], q[2], q[3]}, executed.time_s[index],
                             samples, synth.full_scale_counts()),
              samples);
          records[index] = {pose.s_mm,
                            pose.y_mm,
                            q[0],
                            q[1],
                            q[2],
                            q[3],
                            executed.singularity_mm[index],
                            static_cast<double>(peak),
                            executed.time_s[index]};
          context.Progress(++done, total);
        },
        executed.poses);
    store->Finish();
    return scanned;
  });

  context.SetState(storage::JobState::kImaging);
  const cv::Mat top = welds::RenderTopView(result, planned.spec);
  const cv::Mat side = welds::RenderSideView(result, planned.spec);
  nlohmann::json views = {{"s_begin_mm", planned.spec.s_begin_mm},
                          {"s_step_mm", planned.spec.s_step_mm},
                          {"s_count", result.s_count},
                          {"offset_origin_mm", result.offset_origin_mm},
                          {"offset_bin_mm", planned.spec.offset_bin_mm},
                          {"offset_bins", result.offset_bins},
                          {"depth_bin_mm", planned.spec.depth_bin_mm},
                          {"depth_bins", result.depth_bins},
                          {"empty_db", welds::WeldScanResult::kEmptyDb},
                          {"top_db", Finite(result.top_db)},
                          {"side_db", Finite(result.side_db)}};
  nlohmann::json recs = {
      {"columns",
       {"s_mm", "y_mm", "q1_rad", "q2_rad", "d3_mm", "q4_rad", "singularity_mm",
        "peak_counts", "t_s"}},
      {"min_singularity_mm", planned.min_singularity_mm},
      {"max_grid_error_mm", planned.max_grid_error_mm},
      {"saturated_ascans", result.saturated_ascans},
      {"acquisition",
       {{"cycle_s", executed.cycle_s},
        {"executed_duration_s", executed.duration_s},
        {"max_tracking_error_mm", executed.max_tracking_error_mm},
        {"max_trigger_error_mm", executed.max_trigger_error_mm},
        {"missed_triggers", executed.missed_triggers},
        {"speed_limited_segments", executed.speed_limited_segments},
        {"min_singularity_mm", executed.min_singularity_mm}}},
      {"records", records}};
  storage::Transaction tx(context.db());
  storage::ArtifactRepository artifacts(context.db());
  const std::string& id = context.job().id;
  artifacts.Put(id, "weld_dac.json", "application/json",
                DacJson(dac, spec.block).dump());
  artifacts.Put(id, "weld_views.json", "application/json", views.dump());
  artifacts.Put(id, "weld_indications.json", "application/json",
                IndicationsJson(result).dump());
  artifacts.Put(id, "weld_records.json", "application/json", recs.dump());
  const std::string top_png = imaging::EncodePngString(top);
  const std::string side_png = imaging::EncodePngString(side);
  artifacts.Put(id, "weld_top.png", "image/png", top_png);
  artifacts.Put(id, "weld_side.png", "image/png", side_png);
  tx.Commit();
}

}  // namespace utcell::jobs
