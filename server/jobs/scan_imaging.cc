#include "server/jobs/scan_imaging.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string_view>
#include <system_error>
#include <vector>

#include "api/cscan_json.h"
#include "engine/imaging/cscan.h"
#include "engine/imaging/indications.h"
#include "engine/imaging/mesh_export.h"
#include "engine/ultrasound/pulse.h"
#include "hw/acquisition.h"
#include "server/jobs/parallel.h"
#include "server/jobs/pipeline.h"
#include "server/jobs/plan_pipeline.h"
#include "server/jobs/spill_file.h"
#include "storage/artifact_repository.h"
#include "storage/scan_repository.h"

namespace utcell::jobs {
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

imaging::Gate GateOf(const api::GateSpec& spec,
                     const ultrasound::ThroughTransmissionModel& model) {
  imaging::Gate gate = DefaultGate(model);
  gate.start_us = spec.start_us.value_or(gate.start_us);
  gate.length_us = spec.length_us.value_or(gate.length_us);
  gate.threshold_percent_fsh =
      spec.threshold_percent_fsh.value_or(gate.threshold_percent_fsh);
  return gate;
}

std::string Text(const nlohmann::json& j) { return j.dump(); }

}  // namespace

ImagingSummary BuildCscans(storage::Database& db, storage::Database& scan_db,
                           const std::string& job_id, const ScanPlan& plan,
                           const ultrasound::ThroughTransmissionModel& model,
                           const api::ImagingSpec& spec) {
  StepTimer timer;
  ImagingSummary summary;
  summary.gate = GateOf(spec.gate, model);

  storage::ScanRepository scans(scan_db);
  const auto info = scans.Info(job_id);
  if (!info) throw StageError("imaging", "the job stored no scan");
  const nlohmann::json settings = nlohmann::json::parse(info->settings_json);
  const double start_us = settings.at("start_us").get<double>();
  const double rate_mhz = settings.at("sample_rate_mhz").get<double>();
  const int full_scale =
      settings.at("units").at("full_scale_counts").get<int>();

  // The grid: scan pitches along the surface's u and v.
  const parts::Surface& surface = *plan.surface;
  const bool along_u = plan.spec.scan.raster.scan_axis == parts::ScanAxis::kU;
  // The pitches the planner actually used (lines spread evenly).
  const double sampling = ActualSamplingPitchMm(plan);
  const double step = plan.raster.step_pitch_mm > 0
                          ? plan.raster.step_pitch_mm
                          : plan.spec.scan.raster.step_pitch_mm;
  const double pitch_u = along_u ? sampling : step;
  const double pitch_v = along_u ? step : sampling;
  const parts::UvBounds bounds = surface.bounds();
  const double v_period =
      bounds.v_periodic ? bounds.v_max_mm - bounds.v_min_mm : 0.0;

  // Two passes over the scan, neither holding more than a block of records
  // per core: the positions of the A-scans place the grid on their lattice
  // (imaging::GridSpecBuilder), then every A-scan is gated (peak amplitude
  // in dB re full scale, time of flight) straight into the two C-scans. On a
  // database file each block is read and decoded on a thread and read-only
  // connection of its own; the blocks' results are combined in record
  // order, so the C-scans are those of one thread, bit for bit.
  const std::size_t n = static_cast<std::size_t>(info->samples_per_record);
  const std::int64_t total = info->records_stored;
  const Parallelism cores =
      scan_db.is_memory() ? Parallelism{} : CoresParallelism();
  const std::size_t workers = std::max<std::size_t>(cores.width, 1);
  // About eight blocks a worker, for balance, of at most 8192 records.
  const std::int64_t block_records = std::clamp<std::int64_t>(
      (total + 8 * static_cast<std::int64_t>(workers) - 1) /
          (8 * static_cast<std::int64_t>(workers)),
      1, 8192);
  const std::size_t blocks =
      static_cast<std::size_t>((total + block_records - 1) / block_records);
  const auto block_range = [&](std::size_t b) {
    const auto first = static_cast<std::int64_t>(b) * block_records;
    return storage::ScanChunkRange{
        first, b + 1 == blocks ? std::numeric_limits<std::int64_t>::max()
                               : first + block_records};
  };
  struct Worker {
    std::unique_ptr<storage::Database> reader;
    std::unique_ptr<storage::ScanRepository> scans;
    std::vector<std::array<double, 2>> positions;  // u, v
    std::vector<std::array<double, 4>> gated;      // u, v, dB, tof
    std::int64_t skipped = 0;
  };
  std::vector<Worker> state(workers);
  const auto repository = [&](std::size_t w) -> storage::ScanRepository& {
    if (workers == 1) return scans;
    Worker& s = state[w];
    if (!s.scans) {
      s.reader = std::make_unique<storage::Database>(
          scan_db.filename(),
          storage::OpenOptions{.mode = storage::OpenOptions::Mode::kReadOnly});
      s.scans = std::make_unique<storage::ScanRepository>(*s.reader);
    }
    return *s.scans;
  };

  imaging::GridSpecBuilder lattice(pitch_u, pitch_v, v_period);
  RunInBlockOrder(
      cores, blocks,
      [&](std::size_t w, std::size_t b) {
        Worker& s = state[w];
        s.positions.clear();
        repository(w).ForEachChunkRecords(
            job_id,
            [&](const storage::ScanChunkView& chunk) {
              for (const storage::ScanRecord& r : chunk.records) {
                if (r.flags & kNoAscan)
                  ++s.skipped;
                else
                  s.positions.push_back({r.u_mm, r.v_mm});
              }
            },
            block_range(b));
      },
      [&](std::size_t w, std::size_t) {
        for (const auto& [u, v] : state[w].positions) lattice.Add(u, v);
      });
  for (Worker& s : state) {
    summary.skipped += s.skipped;
    std::vector<std::array<double, 2>>().swap(s.positions);
  }
  const std::int64_t candidates = total - summary.skipped;
  timer.Step("positions");

  // The gate's window lies in every record or in none (they share their
  // start and length).
  const std::vector<std::int16_t> silence(n, 0);
  const bool in_record =
      imaging::ApplyGate(summary.gate,
                         {silence, start_us, rate_mhz, full_scale}, full_scale)
          .in_record;
  const std::int64_t outside = in_record ? 0 : candidates;
  if (!in_record || candidates == 0) {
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
  const imaging::GridSpec grid = lattice.Build();
  // The builders hold their grids (12 bytes a cell each) until Build: they
  // are released before the C-scans are encoded.
  std::optional<imaging::CscanBuilder> amplitude, tof;
  amplitude.emplace(grid, imaging::Quantity::kAmplitudeDb,
                    imaging::GriddingOptions{.v_period_mm = v_period});
  tof.emplace(grid, imaging::Quantity::kTimeOfFlightUs,
              imaging::GriddingOptions{.v_period_mm = v_period});
  RunInBlockOrder(
      cores, blocks,
      [&](std::size_t w, std::size_t b) {
        Worker& s = state[w];
        s.gated.clear();
        repository(w).ForEachChunk(
            job_id,
            [&](const storage::ScanChunkView& chunk) {
              for (std::size_t i = 0; i < chunk.records.size(); ++i) {
                const storage::ScanRecord& r = chunk.records[i];
                if (r.flags & kNoAscan) continue;
                const imaging::GateResult g =
                    imaging::ApplyGate(summary.gate,
                                       {chunk.samples.subspan(i * n, n),
                                        start_us, rate_mhz, full_scale},
                                       full_scale);
                s.gated.push_back({r.u_mm, r.v_mm, g.amplitude_db, g.tof_us});
              }
            },
            block_range(b));
      },
      [&](std::size_t w, std::size_t) {
        for (const auto& [u, v, db, us] : state[w].gated) {
          amplitude->Add(u, v, db);
          tof->Add(u, v, us);
        }
        summary.gated += static_cast<std::int64_t>(state[w].gated.size());
      });
  state.clear();
  timer.Step("decode_and_gate");

  // Amplitudes relative to the sound area: its median cell is the 0 dB
  // level, so a defect shows as a negative value. (The median of the cells,
  // not of the A-scans: each piece of surface counts once, however many
  // A-scans fell on it, as at a line's turn-around.)
  imaging::Cscan amp = amplitude->Build();
  amplitude.reset();
  const imaging::Cscan time = tof->Build();
  tof.reset();
  summary.reference_db = imaging::FiniteMedian(amp.values);
  for (double& v : amp.values) v -= summary.reference_db;
  timer.Step("grid");

  // Indications, sized with the job's own beam at mid-wall (through
  // transmission carries no depth).
  const auto& setup = model.setup();
  const double mid_wall_mm =
      setup.nominal_water_path_tx_mm + 0.5 * setup.wall.thickness_mm;
  const imaging::BeamSizer sizer(
      imaging::SelectDefectKernel(model, mid_wall_mm));
  imaging::IndicationOptions options;
  options.threshold_db = spec.threshold_db;
  options.min_area_mm2 = spec.min_area_mm2;
  const imaging::IndicationReport indications =
      imaging::FindIndications(amp, sizer, options);
  summary.indications = indications.items.size();
  timer.Step("indications");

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

  // Each artifact is encoded, stored and freed before the next, all in one
  // transaction: the job gets all of them or none.
  storage::ArtifactRepository artifacts(db);
  storage::Transaction tx(db);
  const auto put = [&](const char* name, const char* type,
                       std::span<const std::uint8_t> bytes) {
    artifacts.Put(job_id, name, type, std::as_bytes(bytes));
  };
  // The grids' text documents and the mesh's encodings are written once, a
  // row at a time, into spill files beside the database and copied into
  // their blobs in pieces: none is ever whole in memory, nor is the mesh.
  // A spill file that cannot be made or written (a full disk) fails the
  // stage saying so; the transaction keeps nothing of it.
  const auto spilled = [&](const char* name, const char* type,
                           const std::function<void(const SpillSink&)>& write) {
    try {
      PutSpilled(artifacts, job_id, name, type,
                 SpillDirectoryFor(db.filename()), write);
    } catch (const std::system_error& e) {
      throw SpillError("imaging", name, e);
    }
  };
  const auto put_text = [&](const char* name, const char* type,
                            const auto& write) {
    spilled(name, type, [&](const SpillSink& sink) {
      write([&](std::string_view text) {
        sink(std::as_bytes(std::span<const char>(text)));
      });
    });
  };
  put_text("cscan.json", "application/json",
           [&](const imaging::TextSink& s) { api::WriteCscanJson(amp, s); });
  put_text("cscan_tof.json", "application/json",
           [&](const imaging::TextSink& s) { api::WriteCscanJson(time, s); });
  put_text("cscan.csv", "text/csv",
           [&](const imaging::TextSink& s) { imaging::WriteCscanCsv(amp, s); });
  artifacts.Put(job_id, "indications.json", "application/json",
                Text(api::IndicationsJson(indications)));
  timer.Step("encode");
  imaging::CscanRenderOptions render;
  render.job = job_id;
  put("cscan.png", "image/png", imaging::CscanPng(amp, render));
  {
    // The mesh is computed a row of cells at a time as each encoding is
    // written (BuildCscanMesh's mesh, bit for bit).
    imaging::CscanMeshRows mesh(amp, surface, render);
    const auto put_mesh = [&](const char* name, const char* type,
                              const auto& write) {
      spilled(name, type, [&](const SpillSink& sink) {
        write([&](std::span<const std::uint8_t> bytes) {
          sink(std::as_bytes(bytes));
        });
      });
    };
    put_mesh("cscan3d.ply", "application/x-ply",
             [&](const imaging::ByteSink& s) { imaging::WritePly(mesh, s); });
    put_mesh("cscan3d.glb", "model/gltf-binary",
             [&](const imaging::ByteSink& s) { imaging::WriteGlb(mesh, s); });
  }
  timer.Step("render");
  // The steps before the commit (its own time is in the job's).
  report["timing_s"] = timer.json();
  artifacts.Put(job_id, "imaging.json", "application/json", Text(report));
  tx.Commit();
  return summary;
}

}  // namespace utcell::jobs
