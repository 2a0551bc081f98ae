#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "api/job_spec.h"
#include "api/live_scan.h"
#include "engine/imaging/cscan.h"
#include "engine/imaging/gate.h"
#include "engine/ultrasound/through_transmission.h"
#include "server/jobs/live_gates.h"
#include "server/jobs/pipeline.h"
#include "server/jobs/plan_pipeline.h"
#include "storage/database.h"

namespace utcell::jobs {

/// What the imaging stage measured (for the job's report and the logs).
struct ImagingSummary {
  imaging::Gate gate;
  std::int64_t gated = 0;     ///< A-scans gated
  std::int64_t skipped = 0;   ///< records without an A-scan
  double reference_db = 0.0;  ///< sound-area level re full scale
  std::size_t indications = 0;
  bool from_live = false;  ///< gates read from the acquisition's (LiveGates)
};

/// The imaging stage of a scan job (seed 000 §5, Fig. 14, 16, 17): gates every
/// stored A-scan (around the expected through-transmission arrival unless the
/// spec sets the gate), grids peak amplitude (dB re the sound-area level,
/// the median cell) and time of flight on the scanned surface's (u, v) at the
/// scan pitches, segments and sizes the indications with the job's beam, and
/// stores the artifacts cscan.json, cscan_tof.json, cscan.csv, cscan.png,
/// cscan3d.ply, cscan3d.glb, indications.json and imaging.json (with
/// "timing_s", the wall time of its steps), in one transaction. Memory: the
/// grids and one artifact at a time, nothing per A-scan. Two passes read the
/// scan in blocks of records: the positions place the grid
/// (imaging::GridSpecBuilder), then the A-scans are gated into it
/// (imaging::CscanBuilder). On a database file the blocks are read, decoded
/// and gated on a thread and read-only connection per core, and combined in
/// record order (RunInBlockOrder): the results do not depend on the number of
/// cores, bit for bit. When `live` holds the gates of every stored record,
/// taken by the acquisition with this very gate (LiveGates::Covers), both
/// passes read them instead, and nothing is decoded: the same C-scans, bit
/// for bit (see GateScan). The scan is read from `scan_db` (the job's scan
/// file, or `db`), the artifacts stored in `db`. Throws
/// StageError("imaging") when nothing could be gated.
/// The gate the imaging stage applies: the spec's, its missing members from
/// the default gate around the model's nominal direct arrival.
imaging::Gate ScanGate(const api::GateSpec& spec,
                       const ultrasound::ThroughTransmissionModel& model);

/// The pitches (and v period) of the imaging stage's grid, for the live
/// C-scan of the records acquired so far.
api::LiveScanLayout LiveScanLayoutOf(const ScanPlan& plan);

/// `steps`, when set, is called with (steps done, 4) after each of its
/// steps (positions, gating, indications), on the calling thread.
ImagingSummary BuildCscans(
    storage::Database& db, storage::Database& scan_db,
    const std::string& job_id, const ScanPlan& plan,
    const ultrasound::ThroughTransmissionModel& model,
    const api::ImagingSpec& spec,
    const std::function<void(int done, int total)>& steps = nullptr,
    const LiveGates* live = nullptr);

/// The stored scan's A-scans gated and gridded (BuildCscans' first two
/// steps, before the sound-area reference).
struct GatedCscans {
  imaging::Cscan amplitude;  ///< dB re full scale
  imaging::Cscan tof;        ///< µs
  std::int64_t gated = 0;    ///< A-scans gated
  std::int64_t skipped = 0;  ///< records without an A-scan
  bool from_live = false;    ///< read from `live` (else decoded)
};
/// Places the grid at `layout`'s pitches and period on the A-scans'
/// positions, then grids every A-scan's gate into it, both in record order:
/// from `live` when it covers every stored record with this gate and the
/// scan's settings, else reading and decoding the stored records (in
/// blocks, on every core of a database file). Either gives the same
/// C-scans, bit for bit. `timer`'s steps: "positions", then "gate" (from
/// `live`) or "decode_and_gate"; `placed` is called after the first.
/// Throws StageError("imaging") as BuildCscans, std::system_error when
/// `live`'s file cannot be read.
GatedCscans GateScan(storage::Database& scan_db, const std::string& job_id,
                     const imaging::Gate& gate,
                     const api::LiveScanLayout& layout, const LiveGates* live,
                     StepTimer* timer = nullptr,
                     const std::function<void()>& placed = nullptr);

}  // namespace utcell::jobs
