#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>

#include "api/validate.h"
#include "engine/cell/cell.h"
#include "engine/planning/estimate.h"
#include "engine/planning/raster.h"
#include "hw/emulation.h"

namespace utcell::api {

// The typed job specs of POST /api/v1/jobs (docs/api.md): each
// request block decoded, validated and defaulted once, here, by the tables of
// api/job_spec.cc (SpecCodec), which also give the canonical spec that the
// job stores and GET /api/v1/jobs/{id} returns as "request", and the blocks'
// JSON Schemas in the OpenAPI document. What depends on the part (the
// surface's name, the region inside it) is checked on the part by
// CheckScanOnPart (api/scan_json.h); the pipelines take these values, never
// JSON.

/// "scan": where and how the raster runs on the part's surface.
struct ScanSpec {
  std::string surface;
  /// region_mm (nullopt: the whole surface), pattern, scan_axis, the two
  /// pitches and the lead-in/out.
  planning::RasterSpec raster;
  double speed_mm_per_s = 50.0;
  /// The X-axis-constraint post-processing of seed 000 §4.
  bool x_axis_constraint = true;
};

/// "cell": the dual-robot cell of seed 000 and its master's tool, or a
/// stored cell (POST /api/v1/cells) by id. Admission resolves the id to the
/// cell's current version (unless the request names one), which the
/// canonical spec records: {"id", "version"}.
struct CellSpec {
  std::string preset = "dual_staubli";
  cell::MasterTool master_tool = cell::MasterTool::kExtensionArm;
  std::string id;  ///< empty: the preset
  std::optional<std::int64_t> version;
};

/// "ultrasound/probe": both probes of the through-transmission pair.
struct ProbeSpec {
  double frequency_mhz = 2.25;
  double element_diameter_mm = 12.7;
  double bandwidth = 0.6;  ///< fractional −6 dB bandwidth
};

/// "ultrasound": the probes, the water path and the pulser-receiver and
/// digitizer settings.
struct UltrasoundSpec {
  ProbeSpec probe;
  /// Each side's water path; nullopt: "optimal", the beam model's last
  /// on-axis maximum for the probe in water (seed 000 §5.1).
  std::optional<double> water_path_mm;
  double gain_db = 20.0;
  planning::DigitizerSettings digitizer;  ///< sample_rate_mhz, record_length_us
};

/// "imaging/gate": each bound left out is the default gate's, centred on
/// the expected arrival (server/jobs/scan_imaging.cc).
struct GateSpec {
  std::optional<double> start_us;
  std::optional<double> length_us;
  std::optional<double> threshold_percent_fsh;
};

/// "imaging": the gate and the indications' segmentation.
struct ImagingSpec {
  GateSpec gate;
  double threshold_db = 1.5;
  double min_area_mm2 = 2.0;
};

/// "emulation": the emulated cell's clock, seed and faults (hw/emulation.h),
/// whose seed is 1 when the request leaves it out.
struct EmulationSpec {
  hw::EmulationOptions options = [] {
    hw::EmulationOptions o;
    o.seed = 1;
    return o;
  }();
};

/// A job of mode "plan" on a part with surfaces: the raster, its
/// post-processing and the cell's pairing and checks.
struct PlanJobSpec {
  std::string mode = "plan";
  std::string part_id;
  ScanSpec scan;
  CellSpec cell;
  UltrasoundSpec ultrasound;
};

/// A job of mode "through_transmission": a plan, then the emulated
/// acquisition and the imaging.
struct ScanJobSpec : PlanJobSpec {
  ScanJobSpec() { mode = "through_transmission"; }
  EmulationSpec emulation;
  ImagingSpec imaging;
  /// "motion": {"type": "val3", "program_id"}: the arms' joints are those
  /// of uploaded VAL3 programs (POST /api/v1/programs, docs/programs.md)
  /// instead of the raster's IK. Empty: the raster's.
  std::string motion_program_id;
  /// "motion": {…, "points": "program"}: the scan's points are the
  /// programs' own (the board triggering on their executed path), not the
  /// request's raster; false ("raster", the default): the programs must hold
  /// the raster's points.
  bool motion_own_points = false;
};

/// Decodes a plan job's request (or its stored canonical spec) into `spec`:
/// every member validated with its pointer, unknown members refused
/// ("emulation" and "imaging" are taken and validated, so that a scan request
/// can be re-sent as a plan, but are not part of the plan's spec), defaults
/// filled in. What
/// fails to decode is recorded in `v` and keeps its default; returns whether
/// nothing failed. The part is not looked at (CheckScanOnPart).
bool DecodeJobSpec(Validator& v, PlanJobSpec& spec);
/// The same for mode "through_transmission".
bool DecodeJobSpec(Validator& v, ScanJobSpec& spec);

/// The canonical JSON of a spec: every member with its value, defaults
/// included (an unset optional member is left out). Decoding it gives the
/// same spec.
nlohmann::json EncodeJobSpec(const PlanJobSpec& spec);
nlohmann::json EncodeJobSpec(const ScanJobSpec& spec);

/// The JSON Schemas of the job blocks, by component name (ScanSpec,
/// CellSpec, UltrasoundSpec, EmulationSpec, ImagingSpec, PlanJobSpec,
/// ScanJobSpec), from the decoders' tables.
nlohmann::json JobSpecSchemas();

/// Decodes a job's stored spec (what POST stored: canonical for jobs queued
/// since specs are, the request as sent for older ones); throws
/// std::invalid_argument naming the first problem when it no longer decodes.
template <class Spec>
Spec DecodeStoredSpec(const nlohmann::json& stored) {
  Validator v(stored);
  Spec spec;
  if (!DecodeJobSpec(v, spec) || !v.ok()) {
    std::string why = v.errors().empty() ? std::string("it does not decode")
                                         : v.errors().front().pointer + ": " +
                                               v.errors().front().message;
    throw std::invalid_argument("the job's stored request: " + why);
  }
  return spec;
}

}  // namespace utcell::api
