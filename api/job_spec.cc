#include "api/job_spec.h"

#include <utility>
#include <vector>

#include "api/spec_codec.h"

namespace utcell::api {
namespace {

// Each block's table is built once and lives for the process: the tables of
// nested blocks are referred to by the tables that hold them.

const SpecCodec<planning::UvRegion>& RegionCodec() {
  static const auto* codec = [] {
    auto* c = new SpecCodec<planning::UvRegion>(
        "The scanned region in the surface's (u, v), mm; left out, the whole "
        "surface");
    const auto range = [](std::string name, double planning::UvRegion::*lo,
                          double planning::UvRegion::*hi) {
      SpecCodec<planning::UvRegion>::Member m;
      m.name = name;
      m.required = true;
      m.schema = {{"type", "array"},
                  {"items", {{"type", "number"}}},
                  {"minItems", 2},
                  {"maxItems", 2},
                  {"x-unit", "mm"},
                  {"description", "[min, max] of " + name + " (mm), min < max"},
                  {"examples", {{150, 350}}}};
      m.decode = [lo, hi](Validator& v, const std::string& p,
                          planning::UvRegion& out) {
        auto r = v.Vector(p, 2);
        if (!r) return;
        if (!((*r)[0] < (*r)[1])) {
          v.Error(p, "must be [min, max] with min < max");
          return;
        }
        out.*lo = (*r)[0];
        out.*hi = (*r)[1];
      };
      m.encode = [lo, hi](const planning::UvRegion& r) {
        return nlohmann::json::array({r.*lo, r.*hi});
      };
      return m;
    };
    c->Custom(range("u", &planning::UvRegion::u_min_mm,
                    &planning::UvRegion::u_max_mm))
        .Custom(range("v", &planning::UvRegion::v_min_mm,
                      &planning::UvRegion::v_max_mm));
    return c;
  }();
  return *codec;
}

const SpecCodec<ScanSpec>& ScanCodec() {
  static const auto* codec = [] {
    auto* c = new SpecCodec<ScanSpec>(
        "The raster on the part's surface (the CAM step) and its "
        "post-processing");
    const NumberRule pitch{.max = 1e5, .exclusive_min = 0};
    c->String("surface", &ScanSpec::surface,
              "A surface of the part (its `surfaces` name them)", "x+",
              /*required=*/true, 1024);
    SpecCodec<ScanSpec>::Member region;
    region.name = "region_mm";
    region.schema = RegionCodec().Schema();
    region.decode = [](Validator& v, const std::string& p, ScanSpec& out) {
      planning::UvRegion r;
      const size_t before = v.errors().size();
      RegionCodec().DecodeInto(v, p, r);
      if (v.errors().size() == before) out.raster.region_mm = r;
    };
    region.encode = [](const ScanSpec& s) {
      return s.raster.region_mm ? RegionCodec().Encode(*s.raster.region_mm)
                                : nlohmann::json();
    };
    c->Custom(std::move(region));
    SpecCodec<ScanSpec>::Member pattern;
    pattern.name = "pattern";
    pattern.schema = {{"type", "string"},
                      {"enum", {"zigzag", "oneway"}},
                      {"description",
                       "zigzag: every other line backwards; oneway: every "
                       "line the same way"}};
    pattern.decode = [](Validator& v, const std::string& p, ScanSpec& out) {
      if (auto s = v.Enum(p, {"zigzag", "oneway"}))
        out.raster.pattern = *s == "oneway" ? planning::RasterPattern::kOneWay
                                            : planning::RasterPattern::kZigzag;
    };
    pattern.encode = [](const ScanSpec& s) {
      return nlohmann::json(s.raster.pattern == planning::RasterPattern::kOneWay
                                ? "oneway"
                                : "zigzag");
    };
    c->Custom(std::move(pattern));
    SpecCodec<ScanSpec>::Member axis;
    axis.name = "scan_axis";
    axis.schema = {{"type", "string"},
                   {"enum", {"u", "v"}},
                   {"description", "The surface axis the lines run along"}};
    axis.decode = [](Validator& v, const std::string& p, ScanSpec& out) {
      if (auto s = v.Enum(p, {"u", "v"}))
        out.raster.scan_axis =
            *s == "v" ? planning::ScanAxis::kV : planning::ScanAxis::kU;
    };
    axis.encode = [](const ScanSpec& s) {
      return nlohmann::json(s.raster.scan_axis == planning::ScanAxis::kV ? "v"
                                                                         : "u");
    };
    c->Custom(std::move(axis));
    c->Number("step_pitch_mm", &ScanSpec::raster,
              &planning::RasterSpec::step_pitch_mm, pitch, "mm",
              "Distance between lines", 0.5, true);
    c->Number("sampling_pitch_mm", &ScanSpec::raster,
              &planning::RasterSpec::sampling_pitch_mm, pitch, "mm",
              "Distance between points (A-scans) along a line", 0.5, true);
    c->Number("speed_mm_per_s", &ScanSpec::speed_mm_per_s,
              {.max = 2000, .exclusive_min = 0}, "mm/s",
              "The probe's speed along the lines", 50);
    c->Number("lead_in_mm", &ScanSpec::raster,
              &planning::RasterSpec::lead_in_mm, {.min = 0, .max = 1000}, "mm",
              "Path before each line's first point (no A-scans)", 0, false);
    c->Number("lead_out_mm", &ScanSpec::raster,
              &planning::RasterSpec::lead_out_mm, {.min = 0, .max = 1000}, "mm",
              "Path after each line's last point (no A-scans)", 0, false);
    c->Bool("x_axis_constraint", &ScanSpec::x_axis_constraint,
            "Post-process the point frames with the X-axis constraint (seed "
            "000 §4)");
    return c;
  }();
  return *codec;
}

const SpecCodec<CellSpec>& CellCodec() {
  static const auto* codec = [] {
    auto* c = new SpecCodec<CellSpec>(
        "The cell the job runs in: the dual-robot cell of seed 000 (preset, "
        "master_tool) or a stored cell (id, version)");
    SpecCodec<CellSpec>::Member preset;
    preset.name = "preset";
    preset.schema = {{"type", "string"},
                     {"enum", {"dual_staubli"}},
                     {"description", "The built-in cell"}};
    preset.decode = [](Validator& v, const std::string& p, CellSpec& out) {
      if (auto s = v.Enum(p, {"dual_staubli"})) out.preset = *s;
    };
    preset.encode = [](const CellSpec& s) {
      return s.id.empty() ? nlohmann::json(s.preset) : nlohmann::json();
    };
    c->Custom(std::move(preset));
    SpecCodec<CellSpec>::Member tool;
    tool.name = "master_tool";
    tool.schema = {{"type", "string"},
                   {"enum", {"extension_arm", "probe"}},
                   {"description",
                    "The preset's master tool: the extension arm inside the "
                    "part, or the probe on the flange (seed 000 Fig. 2); a "
                    "stored cell names its tools itself"}};
    tool.decode = [](Validator& v, const std::string& p, CellSpec& out) {
      if (auto s = v.Enum(p, {"extension_arm", "probe"}))
        out.master_tool = *s == "probe" ? cell::MasterTool::kProbe
                                        : cell::MasterTool::kExtensionArm;
    };
    tool.encode = [](const CellSpec& s) {
      return s.id.empty()
                 ? nlohmann::json(std::string(cell::ToString(s.master_tool)))
                 : nlohmann::json();
    };
    c->Custom(std::move(tool));
    SpecCodec<CellSpec>::Member id;
    id.name = "id";
    id.schema = {{"type", "string"},
                 {"maxLength", 64},
                 {"description",
                  "A stored cell (GET /api/v1/cells); instead of preset and "
                  "master_tool"},
                 {"examples", {"dual_staubli"}}};
    id.decode = [](Validator& v, const std::string& p, CellSpec& out) {
      auto s = v.String(p, true, 64);
      if (!s) return;
      if (s->empty()) {
        v.Error(p, "must not be empty");
        return;
      }
      const std::string parent = p.substr(0, p.size() - 3);
      for (const char* other : {"preset", "master_tool"}) {
        if (v.Find(parent + "/" + other, false))
          v.Error(parent + "/" + other,
                  "is for the preset; a stored cell (id) names its tools "
                  "itself");
      }
      out.id = *s;
    };
    id.encode = [](const CellSpec& s) {
      return s.id.empty() ? nlohmann::json() : nlohmann::json(s.id);
    };
    c->Custom(std::move(id));
    SpecCodec<CellSpec>::Member version;
    version.name = "version";
    version.schema = {{"type", "integer"},
                      {"minimum", 1},
                      {"description",
                       "The stored cell's version (default: its current one, "
                       "recorded at admission)"}};
    version.decode = [](Validator& v, const std::string& p, CellSpec& out) {
      if (!v.Find(p.substr(0, p.size() - 8) + "/id", false)) {
        v.Error(p, "is the version of a stored cell; give its id too");
        return;
      }
      if (auto x = v.Number(p, {.min = 1, .max = 1e15, .integer = true}))
        out.version = static_cast<std::int64_t>(*x);
    };
    version.encode = [](const CellSpec& s) {
      return s.version && !s.id.empty() ? nlohmann::json(*s.version)
                                        : nlohmann::json();
    };
    c->Custom(std::move(version));
    return c;
  }();
  return *codec;
}

const SpecCodec<ProbeSpec>& ProbeCodec() {
  static const auto* codec = [] {
    auto* c = new SpecCodec<ProbeSpec>(
        "Both probes of the pair (circular piston transducers)");
    c->Number("frequency_mhz", &ProbeSpec::frequency_mhz,
              {.min = 0.1, .max = 50}, "MHz", "Centre frequency", 2.25)
        .Number("element_diameter_mm", &ProbeSpec::element_diameter_mm,
                {.min = 1, .max = 100}, "mm", "Element diameter", 12.7)
        .Number("bandwidth", &ProbeSpec::bandwidth,
                {.max = 2, .exclusive_min = 0}, "",
                "Fractional -6 dB bandwidth", 0.6);
    return c;
  }();
  return *codec;
}

const SpecCodec<UltrasoundSpec>& UltrasoundCodec() {
  static const auto* codec = [] {
    auto* c = new SpecCodec<UltrasoundSpec>(
        "The probes, water paths, pulser-receiver and digitizer");
    c->Object("probe", &UltrasoundSpec::probe, ProbeCodec());
    SpecCodec<UltrasoundSpec>::Member path;
    path.name = "water_path_mm";
    const NumberRule rule{.max = 500, .exclusive_min = 0};
    path.schema = {
        {"oneOf",
         {SpecCodec<UltrasoundSpec>::NumberSchema(rule, "mm",
                                                  "Each side's water path", 60),
          {{"type", "string"},
           {"enum", {"optimal"}},
           {"description",
            "The beam model's last on-axis maximum for the probe in water "
            "(seed 000 §5.1: 58-70 mm for 2.25 MHz, 12.7 mm)"}}}},
        {"default", "optimal"},
        {"description", "Each side's water path (mm), or \"optimal\""}};
    path.decode = [rule](Validator& v, const std::string& p,
                         UltrasoundSpec& out) {
      const nlohmann::json* node = v.Find(p, true);
      if (node && node->is_string() && *node == "optimal") {
        out.water_path_mm.reset();
      } else if (auto x = v.Number(p, rule)) {
        out.water_path_mm = *x;
      }
    };
    path.encode = [](const UltrasoundSpec& u) {
      return u.water_path_mm ? nlohmann::json(*u.water_path_mm)
                             : nlohmann::json("optimal");
    };
    c->Custom(std::move(path));
    // The receiver gain range of the pulser-receiver (5077PR class).
    c->Number("gain_db", &UltrasoundSpec::gain_db, {.min = -20, .max = 100},
              "dB", "Receiver gain", 20);
    // The digitizer samples at 1–250 MHz (hw/emulated_ultrasound.h).
    c->Number("sample_rate_mhz", &UltrasoundSpec::digitizer,
              &planning::DigitizerSettings::sample_rate_mhz,
              {.min = 1, .max = 250}, "MHz", "Digitizer sample rate", 50)
        .Number("record_length_us", &UltrasoundSpec::digitizer,
                &planning::DigitizerSettings::record_length_us,
                {.max = 1000, .exclusive_min = 0}, "us", "A-scan record length",
                20);
    return c;
  }();
  return *codec;
}

const SpecCodec<GateSpec>& GateCodec() {
  static const auto* codec = [] {
    auto* c = new SpecCodec<GateSpec>(
        "The amplitude gate; each bound left out is the default gate's, "
        "centred on the expected through-transmission arrival");
    c->OptionalNumber("start_us", &GateSpec::start_us,
                      {.min = 0, .max = 100000}, "us",
                      "Gate start, from the pulse", 40)
        .OptionalNumber("length_us", &GateSpec::length_us,
                        {.max = 10000, .exclusive_min = 0}, "us", "Gate length",
                        4)
        .OptionalNumber("threshold_percent_fsh",
                        &GateSpec::threshold_percent_fsh,
                        {.min = 0, .max = 100}, "%",
                        "Time-of-flight threshold, percent of full screen "
                        "height",
                        20);
    return c;
  }();
  return *codec;
}

const SpecCodec<ImagingSpec>& ImagingCodec() {
  static const auto* codec = [] {
    auto* c = new SpecCodec<ImagingSpec>(
        "The C-scan's gate and the indications' segmentation");
    c->Object("gate", &ImagingSpec::gate, GateCodec())
        .Number("threshold_db", &ImagingSpec::threshold_db,
                {.max = 60, .exclusive_min = 0}, "dB",
                "Signal drop below the sound area that makes an indication",
                1.5)
        .Number("min_area_mm2", &ImagingSpec::min_area_mm2,
                {.min = 0, .max = 1e6}, "mm2", "Smallest indication reported",
                2);
    return c;
  }();
  return *codec;
}

// The members of the emulation block that are not plain doubles.
SpecCodec<EmulationSpec>::Member ClockMember() {
  SpecCodec<EmulationSpec>::Member clock;
  clock.name = "clock";
  clock.schema = {{"type", "string"},
                  {"enum", {"fast", "realtime"}},
                  {"description",
                   "fast: as fast as the machine computes; realtime: the "
                   "cell's own time"}};
  clock.decode = [](Validator& v, const std::string& p, EmulationSpec& out) {
    if (auto s = v.Enum(p, {"fast", "realtime"}))
      out.options.clock =
          *s == "realtime" ? hw::ClockKind::kRealtime : hw::ClockKind::kFast;
  };
  clock.encode = [](const EmulationSpec& e) {
    return nlohmann::json(
        e.options.clock == hw::ClockKind::kRealtime ? "realtime" : "fast");
  };
  return clock;
}

SpecCodec<EmulationSpec>::Member SeedMember() {
  SpecCodec<EmulationSpec>::Member seed;
  seed.name = "seed";
  const NumberRule seed_rule{
      .min = 0, .max = 9007199254740991.0, .integer = true};
  seed.schema = SpecCodec<EmulationSpec>::NumberSchema(
      seed_rule, "", "Seed of the emulation's random faults and noise", 1);
  seed.decode = [seed_rule](Validator& v, const std::string& p,
                            EmulationSpec& out) {
    if (v.Number(p, seed_rule))
      out.options.seed = v.Find(p, true)->get<std::uint64_t>();
  };
  seed.encode = [](const EmulationSpec& e) {
    return nlohmann::json(e.options.seed);
  };
  return seed;
}

SpecCodec<EmulationSpec>::Member StopAtPointMember() {
  SpecCodec<EmulationSpec>::Member stop;
  stop.name = "controller_stop_at_point";
  const NumberRule stop_rule{.min = 0, .max = 2147483647.0, .integer = true};
  stop.schema = SpecCodec<EmulationSpec>::NumberSchema(
      stop_rule, "",
      "The master controller stops (a fault) on reaching this plan point", 100);
  stop.decode = [stop_rule](Validator& v, const std::string& p,
                            EmulationSpec& out) {
    if (auto x = v.Number(p, stop_rule))
      out.options.controller_stop_at_point = static_cast<int>(*x);
  };
  stop.encode = [](const EmulationSpec& e) {
    return e.options.controller_stop_at_point
               ? nlohmann::json(*e.options.controller_stop_at_point)
               : nlohmann::json();
  };
  return stop;
}

SpecCodec<EmulationSpec>::Member NoiseMember() {
  SpecCodec<EmulationSpec>::Member noise;
  noise.name = "noise_db";
  const NumberRule noise_rule{.min = -120, .max = 0};
  noise.schema = SpecCodec<EmulationSpec>::NumberSchema(
      noise_rule, "dB",
      "Electronic noise relative to full scale; left out, 1 count rms", -80);
  noise.decode = [noise_rule](Validator& v, const std::string& p,
                              EmulationSpec& out) {
    if (auto x = v.Number(p, noise_rule)) out.options.noise_db = *x;
  };
  noise.encode = [](const EmulationSpec& e) {
    return e.options.noise_db ? nlohmann::json(*e.options.noise_db)
                              : nlohmann::json();
  };
  return noise;
}

const SpecCodec<EmulationSpec>& EmulationCodec() {
  static const auto* codec = [] {
    using Options = hw::EmulationOptions;
    auto* c = new SpecCodec<EmulationSpec>(
        "The emulated cell: clock, seed and the faults it injects");
    c->Custom(ClockMember()).Custom(SeedMember());
    // The doubles of the options, each a member of the same name.
    struct Double {
      const char* name;
      double Options::*field;
      NumberRule rule;
      const char* unit;
      const char* doc;
    };
    const Double doubles[] = {{"sync_offset_ms",
                               &Options::sync_offset_ms,
                               {.min = 0, .max = 1000},
                               "ms",
                               "The slave controller behind the master"},
                              {"sync_jitter_ms",
                               &Options::sync_jitter_ms,
                               {.min = 0, .max = 100},
                               "ms",
                               "Standard deviation of a further per-cycle lag"},
                              {"position_noise_mm",
                               &Options::position_noise_mm,
                               {.min = 0, .max = 10},
                               "mm",
                               "Encoder position noise"},
                              {"missed_trigger_rate",
                               &Options::missed_trigger_rate,
                               {.min = 0, .max = 1},
                               "",
                               "Fraction of triggers the board misses"},
                              {"gain_drift_db",
                               &Options::gain_drift_db,
                               {.min = -40, .max = 40},
                               "dB",
                               "Gain drift over the whole scan"}};
    for (const Double& d : doubles) {
      SpecCodec<EmulationSpec>::Member m;
      m.name = d.name;
      m.schema =
          SpecCodec<EmulationSpec>::NumberSchema(d.rule, d.unit, d.doc, 0);
      m.decode = [field = d.field, rule = d.rule](
                     Validator& v, const std::string& p, EmulationSpec& out) {
        if (auto x = v.Number(p, rule)) out.options.*field = *x;
      };
      m.encode = [field = d.field](const EmulationSpec& e) {
        return nlohmann::json(e.options.*field);
      };
      c->Custom(std::move(m));
    }
    c->Custom(StopAtPointMember()).Custom(NoiseMember());
    return c;
  }();
  return *codec;
}

// The members every raster job has, on a table of `Spec` (a PlanJobSpec or
// one derived from it).
template <class Spec>
void AddRasterMembers(SpecCodec<Spec>& c, const char* mode) {
  typename SpecCodec<Spec>::Member m;
  m.name = "mode";
  m.required = true;
  m.schema = {
      {"type", "string"}, {"enum", {mode}}, {"description", "The job's mode"}};
  // The route chose the table by the mode; a stored spec of another mode is
  // refused here.
  m.decode = [mode](Validator& v, const std::string& p, Spec&) {
    v.Enum(p, {mode});
  };
  m.encode = [](const Spec& s) { return nlohmann::json(s.mode); };
  c.Custom(std::move(m));
  typename SpecCodec<Spec>::Member part;
  part.name = "part_id";
  part.required = true;
  part.schema = {{"type", "string"},
                 {"minLength", 1},
                 {"maxLength", 1024},
                 {"description", "The part to scan (POST /api/v1/parts)"},
                 {"examples", {"p-0123456789abcdef"}}};
  part.decode = [](Validator& v, const std::string& p, Spec& out) {
    auto s = v.String(p);
    if (s && s->empty()) v.Error(p, "must name a part, not be empty");
    if (s && !s->empty()) out.part_id = *s;
  };
  part.encode = [](const Spec& s) { return nlohmann::json(s.part_id); };
  c.Custom(std::move(part));
  c.Object("scan", &Spec::scan, ScanCodec(), /*required=*/true)
      .Object("cell", &Spec::cell, CellCodec())
      .Object("ultrasound", &Spec::ultrasound, UltrasoundCodec());
}

const SpecCodec<PlanJobSpec>& PlanCodec() {
  static const auto* codec = [] {
    auto* c = new SpecCodec<PlanJobSpec>(
        "A plan job: the raster, its post-processing and the cell's pairing "
        "and checks, without acquisition");
    AddRasterMembers(*c, "plan");
    // A scan request re-sent as a plan: its emulation and imaging blocks
    // are validated, but a plan has no use for them.
    c->Ignored("emulation", EmulationCodec().Schema(),
               [](Validator& v, const std::string& p) {
                 EmulationSpec unused;
                 EmulationCodec().DecodeInto(v, p, unused);
               });
    c->Ignored("imaging", ImagingCodec().Schema(),
               [](Validator& v, const std::string& p) {
                 ImagingSpec unused;
                 ImagingCodec().DecodeInto(v, p, unused);
               });
    return c;
  }();
  return *codec;
}

const SpecCodec<ScanJobSpec>& ScanJobCodec() {
  static const auto* codec = [] {
    auto* c = new SpecCodec<ScanJobSpec>(
        "A through-transmission scan job (seed 000): a plan, the emulated "
        "acquisition and the imaging");
    AddRasterMembers(*c, "through_transmission");
    c->Object("emulation", &ScanJobSpec::emulation, EmulationCodec())
        .Object("imaging", &ScanJobSpec::imaging, ImagingCodec());
    // Optional and left out when not given: a raster scan's stored spec is
    // as it was.
    SpecCodec<ScanJobSpec>::Member motion;
    motion.name = "motion";
    motion.schema = {
        {"type", "object"},
        {"description",
         "The arms' joints from uploaded VAL3 programs (POST "
         "/api/v1/programs) instead of the raster's IK: the programs must "
         "hold the raster's points, the master gating its lines, unless "
         "points is \"program\": the scan's points are then the programs' "
         "own (docs/programs.md)"},
        {"required", {"type", "program_id"}},
        {"additionalProperties", false},
        {"properties",
         {{"type", {{"type", "string"}, {"enum", {"val3"}}}},
          {"program_id", {{"type", "string"}, {"minLength", 1}}},
          {"points",
           {{"type", "string"},
            {"enum", {"raster", "program"}},
            {"default", "raster"},
            {"description",
             "raster: the programs must hold the request's raster points; "
             "program: the A-scans are where the board triggers on the "
             "programs' executed path (every sampling pitch while the "
             "master's gate is high), their (u, v) the master's probe "
             "projected on the surface"}}}}}};
    motion.decode = [](Validator& v, const std::string& p, ScanJobSpec& out) {
      if (!v.Object(p, true)) return;
      v.RejectUnknown(p, {"type", "program_id", "points"});
      if (v.Find(p + "/points", false)) {
        const auto points = v.Enum(p + "/points", {"raster", "program"});
        out.motion_own_points = points && *points == "program";
      }
      if (!v.Find(p + "/type", false)) {
        v.Error(p + "/type", "is required");
      } else {
        v.Enum(p + "/type", {"val3"});
      }
      if (!v.Find(p + "/program_id", false)) {
        v.Error(p + "/program_id", "is required");
        return;
      }
      auto id = v.String(p + "/program_id");
      if (id && id->empty()) v.Error(p + "/program_id", "must not be empty");
      if (id && !id->empty()) out.motion_program_id = *id;
    };
    motion.encode = [](const ScanJobSpec& s) {
      if (s.motion_program_id.empty()) return nlohmann::json();
      nlohmann::json m{{"type", "val3"}, {"program_id", s.motion_program_id}};
      if (s.motion_own_points) m["points"] = "program";
      return m;
    };
    c->Custom(std::move(motion));
    return c;
  }();
  return *codec;
}

template <class Spec>
bool Decode(Validator& v, const SpecCodec<Spec>& codec, Spec& spec) {
  const size_t before = v.errors().size();
  codec.DecodeInto(v, "", spec);
  return v.errors().size() == before;
}

}  // namespace

bool DecodeJobSpec(Validator& v, PlanJobSpec& spec) {
  return Decode(v, PlanCodec(), spec);
}

bool DecodeJobSpec(Validator& v, ScanJobSpec& spec) {
  return Decode(v, ScanJobCodec(), spec);
}

nlohmann::json EncodeJobSpec(const PlanJobSpec& spec) {
  return PlanCodec().Encode(spec);
}

nlohmann::json EncodeJobSpec(const ScanJobSpec& spec) {
  return ScanJobCodec().Encode(spec);
}

nlohmann::json JobSpecSchemas() {
  return {{"ScanSpec", ScanCodec().Schema()},
          {"CellSpec", CellCodec().Schema()},
          {"UltrasoundSpec", UltrasoundCodec().Schema()},
          {"EmulationSpec", EmulationCodec().Schema()},
          {"ImagingSpec", ImagingCodec().Schema()},
          {"PlanJobSpec", PlanCodec().Schema()},
          {"ScanJobSpec", ScanJobCodec().Schema()}};
}

}  // namespace utcell::api
