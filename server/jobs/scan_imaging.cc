#include "server/jobs/scan_imaging.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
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
#include "storage/acquisition_settings.h"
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

/// What the imaging needs to know of the stored records: their count, and
/// what makes one A-scan's samples interpretable (its settings).
struct StoredScan {
  std::int64_t records = 0;
  std::size_t samples = 0;  ///< a record's
  double start_us = 0.0;
  double rate_mhz = 0.0;
  int full_scale = 0;
};

StoredScan ReadStoredScan(storage::ScanRepository& scans,
                          const std::string& job_id) {
  const auto info = scans.Info(job_id);
  if (!info) throw StageError("imaging", "the job stored no scan");
  const storage::AcquisitionSettings settings =
      storage::DecodeAcquisitionSettings(info->settings_json);
  if (!(settings.sample_rate_mhz > 0))
    throw StageError("imaging", "the scan's settings give no sample rate");
  return {.records = info->records_stored,
          .samples = static_cast<std::size_t>(info->samples_per_record),
          .start_us = settings.start_us,
          .rate_mhz = settings.sample_rate_mhz,
          .full_scale = settings.full_scale_counts};
}

/// The scan read in blocks of records, each block on a worker (a thread and
/// a read-only connection per core on a database file; the job's own
/// connection in memory), the workers' results consumed in block order: a
/// pass gives what one thread gives, bit for bit. About eight blocks a
/// worker, for balance, of at most 8192 records.
class ScanBlocks {
 public:
  ScanBlocks(storage::Database& scan_db, storage::ScanRepository& scans,
             std::int64_t total)
      : scan_db_(scan_db),
        scans_(scans),
        cores_(scan_db.is_memory() ? Parallelism{} : CoresParallelism()),
        workers_(std::max<std::size_t>(cores_.width, 1)),
        block_records_(std::clamp<std::int64_t>(
            (total + 8 * static_cast<std::int64_t>(workers_) - 1) /
                (8 * static_cast<std::int64_t>(workers_)),
            1, 8192)),
        blocks_(static_cast<std::size_t>((total + block_records_ - 1) /
                                         block_records_)),
        readers_(workers_) {}

  std::size_t workers() const { return workers_; }

  /// One pass: `produce(worker, repository, range)` reads a block's records
  /// on its worker, `consume(worker)` takes its results, in block order.
  void Pass(const std::function<void(std::size_t, storage::ScanRepository&,
                                     const storage::ScanChunkRange&)>& produce,
            const std::function<void(std::size_t)>& consume) {
    RunInBlockOrder(
        cores_, blocks_,
        [&](std::size_t w, std::size_t b) {
          produce(w, Repository(w), Range(b));
        },
        [&](std::size_t w, std::size_t) { consume(w); });
  }

 private:
  storage::ScanChunkRange Range(std::size_t b) const {
    const auto first = static_cast<std::int64_t>(b) * block_records_;
    return storage::ScanChunkRange{
        first, b + 1 == blocks_ ? std::numeric_limits<std::int64_t>::max()
                                : first + block_records_};
  }
  storage::ScanRepository& Repository(std::size_t w) {
    if (workers_ == 1) return scans_;
    Reader& r = readers_[w];
    if (!r.scans) {
      r.db = std::make_unique<storage::Database>(
          scan_db_.filename(),
          storage::OpenOptions{.mode = storage::OpenOptions::Mode::kReadOnly});
      r.scans = std::make_unique<storage::ScanRepository>(*r.db);
    }
    return *r.scans;
  }

  struct Reader {
    std::unique_ptr<storage::Database> db;
    std::unique_ptr<storage::ScanRepository> scans;
  };
  storage::Database& scan_db_;
  storage::ScanRepository& scans_;
  Parallelism cores_;
  std::size_t workers_;
  std::int64_t block_records_;
  std::size_t blocks_;
  std::vector<Reader> readers_;
};

/// The first pass: the positions of the A-scans place the grid on their
/// lattice (imaging::GridSpecBuilder at the plan's pitches along the
/// surface's u and v). Counts the records without an A-scan in `skipped`.
imaging::GridSpec PlaceGrid(ScanBlocks& blocks, const std::string& job_id,
                            imaging::GridSpecBuilder& lattice,
                            std::int64_t* skipped) {
  struct Worker {
    std::vector<std::array<double, 2>> positions;  // u, v
    std::int64_t skipped = 0;
  };
  std::vector<Worker> state(blocks.workers());
  blocks.Pass(
      [&](std::size_t w, storage::ScanRepository& scans,
          const storage::ScanChunkRange& range) {
        Worker& s = state[w];
        s.positions.clear();
        scans.ForEachChunkRecords(
            job_id,
            [&](const storage::ScanChunkView& chunk) {
              for (const storage::ScanRecord& r : chunk.records) {
                if (r.flags & kNoAscan)
                  ++s.skipped;
                else
                  s.positions.push_back({r.u_mm, r.v_mm});
              }
            },
            range);
      },
      [&](std::size_t w) {
        for (const auto& [u, v] : state[w].positions) lattice.Add(u, v);
      });
  for (const Worker& s : state) *skipped += s.skipped;
  return lattice.Build();
}

/// Throws StageError("imaging") when no A-scan can be gated: none was stored,
/// or the gate's window lies outside the records (which share their start
/// and length, so it lies in every record or in none).
void CheckGateInRecords(const imaging::Gate& gate, const StoredScan& scan,
                        std::int64_t candidates) {
  const std::vector<std::int16_t> silence(scan.samples, 0);
  const bool in_record =
      imaging::ApplyGate(
          gate, {silence, scan.start_us, scan.rate_mhz, scan.full_scale},
          scan.full_scale)
          .in_record;
  if (in_record && candidates > 0) return;
  const double record_us = static_cast<double>(scan.samples) / scan.rate_mhz;
  throw StageError(
      "imaging",
      "no A-scan could be gated: the gate [" + std::to_string(gate.start_us) +
          ", " + std::to_string(gate.start_us + gate.length_us) +
          "] us lies outside the record [" + std::to_string(scan.start_us) +
          ", " + std::to_string(scan.start_us + record_us) + "] us",
      {{"gated", 0}, {"outside_gate", in_record ? 0 : candidates}});
}

/// The second pass: every A-scan gated (peak amplitude in dB re full scale,
/// time of flight) straight into the two C-scans. Returns the A-scans gated.
std::int64_t GateInto(ScanBlocks& blocks, const std::string& job_id,
                      const imaging::Gate& gate, const StoredScan& scan,
                      imaging::CscanBuilder& amplitude,
                      imaging::CscanBuilder& tof) {
  const std::size_t n = scan.samples;
  std::vector<std::vector<std::array<double, 4>>> gated(
      blocks.workers());  // u, v, dB, tof
  std::int64_t count = 0;
  // The samples the gate reads, decoded alone (the records share their
  // start and length).
  const imaging::GateSamples window =
      imaging::GateSamplesOf(gate, scan.start_us, scan.rate_mhz, n);
  blocks.Pass(
      [&](std::size_t w, storage::ScanRepository& scans,
          const storage::ScanChunkRange& range) {
        gated[w].clear();
        scans.ForEachChunk(
            job_id,
            [&](const storage::ScanChunkView& chunk) {
              for (std::size_t i = 0; i < chunk.records.size(); ++i) {
                const storage::ScanRecord& r = chunk.records[i];
                if (r.flags & kNoAscan) continue;
                const imaging::GateResult g = imaging::ApplyGate(
                    gate,
                    {chunk.samples.subspan(i * n, n), scan.start_us,
                     scan.rate_mhz, scan.full_scale},
                    scan.full_scale);
                gated[w].push_back({r.u_mm, r.v_mm, g.amplitude_db, g.tof_us});
              }
            },
            range, {.first = window.first, .count = window.count});
      },
      [&](std::size_t w) {
        for (const auto& [u, v, db, us] : gated[w]) {
          amplitude.Add(u, v, db);
          tof.Add(u, v, us);
        }
        count += static_cast<std::int64_t>(gated[w].size());
      });
  return count;
}

/// imaging.json without its timings.
nlohmann::json ImagingReport(const ImagingSummary& summary,
                             std::int64_t outside,
                             const imaging::GridSpec& grid,
                             double sizing_plane_mm) {
  return {{"gate",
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
          {"sizing_plane_mm", sizing_plane_mm},
          {"indications", summary.indications}};
}

/// Stores the C-scan artifacts (cscan.json, cscan_tof.json, cscan.csv,
/// indications.json, cscan.png, cscan3d.ply, cscan3d.glb) through
/// `artifacts` (the caller's transaction gives the job all of them or
/// none). The grids' text documents and the mesh's encodings are written
/// once, a row at a time, into spill files beside the database, each an
/// independent task beside the picture and `find_indications` (which sets
/// `indications`), the tasks shared by two cores (`cores`); then copied
/// into their blobs in pieces, one after the other in the order above: none
/// is ever whole in memory, nor is the mesh. A spill file that cannot be
/// made or written (a full disk) fails the stage saying so. The texts'
/// encoding takes *text_s, the picture's and the mesh's *render_s (the sums
/// of their tasks' times).
void StoreCscanArtifacts(
    storage::ArtifactRepository& artifacts,
    const std::filesystem::path& spill_directory, const std::string& job_id,
    const imaging::Cscan& amp, const imaging::Cscan& time,
    const std::optional<imaging::IndicationReport>& indications,
    const std::function<void()>& find_indications,
    const parts::Surface& surface, const Parallelism& cores, StepTimer& timer,
    double* text_s, double* render_s) {
  // An artifact's bytes in a spill file of its own, written by `write`.
  struct Spilled {
    const char* name;
    const char* type;
    std::optional<SpillFile> file;
  };
  const auto spill = [&](Spilled& out,
                         const std::function<void(const SpillSink&)>& write) {
    try {
      out.file.emplace(spill_directory);
      write([&](std::span<const std::byte> bytes) { out.file->Append(bytes); });
    } catch (const std::system_error& e) {
      throw SpillError("imaging", out.name, e);
    }
  };
  const auto put = [&](const Spilled& in) {
    try {
      PutFromSpill(artifacts, job_id, in.name, in.type, *in.file);
    } catch (const std::system_error& e) {
      throw SpillError("imaging", in.name, e);
    }
  };
  const auto text = [&](Spilled& out, const auto& write) {
    spill(out, [&](const SpillSink& sink) {
      write([&](std::string_view piece) {
        sink(std::as_bytes(std::span<const char>(piece)));
      });
    });
  };
  const auto bytes = [&](Spilled& out, const auto& write) {
    spill(out, [&](const SpillSink& sink) {
      write([&](std::span<const std::uint8_t> piece) {
        sink(std::as_bytes(piece));
      });
    });
  };
  Spilled json{"cscan.json", "application/json", {}};
  Spilled tof_json{"cscan_tof.json", "application/json", {}};
  Spilled csv{"cscan.csv", "text/csv", {}};
  Spilled ply{"cscan3d.ply", "application/x-ply", {}};
  Spilled glb{"cscan3d.glb", "model/gltf-binary", {}};
  std::vector<std::uint8_t> png;
  imaging::CscanRenderOptions render;
  render.job = job_id;
  // The mesh's encodings compute it a row of cells at a time as each is
  // written (BuildCscanMesh's mesh, bit for bit), each from a source of
  // its own. A mesh part's C-scan is drawn on its own mesh instead, its
  // facets cut to edges of two cells (64² triangles a facet at most), built
  // once for both encodings.
  const auto* part_mesh = dynamic_cast<const parts::MeshSurface*>(&surface);
  const auto write_mesh = [&](Spilled& out, bool as_ply) {
    imaging::CscanMeshRows rows(amp, surface, render);
    bytes(out, [&](const imaging::ByteSink& s) {
      if (as_ply)
        imaging::WritePly(rows, s);
      else
        imaging::WriteGlb(rows, s);
    });
  };
  const auto write_part_mesh = [&] {
    const imaging::ColoredMesh on_part = imaging::BuildMeshSurfaceCscan(
        amp, *part_mesh, render,
        2 * std::max(amp.grid.pitch_u_mm, amp.grid.pitch_v_mm));
    imaging::ColoredMeshSource source(on_part);
    bytes(ply,
          [&](const imaging::ByteSink& s) { imaging::WritePly(source, s); });
    bytes(glb,
          [&](const imaging::ByteSink& s) { imaging::WriteGlb(source, s); });
  };
  // Independent tasks, each writing its own output from the C-scans (read
  // only), taken in this order by whichever core is free: the longest
  // first (on the tube: the mesh's encodings about 70-80 ms each, the
  // indications 70, the picture and the texts 15-25), so that both cores
  // end about together. Where each ran changes no byte of it.
  enum Task { kPly, kGlb, kIndications, kPng, kJson, kTofJson, kCsv, kTasks };
  std::array<double, kTasks> seconds{};
  std::atomic<int> next{0};
  cores.Run(2, [&](std::size_t) {
    for (int t; (t = next.fetch_add(1)) < kTasks;) {
      const auto start = std::chrono::steady_clock::now();
      switch (t) {
        case kPly:
          if (part_mesh)
            write_part_mesh();
          else
            write_mesh(ply, true);
          break;
        case kGlb:
          if (!part_mesh) write_mesh(glb, false);
          break;
        case kIndications:
          find_indications();
          break;
        case kPng:
          png = imaging::CscanPng(amp, render);
          break;
        case kJson:
          text(json, [&](const imaging::TextSink& s) {
            api::WriteCscanJson(amp, s);
          });
          break;
        case kTofJson:
          text(tof_json, [&](const imaging::TextSink& s) {
            api::WriteCscanJson(time, s);
          });
          break;
        case kCsv:
          text(csv, [&](const imaging::TextSink& s) {
            imaging::WriteCscanCsv(amp, s);
          });
          break;
      }
      seconds[static_cast<std::size_t>(t)] =
          std::chrono::duration<double>(std::chrono::steady_clock::now() -
                                        start)
              .count();
    }
  });
  *text_s = seconds[kJson] + seconds[kTofJson] + seconds[kCsv];
  *render_s = seconds[kPng] + seconds[kPly] + seconds[kGlb];
  timer.Step("encode_and_render");
  put(json);
  put(tof_json);
  put(csv);
  artifacts.Put(job_id, "indications.json", "application/json",
                Text(api::IndicationsJson(indications.value())));
  artifacts.Put(
      job_id, "cscan.png", "image/png",
      std::as_bytes(std::span<const std::uint8_t>(png.data(), png.size())));
  put(ply);
  put(glb);
  timer.Step("store");
}

}  // namespace

imaging::Gate ScanGate(const api::GateSpec& spec,
                       const ultrasound::ThroughTransmissionModel& model) {
  return GateOf(spec, model);
}

api::LiveScanLayout LiveScanLayoutOf(const ScanPlan& plan) {
  const bool along_u = plan.spec.scan.raster.scan_axis == parts::ScanAxis::kU;
  const double sampling = ActualSamplingPitchMm(plan);
  const double step = plan.raster.step_pitch_mm > 0
                          ? plan.raster.step_pitch_mm
                          : plan.spec.scan.raster.step_pitch_mm;
  const parts::UvBounds bounds = plan.surface->bounds();
  return {.pitch_u_mm = along_u ? sampling : step,
          .pitch_v_mm = along_u ? step : sampling,
          .v_period_mm =
              bounds.v_periodic ? bounds.v_max_mm - bounds.v_min_mm : 0.0};
}

GatedCscans GateScan(storage::Database& scan_db, const std::string& job_id,
                     const imaging::Gate& gate,
                     const api::LiveScanLayout& layout, const LiveGates* live,
                     StepTimer* timer, const std::function<void()>& placed) {
  const auto step = [&](const char* name) {
    if (timer) timer->Step(name);
  };
  storage::ScanRepository scans(scan_db);
  const StoredScan scan = ReadStoredScan(scans, job_id);
  GatedCscans out;
  // The acquisition's own gates stand for the stored records' when they
  // are theirs, every one: the same records, samples and gate through the
  // same ApplyGate, so the same numbers, in the same order.
  out.from_live = live != nullptr &&
                  live->Covers(scan.records, {.gate = gate,
                                              .start_us = scan.start_us,
                                              .rate_mhz = scan.rate_mhz,
                                              .full_scale = scan.full_scale,
                                              .samples = scan.samples});
  imaging::GridSpecBuilder lattice(layout.pitch_u_mm, layout.pitch_v_mm,
                                   layout.v_period_mm);
  const imaging::GriddingOptions gridding{.v_period_mm = layout.v_period_mm};
  // The builders hold their grids (12 bytes a cell each) until Build.
  std::optional<imaging::CscanBuilder> amplitude, tof;
  if (out.from_live) {
    live->ForEach([&](std::span<const LiveGate> gates) {
      for (const LiveGate& g : gates) lattice.Add(g.u_mm, g.v_mm);
    });
    out.skipped = live->skipped();
    const imaging::GridSpec grid = lattice.Build();
    step("positions");
    if (placed) placed();
    CheckGateInRecords(gate, scan, scan.records - out.skipped);
    amplitude.emplace(grid, imaging::Quantity::kAmplitudeDb, gridding);
    tof.emplace(grid, imaging::Quantity::kTimeOfFlightUs, gridding);
    live->ForEach([&](std::span<const LiveGate> gates) {
      for (const LiveGate& g : gates) {
        amplitude->Add(g.u_mm, g.v_mm, g.amplitude_db);
        tof->Add(g.u_mm, g.v_mm, g.tof_us);
      }
    });
    out.gated = live->gated();
    step("gate");
  } else {
    // Two passes over the stored scan, neither holding more than a block of
    // records per core: the grid, then the gated A-scans into it.
    ScanBlocks blocks(scan_db, scans, scan.records);
    const imaging::GridSpec grid =
        PlaceGrid(blocks, job_id, lattice, &out.skipped);
    step("positions");
    if (placed) placed();
    CheckGateInRecords(gate, scan, scan.records - out.skipped);
    amplitude.emplace(grid, imaging::Quantity::kAmplitudeDb, gridding);
    tof.emplace(grid, imaging::Quantity::kTimeOfFlightUs, gridding);
    out.gated = GateInto(blocks, job_id, gate, scan, *amplitude, *tof);
    step("decode_and_gate");
  }
  out.amplitude = amplitude->Build();
  amplitude.reset();
  out.tof = tof->Build();
  return out;
}

ImagingSummary BuildCscans(storage::Database& db, storage::Database& scan_db,
                           const std::string& job_id, const ScanPlan& plan,
                           const ultrasound::ThroughTransmissionModel& model,
                           const api::ImagingSpec& spec,
                           const std::function<void(int, int)>& steps,
                           const LiveGates* live) {
  const auto step = [&](int done) {
    if (steps) steps(done, 4);
  };
  StepTimer timer;
  ImagingSummary summary;
  summary.gate = GateOf(spec.gate, model);
  GatedCscans gated =
      GateScan(scan_db, job_id, summary.gate, LiveScanLayoutOf(plan), live,
               &timer, [&] { step(1); });
  summary.gated = gated.gated;
  summary.skipped = gated.skipped;
  summary.from_live = gated.from_live;
  const imaging::GridSpec grid = gated.amplitude.grid;
  step(2);

  // Amplitudes relative to the sound area: its median cell is the 0 dB
  // level, so a defect shows as a negative value. (The median of the cells,
  // not of the A-scans: each piece of surface counts once, however many
  // A-scans fell on it, as at a line's turn-around.)
  imaging::Cscan amp = std::move(gated.amplitude);
  const imaging::Cscan time = std::move(gated.tof);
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
  // Found on whichever core is free, beside the artifacts' encoding.
  std::optional<imaging::IndicationReport> indications;
  double indications_s = 0;
  const auto find_indications = [&] {
    const auto start = std::chrono::steady_clock::now();
    indications = imaging::FindIndications(amp, sizer, options);
    indications_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
            .count();
  };

  storage::ArtifactRepository artifacts(db);
  storage::Transaction tx(db);
  double text_s = 0, render_s = 0;
  StoreCscanArtifacts(artifacts, SpillDirectoryFor(db.filename()), job_id, amp,
                      time, indications, find_indications, *plan.surface,
                      db.is_memory() ? Parallelism{} : CoresParallelism(),
                      timer, &text_s, &render_s);
  summary.indications = indications->items.size();
  step(3);
  // Every candidate A-scan was gated (CheckGateInRecords): none lay outside.
  nlohmann::json report =
      ImagingReport(summary, /*outside=*/0, grid, mid_wall_mm);
  // The steps before the commit (its own time is in the job's).
  report["timing_s"] = timer.json();
  report["timing_s"]["indications"] = indications_s;
  report["timing_s"]["encode"] = text_s;
  report["timing_s"]["render"] = render_s;
  artifacts.Put(job_id, "imaging.json", "application/json", Text(report));
  tx.Commit();
  return summary;
}

}  // namespace utcell::jobs
