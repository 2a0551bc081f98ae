#include "server/scan_imaging.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "api/cscan_json.h"
#include "engine/imaging/cscan.h"
#include "engine/imaging/indications.h"
#include "engine/imaging/mesh_export.h"
#include "engine/ultrasound/pulse.h"
#include "hw/acquisition.h"
#include "server/parallel.h"
#include "server/pipeline.h"
#include "server/scan_pipeline.h"
#include "storage/artifact_repository.h"
#include "storage/scan_repository.h"

namespace utcell::server {
namespace {

constexpr std::uint32_t kNoAscan =
    hw::kRecordMissedTrigger | hw::kRecordPrfLimited;

/// The default gate: centred on the nominal direct arrival, wide enough for
/// the pulse (twice its −6 dB envelope: down to about −24 dB) plus 1 µs of
/// arrival tolerance, but closing before the first wall reverberation (2d/c
/// later).
imaging::Gate DefaultGate(const ultrasound::ThroughTransmissionModel& model) {
  const auto& s = model.setup();
  const double pulse_us =
      2.0 * ultrasound::EnvelopeDuration6dbUs(
                {s.transmitter.frequency_mhz, s.fractional_bandwidth});
  const double round_trip_us =
      2.0 * s.wall.thickness_mm / s.wall.material.velocity_mm_per_us();
  const double tolerance_us =
      std::clamp(0.5 * round_trip_us - pulse_us, 0.2, 1.0);
  return imaging::CenteredGate(model.NominalTimeOfFlightUs(), pulse_us,
                               tolerance_us);
}

imaging::Gate GateFromRequest(
    const nlohmann::json& request,
    const ultrasound::ThroughTransmissionModel& model) {
  imaging::Gate gate = DefaultGate(model);
  const nlohmann::json imaging =
      request.value("imaging", nlohmann::json::object());
  const nlohmann::json g = imaging.value("gate", nlohmann::json::object());
  gate.start_us = g.value("start_us", gate.start_us);
  gate.length_us = g.value("length_us", gate.length_us);
  gate.threshold_percent_fsh =
      g.value("threshold_percent_fsh", gate.threshold_percent_fsh);
  return gate;
}

std::string Text(const nlohmann::json& j) { return j.dump(); }

}  // namespace

void ValidateImaging(api::Validator& v) {
  if (!v.Object("/imaging", false)) return;
  v.RejectUnknown("/imaging", {"gate", "threshold_db", "min_area_mm2"});
  if (v.Object("/imaging/gate", false)) {
    v.RejectUnknown("/imaging/gate",
                    {"start_us", "length_us", "threshold_percent_fsh"});
    v.Number("/imaging/gate/start_us", {.min = 0, .max = 100000}, false);
    v.Number("/imaging/gate/length_us", {.max = 10000, .exclusive_min = 0},
             false);
    v.Number("/imaging/gate/threshold_percent_fsh", {.min = 0, .max = 100},
             false);
  }
  v.Number("/imaging/threshold_db", {.max = 60, .exclusive_min = 0}, false);
  v.Number("/imaging/min_area_mm2", {.min = 0, .max = 1e6}, false);
}

ImagingSummary BuildCscans(storage::Database& db, storage::Database& scan_db,
                           const std::string& job_id, const ScanPlan& plan,
                           const ultrasound::ThroughTransmissionModel& model,
                           const nlohmann::json& request) {
  StepTimer timer;
  ImagingSummary summary;
  summary.gate = GateFromRequest(request, model);
  const nlohmann::json imaging_request =
      request.value("imaging", nlohmann::json::object());

  storage::ScanRepository scans(scan_db);
  const auto info = scans.Info(job_id);
  if (!info) throw StageError("imaging", "the job stored no scan");
  const nlohmann::json settings = nlohmann::json::parse(info->settings_json);
  const double start_us = settings.at("start_us").get<double>();
  const double rate_mhz = settings.at("sample_rate_mhz").get<double>();
  const int full_scale =
      settings.at("units").at("full_scale_counts").get<int>();

  // One pass over the scan: peak amplitude (dB re full scale) and time of
  // flight of every A-scan. On a database file the records are split into a
  // range per core, each read, decoded and gated on its own thread and
  // connection (readers do not wait on each other); the ranges' results
  // are joined in record order.
  struct Gated {
    std::vector<imaging::CscanSample> amplitude, tof;
    std::int64_t skipped = 0, outside = 0;
  };
  const std::size_t n = static_cast<std::size_t>(info->samples_per_record);
  const auto gate_chunk = [&](const storage::ScanChunkView& chunk, Gated& out) {
    for (std::size_t i = 0; i < chunk.records.size(); ++i) {
      const storage::ScanRecord& r = chunk.records[i];
      if (r.flags & kNoAscan) {
        ++out.skipped;
        continue;
      }
      const imaging::GateResult g = imaging::ApplyGate(
          summary.gate,
          {chunk.samples.subspan(i * n, n), start_us, rate_mhz, full_scale},
          full_scale);
      if (!g.in_record) {
        ++out.outside;
        continue;
      }
      out.amplitude.push_back({r.u_mm, r.v_mm, g.amplitude_db});
      out.tof.push_back({r.u_mm, r.v_mm, g.tof_us});
    }
  };
  const Parallelism cores =
      scan_db.is_memory() ? Parallelism{} : CoresParallelism();
  const std::int64_t total = info->records_stored;
  const std::size_t tasks = cores.width;
  std::vector<Gated> parts(tasks);
  cores.Run(tasks, [&](std::size_t t) {
    Gated& out = parts[t];
    const storage::ScanChunkRange range{
        total * static_cast<std::int64_t>(t) / static_cast<std::int64_t>(tasks),
        t + 1 == tasks ? std::numeric_limits<std::int64_t>::max()
                       : total * static_cast<std::int64_t>(t + 1) /
                             static_cast<std::int64_t>(tasks)};
    out.amplitude.reserve(static_cast<std::size_t>(total) / tasks + 1024);
    out.tof.reserve(static_cast<std::size_t>(total) / tasks + 1024);
    const auto visit = [&](const storage::ScanChunkView& c) {
      gate_chunk(c, out);
    };
    if (tasks == 1) {
      scans.ForEachChunk(job_id, visit, range);
      return;
    }
    storage::Database reader(scan_db.filename(),
                             {.mode = storage::OpenOptions::Mode::kReadOnly});
    storage::ScanRepository(reader).ForEachChunk(job_id, visit, range);
  });
  std::vector<imaging::CscanSample> amplitude, tof;
  amplitude.reserve(static_cast<std::size_t>(total));
  tof.reserve(static_cast<std::size_t>(total));
  std::int64_t outside = 0;
  for (Gated& p : parts) {
    amplitude.insert(amplitude.end(), p.amplitude.begin(), p.amplitude.end());
    tof.insert(tof.end(), p.tof.begin(), p.tof.end());
    summary.skipped += p.skipped;
    outside += p.outside;
    std::vector<imaging::CscanSample>().swap(p.amplitude);
    std::vector<imaging::CscanSample>().swap(p.tof);
  }
  summary.gated = static_cast<std::int64_t>(amplitude.size());
  timer.Step("decode_and_gate");
  if (summary.gated == 0) {
    const double record_us = info->samples_per_record / rate_mhz;
    throw StageError(
        "imaging",
        "no A-scan could be gated: the gate [" +
            std::to_string(summary.gate.start_us) + ", " +
            std::to_string(summary.gate.start_us + summary.gate.length_us) +
            "] us lies outside the record [" + std::to_string(start_us) + ", " +
            std::to_string(start_us + record_us) + "] us",
        {{"gated", 0}, {"outside_gate", outside}});
  }

  // Amplitudes relative to the sound area: the median A-scan is the 0 dB
  // level, so a defect shows as a negative value.
  {
    std::vector<double> db(amplitude.size());
    for (std::size_t i = 0; i < amplitude.size(); ++i)
      db[i] = amplitude[i].value;
    summary.reference_db = imaging::FiniteMedian(db);
    for (auto& s : amplitude) s.value -= summary.reference_db;
  }

  // The grid: scan pitches along the surface's u and v.
  const parts::Surface& surface = *plan.surface;
  const bool along_u = plan.scan.raster.scan_axis == parts::ScanAxis::kU;
  // The pitches the planner actually used (lines spread evenly).
  const double sampling = ActualSamplingPitchMm(plan);
  const double step = plan.raster.step_pitch_mm > 0
                          ? plan.raster.step_pitch_mm
                          : plan.scan.raster.step_pitch_mm;
  const double pitch_u = along_u ? sampling : step;
  const double pitch_v = along_u ? step : sampling;
  const parts::UvBounds bounds = surface.bounds();
  const double v_period =
      bounds.v_periodic ? bounds.v_max_mm - bounds.v_min_mm : 0.0;
  const imaging::GridSpec grid =
      imaging::DeriveGridSpec(amplitude, pitch_u, pitch_v, v_period);
  const imaging::Cscan amp =
      imaging::GridSamples(amplitude, grid, imaging::Quantity::kAmplitudeDb,
                           {.v_period_mm = v_period});
  const imaging::Cscan time = imaging::GridSamples(
      tof, grid, imaging::Quantity::kTimeOfFlightUs, {.v_period_mm = v_period});
  std::vector<imaging::CscanSample>().swap(amplitude);
  std::vector<imaging::CscanSample>().swap(tof);
  timer.Step("grid");

  // Indications, sized with the job's own beam at mid-wall (through
  // transmission carries no depth).
  const auto& setup = model.setup();
  const double mid_wall_mm =
      setup.nominal_water_path_tx_mm + 0.5 * setup.wall.thickness_mm;
  const imaging::BeamSizer sizer(
      imaging::SelectDefectKernel(model, mid_wall_mm));
  imaging::IndicationOptions options;
  options.threshold_db = imaging_request.value("threshold_db", 1.5);
  options.min_area_mm2 = imaging_request.value("min_area_mm2", 2.0);
  const imaging::IndicationReport indications =
      imaging::FindIndications(amp, sizer, options);
  summary.indications = indications.items.size();
  timer.Step("indications");

  imaging::CscanRenderOptions render;
  render.job = job_id;
  const std::vector<std::uint8_t> png = imaging::CscanPng(amp, render);
  const imaging::ColoredMesh mesh =
      imaging::BuildCscanMesh(amp, surface, render);
  const std::vector<std::uint8_t> ply = imaging::EncodePly(mesh);
  const std::vector<std::uint8_t> glb = imaging::EncodeGlb(mesh);
  timer.Step("render");
  const auto bytes = [](const std::vector<std::uint8_t>& v) {
    return std::as_bytes(std::span(v));
  };

  nlohmann::json report = {
      {"gate",
       {{"start_us", summary.gate.start_us},
        {"length_us", summary.gate.length_us},
        {"threshold_percent_fsh", summary.gate.threshold_percent_fsh}}},
      {"gated", summary.gated},
      {"skipped_without_ascan", summary.skipped},
      {"outside_gate", outside},
      {"reference_db_re_full_scale", summary.reference_db},
      {"grid",
       {{"u0_mm", grid.u0_mm},
        {"v0_mm", grid.v0_mm},
        {"pitch_u_mm", grid.pitch_u_mm},
        {"pitch_v_mm", grid.pitch_v_mm},
        {"width", grid.width},
        {"height", grid.height}}},
      {"sizing_plane_mm", mid_wall_mm},
      {"indications", summary.indications}};

  const std::string cscan_json = Text(api::CscanJson(amp));
  const std::string cscan_tof_json = Text(api::CscanJson(time));
  const std::string cscan_csv = imaging::CscanCsv(amp);
  timer.Step("encode");
  // The steps before the store (its own time is in the job's).
  report["timing_s"] = timer.json();

  storage::ArtifactRepository artifacts(db);
  storage::Transaction tx(db);
  artifacts.Put(job_id, "cscan.json", "application/json", cscan_json);
  artifacts.Put(job_id, "cscan_tof.json", "application/json", cscan_tof_json);
  artifacts.Put(job_id, "cscan.csv", "text/csv", cscan_csv);
  artifacts.Put(job_id, "cscan.png", "image/png", bytes(png));
  artifacts.Put(job_id, "cscan3d.ply", "application/x-ply", bytes(ply));
  artifacts.Put(job_id, "cscan3d.glb", "model/gltf-binary", bytes(glb));
  artifacts.Put(job_id, "indications.json", "application/json",
                Text(api::IndicationsJson(indications)));
  artifacts.Put(job_id, "imaging.json", "application/json", Text(report));
  tx.Commit();
  return summary;
}

}  // namespace utcell::server
