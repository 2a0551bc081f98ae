// Hostile and malformed requests against the real server (issue 11): a table
// of requests across every route of the OpenAPI document — broken JSON, wrong
// types, missing and extra fields, non-finite and huge numbers, pitches that
// would make billions of points, regions and defects outside the part,
// non-UTF-8 bytes, huge headers, oversized and truncated bodies, wrong content
// types, lying STL files, junk CSV lines, path traversal and SQL-looking ids.
// Every case gets its 4xx as problem+json naming the field, never a 5xx;
// afterwards the server is healthy and the data stored before the table is
// unchanged. Then slow clients: trickled headers and bodies are closed within
// the server's timeouts while other clients are served.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <functional>
#include <iostream>
#include <set>

#include "api/cell_json.h"
#include "server_process.h"
#include "tests/api/val3_zip_support.h"
#include "tests/support/raw_exchange.h"

namespace utcell::testing {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

// ------------------------------------------------------------------ requests

/// One hostile request and what the contract says the server answers.
struct Case {
  std::string name;
  std::string route;  ///< "METHOD /openapi/path/{id}" it exercises (coverage)
  std::string method;
  std::string target;
  std::string body;
  std::string content_type = "application/json";
  int status = 0;  ///< the expected 4xx
  /// What must be named: "/json/pointer" (an errors[].pointer equal to it or
  /// under it), "detail:text" (a substring of the detail), or "" (no field
  /// is at fault: status and problem+json only).
  std::string names;
  /// A member the problem must carry (e.g. "estimate").
  std::string member;
  std::string raw;  ///< when set, sent as is instead of method/target/body
  /// A truncated body: the server may close without an answer (after its
  /// body timeout) instead of answering 400.
  bool silent_close_ok = false;
  std::vector<std::string> extra_headers;  ///< "Name: value" lines
};

/// Parses the first HTTP response in `raw`; status 0 when there is none.
HttpResult ParseResponse(const std::string& raw) {
  HttpResult out;
  namespace http = boost::beast::http;
  http::response_parser<http::string_body> parser;
  parser.eager(true);
  parser.body_limit(1u << 30);
  if (raw.empty()) return out;
  boost::beast::error_code ec;
  parser.put(boost::asio::buffer(raw), ec);
  if (ec && ec != http::error::need_more) return out;
  if (!parser.is_header_done()) return out;
  if (!parser.is_done()) parser.put_eof(ec);
  auto& res = parser.get();
  out.status = static_cast<int>(res.result_int());
  out.body = res.body();
  for (auto& f : res) {
    std::string name(f.name_string());
    for (auto& ch : name) ch = static_cast<char>(std::tolower(ch));
    out.headers[name] = std::string(f.value());
  }
  return out;
}

std::string Serialize(const Case& c) {
  if (!c.raw.empty()) return c.raw;
  std::string r =
      c.method + " " + c.target + " HTTP/1.1\r\nHost: 127.0.0.1\r\n";
  r += "Connection: close\r\n";
  for (const auto& h : c.extra_headers) r += h + "\r\n";
  if (!c.content_type.empty() && (c.method == "POST" || !c.body.empty()))
    r += "Content-Type: " + c.content_type + "\r\n";
  if (c.method == "POST" || !c.body.empty())
    r += "Content-Length: " + std::to_string(c.body.size()) + "\r\n";
  r += "\r\n" + c.body;
  return r;
}

/// Checks one case's answer; returns "" when it is right, else why not.
std::string Judge(const Case& c, const RawExchange& x) {
  HttpResult r = ParseResponse(x.response);
  if (r.status == 0) {
    if (c.silent_close_ok && x.closed_by_server) return "";
    return "no response (" +
           std::string(x.closed_by_server ? "closed" : "deadline") + ")";
  }
  std::string got =
      "got " + std::to_string(r.status) + " " + r.body.substr(0, 400) + ": ";
  if (r.status >= 500) return got + "a 5xx";
  if (r.status != c.status) return got + "expected " + std::to_string(c.status);
  if (r.Header("content-type") != "application/problem+json")
    return got + "content type " + r.Header("content-type");
  json p = json::parse(r.body, nullptr, false);
  if (p.is_discarded() || !p.is_object()) return got + "body is not JSON";
  if (p.value("status", 0) != r.status) return got + "status member";
  if (!p.contains("title") || !p.contains("detail"))
    return got + "title/detail";
  if (!c.member.empty() && !p.contains(c.member))
    return got + "no member '" + c.member + "'";
  if (c.names.empty()) return "";
  if (c.names.rfind("detail:", 0) == 0) {
    std::string want = c.names.substr(7);
    if (p.value("detail", "").find(want) == std::string::npos)
      return got + "detail does not name '" + want + "'";
    return "";
  }
  if (p.contains("errors") && p["errors"].is_array()) {
    for (const auto& e : p["errors"]) {
      std::string ptr = e.value("pointer", "");
      if (ptr == c.names || ptr.rfind(c.names + "/", 0) == 0) return "";
    }
  }
  return got + "no errors[].pointer " + c.names;
}

// ------------------------------------------------------------------ fixtures

// Seed 000's PMMA box with a disc on the x+ wall.
const char* kBox = R"({
  "name": "hostile-suite box", "material": "pmma",
  "shape": {"type": "semi_enclosed_box", "length_mm": 520, "width_mm": 500,
            "height_mm": 400, "thickness_mm": 12},
  "defects": [
    {"type": "disc", "surface": "x+", "center_mm": [200, 200], "diameter_mm": 3, "depth_mm": 6, "transmission": 0}
  ]})";

json PlanJob(const std::string& part_id) {
  return {
      {"mode", "plan"},
      {"part_id", part_id},
      {"scan",
       {{"surface", "x+"},
        {"region_mm", {{"u", {150, 350}}, {"v", {150, 250}}}},
        {"pattern", "zigzag"},
        {"scan_axis", "u"},
        {"step_pitch_mm", 10},
        {"sampling_pitch_mm", 2},
        {"speed_mm_per_s", 50}}},
      {"cell", {{"preset", "dual_staubli"}, {"master_tool", "extension_arm"}}},
      {"ultrasound",
       {{"probe",
         {{"frequency_mhz", 2.25},
          {"element_diameter_mm", 12.7},
          {"bandwidth", 0.6}}},
        {"water_path_mm", "optimal"},
        {"gain_db", 20},
        {"sample_rate_mhz", 50},
        {"record_length_us", 20}}}};
}

json ScanJob(const std::string& part_id) {
  json j = PlanJob(part_id);
  j["mode"] = "through_transmission";
  j["emulation"] = {{"clock", "fast"}, {"seed", 1}};
  return j;
}

json WeldPlan() {
  return {{"weld",
           {{"type", "branch_weld"},
            {"r1_mm", 300},
            {"r2_mm", 350},
            {"z0k_mm", -800},
            {"gamma_deg", 0}}},
          {"motion",
           {{"type", "meander"},
            {"sweep_spacing_mm", 30},
            {"sweep_length_mm", 60},
            {"sweep_offset_mm", 10},
            {"resolution_mm", 6},
            {"speed_mm_per_s", 50}}},
          {"reparametrization", "exact"}};
}

/// `base` with the value at `pointer` replaced (or removed when `value` is
/// discarded).
json With(json base, const std::string& pointer, const json& value) {
  json::json_pointer p(pointer);
  if (value.is_discarded()) {
    base[p.parent_pointer()].erase(p.back());
  } else {
    base[p] = value;
  }
  return base;
}
const json kRemove = json(json::value_t::discarded);

/// A binary STL: 80-byte header, the facet count it claims, then `facets`
/// real facets (one triangle each, 50 bytes).
std::string BinaryStl(uint32_t claimed, uint32_t facets, float coordinate = 1) {
  std::string s(80, ' ');
  s.replace(0, 6, "binary");
  s.append(reinterpret_cast<const char*>(&claimed), 4);
  for (uint32_t i = 0; i < facets; ++i) {
    float f[12] = {0, 0, 1, 0, 0, 0, coordinate, 0, 0, 0, 1, 0};
    f[3] = static_cast<float>(i);
    s.append(reinterpret_cast<const char*>(f), sizeof f);
    s.append(2, '\0');
  }
  return s;
}

std::string Format(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

/// A string literal with its embedded NUL bytes.
template <size_t N>
std::string Bytes(const char (&literal)[N]) {
  return std::string(literal, N - 1);
}

std::string Nested(char open, char close, size_t depth, bool closed = true) {
  std::string s(depth, open);
  if (closed) s += std::string(depth, close);
  return s;
}

/// Every case of the table. `part` and `job` are the ids stored before it.
std::vector<Case> BuildCases(const std::string& part, const std::string& job) {
  std::vector<Case> cases;
  auto add = [&](Case c) { cases.push_back(std::move(c)); };
  const std::string kJobs = "POST /api/v1/jobs";
  const std::string kParts = "POST /api/v1/parts";

  // --- POST /api/v1/jobs: broken JSON --------------------------------------
  std::string plan = PlanJob(part).dump();
  add({"job dry_run=yes", kJobs, "POST", "/api/v1/jobs?dry_run=yes", plan,
       "application/json", 422, "/query/dry_run"});
  add({"job dry_run of a truncated body", kJobs, "POST",
       "/api/v1/jobs?dry_run=1", plan.substr(0, plan.size() / 2),
       "application/json", 400});
  add({"job truncated", kJobs, "POST", "/api/v1/jobs",
       plan.substr(0, plan.size() / 2), "application/json", 400});
  add({"job truncated in a string", kJobs, "POST", "/api/v1/jobs",
       R"({"mode": "pla)", "application/json", 400});
  add({"job trailing garbage", kJobs, "POST", "/api/v1/jobs", plan + " xyz",
       "application/json", 400});
  add({"job two objects", kJobs, "POST", "/api/v1/jobs", plan + "{}",
       "application/json", 400});
  add({"job empty body", kJobs, "POST", "/api/v1/jobs", "", "application/json",
       400});
  add({"job only whitespace", kJobs, "POST", "/api/v1/jobs", "  \r\n\t ",
       "application/json", 400});
  add({"job single quotes", kJobs, "POST", "/api/v1/jobs", "{'mode': 'plan'}",
       "application/json", 400});
  add({"job trailing comma", kJobs, "POST", "/api/v1/jobs",
       R"({"mode": "plan",})", "application/json", 400});
  add({"job comment", kJobs, "POST", "/api/v1/jobs",
       R"({"mode": /* x */ "plan"})", "application/json", 400});
  add({"job NaN literal", kJobs, "POST", "/api/v1/jobs",
       R"({"mode": "plan", "scan": {"step_pitch_mm": NaN}})",
       "application/json", 400});
  add({"job Infinity literal", kJobs, "POST", "/api/v1/jobs",
       R"({"mode": "plan", "scan": {"step_pitch_mm": Infinity}})",
       "application/json", 400});
  add({"job -Infinity literal", kJobs, "POST", "/api/v1/jobs",
       R"({"mode": "plan", "scan": {"step_pitch_mm": -Infinity}})",
       "application/json", 400});
  add({"job hex number", kJobs, "POST", "/api/v1/jobs",
       R"({"mode": "plan", "scan": {"step_pitch_mm": 0x10}})",
       "application/json", 400});
  add({"job leading zeros", kJobs, "POST", "/api/v1/jobs",
       R"({"mode": "plan", "scan": {"step_pitch_mm": 007}})",
       "application/json", 400});
  {
    // A number literal beyond the double range: refused by name, never
    // stored as infinity.
    std::string overflow = plan;
    const std::string key = "\"step_pitch_mm\":10";
    overflow.replace(overflow.find(key) + key.size() - 2, 2, "1e400");
    add({"job 1e400 overflows a double", kJobs, "POST", "/api/v1/jobs",
         overflow, "application/json", 400, "detail:1e400"});
    std::string box_overflow = json::parse(kBox).dump();
    const std::string len = "\"length_mm\":520";
    box_overflow.replace(box_overflow.find(len) + len.size() - 3, 3, "-1e999");
    add({"part -1e999 overflows a double", kParts, "POST", "/api/v1/parts",
         box_overflow, "application/json", 400, "detail:-1e999"});
  }
  add({"job deep array nesting 1e5", kJobs, "POST", "/api/v1/jobs",
       Nested('[', ']', 100000), "application/json", 422, "detail:object"});
  add({"job deep object nesting 1e5 in scan", kJobs, "POST", "/api/v1/jobs",
       R"({"mode": "plan", "part_id": ")" + part + R"(", "scan": )" +
           [] {
             std::string s;
             for (int i = 0; i < 100000; ++i) s += R"({"a":)";
             s += "1" + std::string(100000, '}');
             return s;
           }() +
           "}",
       "application/json", 422, "/scan"});
  add({"job deep nesting unclosed", kJobs, "POST", "/api/v1/jobs",
       Nested('[', ']', 100000, false), "application/json", 400});
  add({"job duplicate mode key, last is bad", kJobs, "POST", "/api/v1/jobs",
       R"({"mode": "plan", "mode": "fly", "part_id": ")" + part + "\"}",
       "application/json", 422, "/mode"});
  add({"job duplicate pitch key, last is zero", kJobs, "POST", "/api/v1/jobs",
       plan.substr(0, plan.size() - 1) + R"(, "scan": {"step_pitch_mm": 0}})",
       "application/json", 422, "/scan"});
  add({"job invalid UTF-8 in a string", kJobs, "POST", "/api/v1/jobs",
       "{\"mode\": \"pl\xff\xfe"
       "an\"}",
       "application/json", 400});
  add({"job overlong UTF-8", kJobs, "POST", "/api/v1/jobs",
       "{\"mode\": \"\xc0\xaf\"}", "application/json", 400});
  add({"job lone surrogate escape", kJobs, "POST", "/api/v1/jobs",
       R"({"mode": "\ud800"})", "application/json", 400});
  add({"job NUL byte in the body", kJobs, "POST", "/api/v1/jobs",
       Bytes("{\"mode\": \"plan\"\0}"), "application/json", 400});
  for (const char* top : {"null", "42", "\"plan\"", "[]", "true"}) {
    add({std::string("job top level ") + top, kJobs, "POST", "/api/v1/jobs",
         top, "application/json", 422, "detail:object"});
  }

  // --- POST /api/v1/jobs: content types ------------------------------------
  for (const char* type :
       {"text/plain", "application/xml", "application/x-www-form-urlencoded",
        "multipart/form-data; boundary=x", "application/jsonx", "text/json5",
        "image/png"}) {
    add({std::string("job content type ") + type, kJobs, "POST", "/api/v1/jobs",
         plan, type, 415});
  }
  add({"job no content type", kJobs, "POST", "/api/v1/jobs", plan, "", 415});

  // --- POST /api/v1/jobs: fields -------------------------------------------
  struct Mutation {
    std::string pointer;
    json value;
    std::string names;  // defaults to pointer
    int status = 422;
    std::string member;
  };
  const json kObj = json::object();
  const json kArr = json::array();
  std::vector<Mutation> job_mutations = {
      {"/mode", "fly"},
      {"/mode", 3},
      {"/mode", nullptr},
      {"/mode", kRemove},
      {"/mode", "diagnostic"},  // only with --diagnostics
      {"/mode", "PLAN"},
      {"/part_id", kRemove},
      {"/part_id", 42},
      {"/part_id", kArr},
      {"/part_id", "' OR 1=1 --", "detail:' OR 1=1 --", 404},
      {"/part_id", "../../etc/passwd", "detail:../../etc/passwd", 404},
      {"/part_id", "x\"; DROP TABLE parts; --", "detail:DROP TABLE", 404},
      {"/extra_field", 1},
      {"/scan/bogus", true},
      {"/scan", kRemove, "/scan"},
      {"/scan", "x+"},
      {"/scan", kArr},
      {"/scan/surface", kRemove},
      {"/scan/surface", "z+"},
      {"/scan/surface", ""},
      {"/scan/surface", 7},
      {"/scan/surface", "../x+"},
      {"/scan/pattern", "spiral"},
      {"/scan/pattern", 1},
      {"/scan/scan_axis", "w"},
      {"/scan/scan_axis", kObj},
      {"/scan/region_mm", "all"},
      {"/scan/region_mm/w", kArr},
      {"/scan/region_mm/u", json::array({150})},
      {"/scan/region_mm/u", json::array({150, 250, 350})},
      {"/scan/region_mm/u", json::array({350, 150})},
      {"/scan/region_mm/u", json::array({150, 150})},
      {"/scan/region_mm/u", json::array({-10, 50})},
      {"/scan/region_mm/u", json::array({150, 1e6})},
      {"/scan/region_mm/u", json::array({150, "x"})},
      {"/scan/region_mm/u", "150..350"},
      {"/scan/region_mm/v", json::array({0, 1e9})},
      {"/scan/region_mm/v", json::array({-1e308, 1e308})},
      {"/scan/region_mm/v", kRemove},
      {"/scan/x_axis_constraint", "yes"},
      {"/scan/lead_in_mm", -1},
      {"/scan/lead_out_mm", 1e9},
      {"/cell", 5},
      {"/cell/preset", "triple_staubli"},
      {"/cell/master_tool", "hammer"},
      {"/cell/bogus", 1},
      {"/ultrasound", "loud"},
      {"/ultrasound/probe/frequency_mhz", 0},
      {"/ultrasound/probe/frequency_mhz", -2.25},
      {"/ultrasound/probe/frequency_mhz", "2.25"},
      {"/ultrasound/probe/element_diameter_mm", 0},
      {"/ultrasound/probe/bandwidth", -1},
      {"/ultrasound/water_path_mm", "deep"},
      {"/ultrasound/water_path_mm", -5},
      {"/ultrasound/gain_db", "loud"},
      {"/ultrasound/sample_rate_mhz", 0},
      {"/ultrasound/sample_rate_mhz", 1e9},
      {"/ultrasound/record_length_us", -20},
      {"/ultrasound/bogus", 1},
  };
  // Every numeric pitch/speed against the bad numbers.
  for (const char* field : {"/scan/step_pitch_mm", "/scan/sampling_pitch_mm",
                            "/scan/speed_mm_per_s"}) {
    for (const json& bad :
         {json(0), json(-1), json(-0.0), json(1e308), json(-1e308), json("1"),
          json(nullptr), json(true), kArr, kObj,
          json::parse("123456789012345678901234567890")}) {
      job_mutations.push_back({field, bad});
    }
  }
  job_mutations.push_back({"/scan/step_pitch_mm", kRemove});
  job_mutations.push_back({"/scan/sampling_pitch_mm", kRemove});
  for (const auto& m : job_mutations) {
    json body = With(PlanJob(part), m.pointer, m.value);
    add({"job " + m.pointer + " = " +
             (m.value.is_discarded() ? std::string("(removed)")
                                     : m.value.dump().substr(0, 40)),
         kJobs, "POST", "/api/v1/jobs", body.dump(), "application/json",
         m.status, m.names.empty() ? m.pointer : m.names, m.member});
  }
  // Pitches that would make billions of points: refused with the estimate
  // before any work (the region is 200 × 100 mm).
  for (double pitch : {1e-3, 1e-4, 1e-9, 1e-300}) {
    json body = With(With(PlanJob(part), "/scan/step_pitch_mm", pitch),
                     "/scan/sampling_pitch_mm", pitch);
    add({"job billions of points at pitch " + Format(pitch), kJobs, "POST",
         "/api/v1/jobs", body.dump(), "application/json", 422, "", "estimate"});
  }
  {
    json body = With(PlanJob(part), "/scan/sampling_pitch_mm", 1e-6);
    add({"job billions of samples along the line", kJobs, "POST",
         "/api/v1/jobs", body.dump(), "application/json", 422, "", "estimate"});
  }
  // Scan mode: the emulation block and the acquisition limits.
  std::vector<Mutation> scan_mutations = {
      {"/emulation/clock", "slow"},
      {"/emulation/seed", "x"},
      {"/emulation/missed_trigger_rate", 2},
      {"/emulation/missed_trigger_rate", -0.1},
      {"/emulation/position_noise_mm", -1},
      {"/emulation/sync_jitter_ms", "a lot"},
      {"/emulation/controller_stop_at_point", -3},
      {"/emulation/bogus", 1},
      {"/emulation", 1},
      {"/scan/sampling_pitch_mm", 1e-5},
      // Uploaded programs' points: "raster" or "program" (docs/programs.md).
      {"/motion",
       {{"type", "val3"},
        {"program_id", "0000000000000000"},
        {"points", "all"}},
       "/motion/points"},
      {"/motion",
       {{"type", "val3"}, {"program_id", "0000000000000000"}, {"points", 3}},
       "/motion/points"},
  };
  for (const auto& m : scan_mutations) {
    json body = With(ScanJob(part), m.pointer, m.value);
    add({"scan job " + m.pointer + " = " + m.value.dump(), kJobs, "POST",
         "/api/v1/jobs", body.dump(), "application/json", m.status,
         m.names.empty() ? m.pointer : m.names});
  }

  {
    // 15 kHz of triggers (1.5 m/s every 0.1 mm): above the board's 10 kHz.
    json body = With(With(ScanJob(part), "/scan/sampling_pitch_mm", 0.1),
                     "/scan/speed_mm_per_s", 1500);
    add({"scan job trigger rate above the board's", kJobs, "POST",
         "/api/v1/jobs", body.dump(), "application/json", 422,
         "/scan/speed_mm_per_s"});
  }

  // --- cells (docs/cells.md) ----------------------------------------------
  {
    const std::string kCells = "POST /api/v1/cells";
    const json cell = api::EncodeCellBody(api::DualStaubliBody());
    const std::string text = cell.dump();
    add({"cell truncated", kCells, "POST", "/api/v1/cells",
         text.substr(0, text.size() / 2), "application/json", 400});
    std::string nan = text;
    nan.replace(nan.find("\"clearance_mm\":25"), 17, "\"clearance_mm\":NaN");
    add({"cell NaN literal", kCells, "POST", "/api/v1/cells", nan,
         "application/json", 400});
    add({"cell empty object", kCells, "POST", "/api/v1/cells", "{}",
         "application/json", 422, "/robots"});
    json bad = cell;
    bad["fixtures"][2]["X_axis_part"]["matrix"] = {
        {0, 0, 1}, {1, 0, 0}, {0, -1, 0}};
    add({"cell improper rotation matrix", kCells, "POST", "/api/v1/cells",
         bad.dump(), "application/json", 422,
         "/fixtures/2/X_axis_part/matrix"});
    bad = cell;
    bad["fixtures"][2]["X_axis_part"]["matrix"] = {
        {1, 0, 0}, {0, 1, 0}, {0, 0, 1.1}};
    add({"cell non-orthonormal matrix", kCells, "POST", "/api/v1/cells",
         bad.dump(), "application/json", 422,
         "/fixtures/2/X_axis_part/matrix"});
    bad = cell;
    bad["tools"]["master"]["length_mm"] = 1e9;
    add({"cell absurd extension arm", kCells, "POST", "/api/v1/cells",
         bad.dump(), "application/json", 422, "/tools/master/length_mm"});
    bad = cell;
    bad["robots"]["slave"]["X_C_base"]["position_mm"] = {700, 250, 0};
    add({"cell bases overlapping", kCells, "POST", "/api/v1/cells", bad.dump(),
         "application/json", 422, "/robots/slave/X_C_base"});
    bad = cell;
    bad["robots"]["master"]["X_C_base"]["position_mm"] = {0, 0, 0};
    add({"cell robot under the turntable", kCells, "POST", "/api/v1/cells",
         bad.dump(), "application/json", 422, "/robots/master/X_C_base"});
    bad = cell;
    bad["robots"]["slave"]["model"] = "ur5";
    add({"cell unknown robot", kCells, "POST", "/api/v1/cells", bad.dump(),
         "application/json", 422, "/robots/slave/model"});
    bad = cell;
    bad["water_path_mm"] = {200, 10};
    add({"cell water path limits reversed", kCells, "POST", "/api/v1/cells",
         bad.dump(), "application/json", 422, "/water_path_mm"});
    add({"cell as text/plain", kCells, "POST", "/api/v1/cells", text,
         "text/plain", 415});
    add({"cells limit 0", "GET /api/v1/cells", "GET", "/api/v1/cells?limit=0",
         "", "application/json", 422, "/query/limit"});
    add({"cell unknown", "GET /api/v1/cells/{id}", "GET",
         "/api/v1/cells/0000000000000000", "", "application/json", 404});
    add({"cell version not a number", "GET /api/v1/cells/{id}", "GET",
         "/api/v1/cells/dual_staubli?version=abc", "", "application/json", 422,
         "/query/version"});
    add({"cell PUT on the built-in", "PUT /api/v1/cells/{id}", "PUT",
         "/api/v1/cells/dual_staubli", text, "application/json", 403});
    add({"cell PUT unknown", "PUT /api/v1/cells/{id}", "PUT",
         "/api/v1/cells/0000000000000000", text, "application/json", 404});
    add({"cell DELETE the built-in", "DELETE /api/v1/cells/{id}", "DELETE",
         "/api/v1/cells/dual_staubli", "", "application/json", 403});
    add({"cell calibrations of an unknown cell",
         "GET /api/v1/cells/{id}/calibrations", "GET",
         "/api/v1/cells/0000000000000000/calibrations", "", "application/json",
         404});
    add({"cell calibrate the built-in",
         "POST /api/v1/cells/{id}/calibrations/robots", "POST",
         "/api/v1/cells/dual_staubli/calibrations/robots",
         R"({"master_points_mm": [], "slave_points_mm": []})",
         "application/json", 403});
    add({"cell workpiece of the built-in",
         "POST /api/v1/cells/{id}/calibrations/workpiece", "POST",
         "/api/v1/cells/dual_staubli/calibrations/workpiece", "{}",
         "application/json", 403});
    add({"robots unknown query", "GET /api/v1/robots", "GET",
         "/api/v1/robots?model=rx160", "", "application/json", 422,
         "/query/model"});
    json job = PlanJob(part);
    job["cell"] = {{"id", "0000000000000000"}};
    add({"job in an unknown cell", kJobs, "POST", "/api/v1/jobs", job.dump(),
         "application/json", 422, "/cell/id"});
    job["cell"] = {{"id", "dual_staubli"}, {"master_tool", "probe"}};
    add({"job cell id with the preset's tool", kJobs, "POST", "/api/v1/jobs",
         job.dump(), "application/json", 422, "/cell/master_tool"});
    job["cell"] = {{"id", "dual_staubli"}, {"version", 2}};
    add({"job built-in cell version 2", kJobs, "POST", "/api/v1/jobs",
         job.dump(), "application/json", 422, "/cell/version"});
  }
  // --- POST /api/v1/parts: JSON --------------------------------------------
  const json box = json::parse(kBox);
  std::vector<Mutation> part_mutations = {
      {"/name", kRemove},
      {"/name", 5},
      {"/name", std::string(300, 'n')},
      {"/shape", kRemove},
      {"/shape", "box"},
      {"/shape/type", "sphere"},
      {"/shape/type", kRemove},
      {"/shape/length_mm", 0},
      {"/shape/length_mm", -520},
      {"/shape/length_mm", 1e308},
      {"/shape/length_mm", "520"},
      {"/shape/length_mm", nullptr},
      {"/shape/width_mm", kRemove},
      {"/shape/height_mm", json::parse("-0.0")},
      {"/shape/thickness_mm", 300},
      {"/shape/thickness_mm", 0},
      {"/shape/bogus", 1},
      {"/material", kRemove},
      {"/material", "unobtainium"},
      {"/material", 3},
      {"/material", {{"name", "x"}}},
      {"/material",
       {{"name", "x"},
        {"velocity_m_per_s", -2730},
        {"density_kg_per_m3", 1180},
        {"attenuation_db_per_mm", 0.1},
        {"attenuation_ref_mhz", 2.25}}},
      {"/extra", true},
      {"/defects", "none"},
      {"/defects/0", "disc"},
      {"/defects/0/type", "crack"},
      {"/defects/0/surface", "z+"},
      {"/defects/0/surface", kRemove},
      {"/defects/0/center_mm", json::array({2000, 200})},
      {"/defects/0/center_mm", json::array({200, -50})},
      {"/defects/0/center_mm", json::array({200})},
      {"/defects/0/center_mm", json::array({"a", "b"})},
      {"/defects/0/diameter_mm", -3},
      {"/defects/0/diameter_mm", 0},
      {"/defects/0/diameter_mm", 1e6},
      {"/defects/0/depth_mm", 50},
      {"/defects/0/depth_mm", 12.5},
      {"/defects/0/depth_mm", -1},
      {"/defects/0/transmission", 2},
      {"/defects/0/transmission", -0.5},
      {"/defects/0/bogus", 1},
      {"/defects/1",
       {{"type", "polygon"},
        {"surface", "x+"},
        {"vertices_mm", {{280, 180}, {290, 180}}},
        {"depth_mm", 0},
        {"transmission", 0}}},
      {"/defects/1",
       {{"type", "polygon"},
        {"surface", "x+"},
        {"vertices_mm", {{0, 0}, {10, 10}, {10, 0}, {0, 10}}},
        {"depth_mm", 0},
        {"transmission", 0}}},
      {"/defects/1",
       {{"type", "polygon"},
        {"surface", "x+"},
        {"vertices_mm", {{280, 180}, {290, 180}, {285, 1e7}}},
        {"depth_mm", 0},
        {"transmission", 0}}},
      {"/defects/1",
       {{"type", "flat_bottom_hole"},
        {"surface", "x+"},
        {"center_mm", {300, 200}},
        {"diameter_mm", 5},
        {"depth_mm", 40}}},
  };
  for (const auto& m : part_mutations) {
    json body = With(box, m.pointer, m.value);
    add({"part " + m.pointer + " = " +
             (m.value.is_discarded() ? std::string("(removed)")
                                     : m.value.dump().substr(0, 40)),
         kParts, "POST", "/api/v1/parts", body.dump(), "application/json",
         m.status, m.names.empty() ? m.pointer : m.names});
  }
  add({"part tube with 3 open ends", kParts, "POST", "/api/v1/parts",
       R"({"name": "t", "material": "steel", "shape": {"type": "tube",
          "outer_diameter_mm": 100, "thickness_mm": 5, "length_mm": 300,
          "open_ends": 3}})",
       "application/json", 422, "/shape/open_ends"});
  add({"part tube wall thicker than the radius", kParts, "POST",
       "/api/v1/parts",
       R"({"name": "t", "material": "steel", "shape": {"type": "tube",
          "outer_diameter_mm": 100, "thickness_mm": 60, "length_mm": 300,
          "open_ends": 2}})",
       "application/json", 422, "/shape/thickness_mm"});
  add({"part plate thickness 0", kParts, "POST", "/api/v1/parts",
       R"({"name": "p", "material": "gfrp", "shape": {"type": "plate",
          "length_mm": 300, "width_mm": 200, "thickness_mm": 0}})",
       "application/json", 422, "/shape/thickness_mm"});
  add({"part branch weld negative radius", kParts, "POST", "/api/v1/parts",
       R"({"name": "b", "material": "steel", "shape": {"type": "branch_weld",
          "r1_mm": -300, "r2_mm": 350, "z0k_mm": -800, "gamma_deg": 0}})",
       "application/json", 422, "/shape"});
  add({"part 1001 defects", kParts, "POST", "/api/v1/parts",
       With(box, "/defects", json(std::vector<json>(1001, box["defects"][0])))
           .dump(),
       "application/json", 422, "/defects"});
  add({"part invalid UTF-8 in the name", kParts, "POST", "/api/v1/parts",
       "{\"name\": \"\xff\", \"material\": \"pmma\", \"shape\": {}}",
       "application/json", 400});
  add({"part truncated", kParts, "POST", "/api/v1/parts",
       std::string(kBox).substr(0, 60), "application/json", 400});
  add({"part query parameters with a JSON body", kParts, "POST",
       "/api/v1/parts?name=x", kBox, "application/json", 422, "/query/name"});
  add({"part content type text/html", kParts, "POST", "/api/v1/parts", kBox,
       "text/html", 415});

  // --- POST /api/v1/parts: STL uploads -------------------------------------
  const std::string stl_q = "/api/v1/parts?name=m&thickness_mm=5&material=pmma";
  add({"stl binary count says 1000, 2 facets follow", kParts, "POST", stl_q,
       BinaryStl(1000, 2), "model/stl", 422, "/body"});
  add({"stl binary count says 2^32-1", kParts, "POST", stl_q,
       BinaryStl(0xffffffffu, 3), "model/stl", 422, "/body"});
  add({"stl binary count says 0", kParts, "POST", stl_q, BinaryStl(0, 0),
       "model/stl", 422, "/body"});
  add({"stl binary count 3, 2 facets and a half", kParts, "POST", stl_q,
       BinaryStl(3, 3).substr(0, 84 + 125), "model/stl", 422, "/body"});
  add({"stl binary NaN coordinate", kParts, "POST", stl_q,
       BinaryStl(2, 2, std::nanf("")), "model/stl", 422, "/body"});
  add({"stl binary infinite coordinate", kParts, "POST", stl_q,
       BinaryStl(2, 2, INFINITY), "model/stl", 422, "/body"});
  add({"stl binary shorter than its header", kParts, "POST", stl_q,
       std::string(40, 'x'), "model/stl", 422, "/body"});
  add({"stl ascii junk", kParts, "POST", stl_q,
       "solid x\n facet banana\n endsolid x\n", "model/stl", 422, "/body"});
  add({"stl ascii truncated facet", kParts, "POST", stl_q,
       "solid x\n facet normal 0 0 1\n outer loop\n vertex 0 0 0\n",
       "model/stl", 422, "/body"});
  add({"stl ascii vertex with letters", kParts, "POST", stl_q,
       "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 "
       "0\nvertex a b c\nendloop\nendfacet\nendsolid x\n",
       "model/stl", 422, "/body"});
  add({"stl ascii no facets", kParts, "POST", stl_q, "solid x\nendsolid x\n",
       "model/stl", 422, "/body"});
  add({"stl ascii zero-area facet", kParts, "POST", stl_q,
       "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0 0 "
       "0\nvertex 0 0 0\nendloop\nendfacet\nendsolid x\n",
       "model/stl", 422, "/body"});
  add({"stl random bytes", kParts, "POST", stl_q,
       Bytes("\x01\x02\xff\xfe garbage \x00\x00 more"),
       "application/octet-stream", 422, "/body"});
  add({"stl empty body", kParts, "POST", stl_q, "", "model/stl", 400});
  add({"stl without thickness", kParts, "POST",
       "/api/v1/parts?name=m&material=pmma", BinaryStl(1, 1), "model/stl", 422,
       "/query/thickness_mm"});
  add({"stl thickness abc", kParts, "POST",
       "/api/v1/parts?name=m&thickness_mm=abc&material=pmma", BinaryStl(1, 1),
       "model/stl", 422, "/query/thickness_mm"});
  add({"stl thickness -5", kParts, "POST",
       "/api/v1/parts?name=m&thickness_mm=-5&material=pmma", BinaryStl(1, 1),
       "model/stl", 422, "/query/thickness_mm"});
  add({"stl thickness nan", kParts, "POST",
       "/api/v1/parts?name=m&thickness_mm=nan&material=pmma", BinaryStl(1, 1),
       "model/stl", 422, "/query/thickness_mm"});
  add({"stl unknown material", kParts, "POST",
       "/api/v1/parts?name=m&thickness_mm=5&material=unobtainium",
       BinaryStl(1, 1), "model/stl", 422, "/query/material"});
  add({"stl unknown query parameter", kParts, "POST", stl_q + "&bogus=1",
       BinaryStl(1, 1), "model/stl", 422, "/query/bogus"});
  add({"stl non-UTF-8 name", kParts, "POST",
       "/api/v1/parts?name=%FF%FE&thickness_mm=5&material=pmma",
       BinaryStl(1, 1), "model/stl", 422, "/query/name"});

  // --- GET /api/v1/parts, /api/v1/parts/{id}, DELETE ------------------------
  for (const char* q : {"limit=0", "limit=-1", "limit=abc", "limit=1e9",
                        "limit=1.5", "limit=nan", "cursor=garbage",
                        "cursor=%27%20OR%201%3D1%20--", "bogus=1"}) {
    std::string name = q;
    std::string param = name.substr(0, name.find('='));
    add({"parts list " + name, "GET /api/v1/parts", "GET",
         "/api/v1/parts?" + name, "", "", 422, "/query/" + param});
  }
  add({"part traversal %2F", "GET /api/v1/parts/{id}", "GET",
       "/api/v1/parts/..%2F..%2Fetc%2Fpasswd", "", "", 404});
  add({"part traversal dots", "GET /api/v1/parts/{id}", "GET",
       "/api/v1/parts/../../etc/passwd", "", "", 404});
  add({"part sql id", "GET /api/v1/parts/{id}", "GET",
       "/api/v1/parts/%27%20OR%201%3D1%20--", "", "", 404, "detail:OR 1=1"});
  add({"part non-UTF-8 id escaped", "GET /api/v1/parts/{id}", "GET",
       "/api/v1/parts/%FF%FE%C0%AF", "", "", 404});
  add({"part NUL in id", "GET /api/v1/parts/{id}", "GET", "/api/v1/parts/a%00b",
       "", "", 404});
  add({"part very long id", "GET /api/v1/parts/{id}", "GET",
       "/api/v1/parts/" + std::string(4000, 'a'), "", "", 404});
  add({"part bad escape", "GET /api/v1/parts/{id}", "GET", "/api/v1/parts/%zz",
       "", "", 400});
  add({"delete unknown part", "DELETE /api/v1/parts/{id}", "DELETE",
       "/api/v1/parts/nope", "", "", 404});
  add({"delete sql part id", "DELETE /api/v1/parts/{id}", "DELETE",
       "/api/v1/parts/%27%20OR%201%3D1%20--", "", "", 404});
  add({"delete part traversal", "DELETE /api/v1/parts/{id}", "DELETE",
       "/api/v1/parts/..%2F" + part, "", "", 404});

  // --- jobs: list, status, delete, events, cancel, artifacts ---------------
  for (const char* q : {"state=done", "state=", "state=%FF", "limit=0",
                        "limit=1001", "limit=x", "cursor=zzz", "bogus=1"}) {
    std::string name = q;
    std::string param = name.substr(0, name.find('='));
    add({"jobs list " + name, "GET /api/v1/jobs", "GET", "/api/v1/jobs?" + name,
         "", "", 422, "/query/" + param});
  }
  add({"job traversal", "GET /api/v1/jobs/{id}", "GET", "/api/v1/jobs/../../x",
       "", "", 404});
  add({"job traversal %2F", "GET /api/v1/jobs/{id}", "GET",
       "/api/v1/jobs/..%2F..%2Fx", "", "", 404});
  add({"job sql id", "GET /api/v1/jobs/{id}", "GET",
       "/api/v1/jobs/%27%20OR%201%3D1%20--", "", "", 404, "detail:OR 1=1"});
  add({"job non-UTF-8 id", "GET /api/v1/jobs/{id}", "GET", "/api/v1/jobs/%FF",
       "", "", 404});
  add({"delete unknown job", "DELETE /api/v1/jobs/{id}", "DELETE",
       "/api/v1/jobs/%27%20OR%201%3D1%20--", "", "", 404});
  add({"events of unknown job", "GET /api/v1/jobs/{id}/events", "GET",
       "/api/v1/jobs/nope/events", "", "", 404});
  add({"events of sql id", "GET /api/v1/jobs/{id}/events", "GET",
       "/api/v1/jobs/%27%3B--/events", "", "", 404});
  add({"cancel a finished job", "POST /api/v1/jobs/{id}/cancel", "POST",
       "/api/v1/jobs/" + job + "/cancel", "", "application/json", 409,
       "detail:" + job});
  add({"cancel unknown job", "POST /api/v1/jobs/{id}/cancel", "POST",
       "/api/v1/jobs/nope/cancel", "", "application/json", 404});
  add({"cancel sql id", "POST /api/v1/jobs/{id}/cancel", "POST",
       "/api/v1/jobs/1%20OR%201%3D1/cancel", "", "application/json", 404});
  add({"artifact traversal", "GET /api/v1/jobs/{id}/artifacts/{name}", "GET",
       "/api/v1/jobs/" + job + "/artifacts/..%2F..%2Fetc%2Fpasswd", "", "",
       404});
  add({"artifact unknown", "GET /api/v1/jobs/{id}/artifacts/{name}", "GET",
       "/api/v1/jobs/" + job + "/artifacts/nope", "", "", 404});
  add({"artifact of unknown job", "GET /api/v1/jobs/{id}/artifacts/{name}",
       "GET", "/api/v1/jobs/nope/artifacts/trajectory", "", "", 404});

  // --- results -------------------------------------------------------------
  const std::string j = "/api/v1/jobs/" + job;
  for (const char* q : {"robot=third", "robot=", "format=xml", "offset=-1",
                        "offset=abc", "limit=abc", "limit=1e400", "bogus=1"}) {
    std::string name = q;
    std::string param = name.substr(0, name.find('='));
    add({"trajectory " + name, "GET /api/v1/jobs/{id}/trajectory", "GET",
         j + "/trajectory?" + name, "", "", 422, "/query/" + param});
  }
  add({"trajectory of unknown job", "GET /api/v1/jobs/{id}/trajectory", "GET",
       "/api/v1/jobs/nope/trajectory", "", "", 404});
  add({"report of unknown job", "GET /api/v1/jobs/{id}/report", "GET",
       "/api/v1/jobs/nope/report", "", "", 404});
  add({"report of sql id", "GET /api/v1/jobs/{id}/report", "GET",
       "/api/v1/jobs/%27%20OR%20%271%27%3D%271/report", "", "", 404});
  add({"joints.png of unknown job", "GET /api/v1/jobs/{id}/joints.png", "GET",
       "/api/v1/jobs/nope/joints.png", "", "", 404});
  add({"joints.png traversal", "GET /api/v1/jobs/{id}/joints.png", "GET",
       "/api/v1/jobs/..%2F" + job + "/joints.png", "", "", 404});
  const std::string kNde = "GET /api/v1/jobs/{id}/export.nde";
  add({"export.nde of unknown job", kNde, "GET", "/api/v1/jobs/nope/export.nde",
       "", "", 404});
  add({"export.nde traversal", kNde, "GET",
       "/api/v1/jobs/..%2F" + job + "/export.nde", "", "", 404});
  add({"export.nde of a plan job", kNde, "GET", j + "/export.nde", "", "", 422,
       "/id"});
  add({"export.nde bogus parameter", kNde, "GET", j + "/export.nde?bogus=1", "",
       "", 422, "/query/bogus"});
  add({"weld result of unknown job", "GET /api/v1/jobs/{id}/weld/{result}",
       "GET", "/api/v1/jobs/nope/weld/indications.json", "", "", 404});
  add({"unknown weld result", "GET /api/v1/jobs/{id}/weld/{result}", "GET",
       "/api/v1/jobs/" + job + "/weld/..%2Fcscan.png", "", "", 404});
  const std::string kVal3 = "GET /api/v1/jobs/{id}/programs/val3.zip";
  const std::string kJointsCsv = "GET /api/v1/jobs/{id}/programs/joints.csv";
  add({"val3.zip of unknown job", kVal3, "GET",
       "/api/v1/jobs/nope/programs/val3.zip", "", "", 404});
  add({"val3.zip traversal", kVal3, "GET",
       "/api/v1/jobs/..%2F" + job + "/programs/val3.zip", "", "", 404});
  add({"val3.zip bogus parameter", kVal3, "GET",
       j + "/programs/val3.zip?bogus=1", "", "", 422, "/query/bogus"});
  for (const char* q : {"robot=third", "robot=", "robot=%00", "cycle_ms=0",
                        "cycle_ms=-4", "cycle_ms=abc", "cycle_ms=1e400",
                        "cycle_ms=1001", "cycle_ms=", "bogus=1"}) {
    std::string name = q;
    std::string param = name.substr(0, name.find('='));
    add({"joints.csv " + name, kJointsCsv, "GET",
         j + "/programs/joints.csv?" + name, "", "", 422, "/query/" + param});
  }
  add({"joints.csv of unknown job", kJointsCsv, "GET",
       "/api/v1/jobs/nope/programs/joints.csv", "", "", 404});
  // --- uploaded programs (api/program_import_routes.cc) -------------------
  const std::string kPrograms = "POST /api/v1/programs";
  add({"programs: not a zip", kPrograms, "POST", "/api/v1/programs",
       "PK\x03\x04 and then nothing", "application/zip", 422, "/body"});
  add({"programs: JSON", kPrograms, "POST", "/api/v1/programs", "{}",
       "application/json", 415});
  add({"programs: an entry with ..", kPrograms, "POST", "/api/v1/programs",
       api::testing::MakeZip({{"master/../../etc/passwd", "x"}}),
       "application/zip", 422, "/body", "file"});
  add({"programs: an absolute entry", kPrograms, "POST", "/api/v1/programs",
       api::testing::MakeZip({{"/etc/passwd", "x"}}), "application/zip", 422,
       "/body", "file"});
  add({"programs: no project", kPrograms, "POST", "/api/v1/programs",
       api::testing::MakeZip({{"master/a.pgx", "x"}}), "application/zip", 422,
       "/body", "file"});
  add({"programs: bad name", kPrograms, "POST",
       "/api/v1/programs?name=", api::testing::MakeZip({{"master/a", "x"}}),
       "application/zip", 422, "/query/name"});
  for (const char* q : {"limit=0", "limit=x", "cursor=zzz", "bogus=1"}) {
    std::string name = q;
    std::string param = name.substr(0, name.find('='));
    add({"programs list " + name, "GET /api/v1/programs", "GET",
         "/api/v1/programs?" + name, "", "", 422, "/query/" + param});
  }
  add({"program traversal", "GET /api/v1/programs/{id}", "GET",
       "/api/v1/programs/..%2F..%2Fx", "", "", 404});
  add({"program sql id", "GET /api/v1/programs/{id}", "GET",
       "/api/v1/programs/%27%20OR%201%3D1%20--", "", "", 404});
  add({"delete unknown program", "DELETE /api/v1/programs/{id}", "DELETE",
       "/api/v1/programs/%27%20OR%201%3D1%20--", "", "", 404});
  for (const char* index :
       {"abc", "-1", "1.5", "99999999999999999999999", "0x10", "%FF", "1%20"}) {
    add({std::string("ascan index ") + index,
         "GET /api/v1/jobs/{id}/ascans/{index}", "GET", j + "/ascans/" + index,
         "", "", 422, "/path/index"});
  }
  add({"ascan of a plan job", "GET /api/v1/jobs/{id}/ascans/{index}", "GET",
       j + "/ascans/0", "", "", 404, "detail:" + job});
  add({"ascan of unknown job", "GET /api/v1/jobs/{id}/ascans/{index}", "GET",
       "/api/v1/jobs/nope/ascans/0", "", "", 404});
  for (const char* q : {"u_mm=abc&v_mm=1", "u_mm=1&v_mm=abc", "u_mm=1",
                        "v_mm=1", "u_mm=nan&v_mm=1", "u_mm=inf&v_mm=1",
                        "u_mm=1e999&v_mm=1", "u_mm=%FF&v_mm=1", ""}) {
    std::string name = q;
    std::string param = name.rfind("u_mm=1&", 0) == 0 ? "v_mm"
                        : name == "u_mm=1"            ? "v_mm"
                                                      : "u_mm";
    add({"ascans nearest ?" + name, "GET /api/v1/jobs/{id}/ascans", "GET",
         j + "/ascans?" + name, "", "", 422, "/query/" + param});
  }
  add({"ascans nearest of a plan job", "GET /api/v1/jobs/{id}/ascans", "GET",
       j + "/ascans?u_mm=200&v_mm=200", "", "", 404});

  // C-scans and indications: a plan job has none; bad views are refused by
  // name first.
  for (const char* file : {"cscan.png", "cscan.json", "cscan.csv",
                           "cscan3d.ply", "cscan3d.glb", "indications"}) {
    const std::string route = std::string("GET /api/v1/jobs/{id}/") + file;
    add({std::string(file) + " of unknown job", route, "GET",
         std::string("/api/v1/jobs/nope/") + file, "", "", 404});
    add({std::string(file) + " of a plan job", route, "GET", j + "/" + file, "",
         "", 404, "detail:" + job});
    add({std::string(file) + " of a sql id", route, "GET",
         std::string("/api/v1/jobs/%27%20OR%201%3D1%20--/") + file, "", "",
         404});
    if (std::string(file) == "indications") continue;
    add({std::string(file) + " quantity=bogus", route, "GET",
         j + "/" + file + "?quantity=bogus", "", "", 422, "/query/quantity"});
  }
  // The live C-scan and the artifact list.
  const std::string live = "GET /api/v1/jobs/{id}/cscan/live.json";
  add({"live.json of unknown job", live, "GET",
       "/api/v1/jobs/nope/cscan/live.json", "", "", 404});
  add({"live.json of a plan job", live, "GET", j + "/cscan/live.json", "", "",
       404, "detail:" + job});
  add({"live.json quantity=bogus", live, "GET",
       j + "/cscan/live.json?quantity=bogus", "", "", 422, "/query/quantity"});
  add({"live.json palette (not taken)", live, "GET",
       j + "/cscan/live.json?palette=grey", "", "", 422, "/query/palette"});
  const std::string list = "GET /api/v1/jobs/{id}/artifacts";
  add({"artifacts of unknown job", list, "GET", "/api/v1/jobs/nope/artifacts",
       "", "", 404});
  add({"artifacts of a sql id", list, "GET",
       "/api/v1/jobs/%27%20OR%201%3D1%20--/artifacts", "", "", 404});
  add({"artifacts bogus query", list, "GET", j + "/artifacts?bogus=1", "", "",
       422, "/query/bogus"});

  // The viewer's files take no query.
  for (const char* path :
       {"/", "/app.css", "/app.js", "/favicon.svg", "/vendor/three.js"}) {
    add({std::string("viewer ") + path + "?bogus=1", std::string("GET ") + path,
         "GET", std::string(path) + "?bogus=1", "", "", 422, "/query/bogus"});
  }

  for (const char* q : {"palette=rainbowz", "db_range=0", "db_range=abc",
                        "db_range=1e9", "db_range=nan", "db_range=-20"}) {
    std::string name = q;
    std::string param = name.substr(0, name.find('='));
    add({std::string("cscan.png ") + q, "GET /api/v1/jobs/{id}/cscan.png",
         "GET", j + "/cscan.png?" + q, "", "", 422, "/query/" + param});
  }

  // --- stateless engine endpoints ------------------------------------------
  const std::string pp = "POST /api/v1/trajectories/postprocess";
  const std::string ppt = "/api/v1/trajectories/postprocess";
  add({"csv junk line", pp, "POST", ppt, "0,0,0,0,0,1\nbanana\n1,0,0,0,0,1\n",
       "text/csv", 422, "detail:line 2"});
  add({"csv five columns", pp, "POST", ppt, "0,0,0,0,0,1\n1,2,3,0,0\n",
       "text/csv", 422, "detail:line 2"});
  add({"csv seven columns", pp, "POST", ppt, "0,0,0,0,0,1,9\n", "text/csv", 422,
       "detail:line 1"});
  add({"csv zero normal", pp, "POST", ppt, "0,0,0,0,0,1\n0,0,0,0,0,0\n",
       "text/csv", 422, "detail:line 2"});
  add({"csv nan", pp, "POST", ppt, "0,0,0,0,0,1\nnan,0,0,0,0,1\n", "text/csv",
       422, "detail:line 2"});
  add({"csv 1e999", pp, "POST", ppt, "1e999,0,0,0,0,1\n", "text/csv", 422,
       "detail:line 1"});
  add({"csv huge coordinate", pp, "POST", ppt, "1e300,0,0,0,0,1\n", "text/csv",
       422, "detail:line 1"});
  add({"csv only a header", pp, "POST", ppt, "x,y,z,tx,ty,tz\n", "text/csv",
       422, "/body"});
  add({"csv empty", pp, "POST", ppt, "\n\n# nothing\n", "text/csv", 422,
       "/body"});
  add({"csv binary junk", pp, "POST", ppt,
       Bytes("0,0,0,0,0,1\n\xff\xfe\x00\x01,1,2,3,4,5\n"), "text/csv", 422,
       "detail:line 2"});
  add({"csv junk after good lines", pp, "POST", ppt,
       "0,0,0,0,0,1\n1,0,0,0,0,1\n2,0,0,0,0,1\n;;;;;\n", "text/csv", 422,
       "detail:line 4"});
  add({"postprocess points a string", pp, "POST", ppt, R"({"points": "x"})",
       "application/json", 422, "/points"});
  add({"postprocess point of 3", pp, "POST", ppt, R"({"points": [[1, 2, 3]]})",
       "application/json", 422, "/points/0"});
  add({"postprocess point with a string", pp, "POST", ppt,
       R"({"points": [[1, 2, 3, 0, 0, "z"]]})", "application/json", 422,
       "/points/0/5"});
  add({"postprocess zero normal", pp, "POST", ppt,
       R"({"points": [[1, 2, 3, 0, 0, 0]]})", "application/json", 422,
       "/points/0"});
  add({"postprocess huge coordinate", pp, "POST", ppt,
       R"({"points": [[1e308, 2, 3, 0, 0, 1]]})", "application/json", 422,
       "/points/0"});
  add({"postprocess no points", pp, "POST", ppt, R"({"points": []})",
       "application/json", 422, "/points"});
  add({"postprocess missing points", pp, "POST", ppt, R"({})",
       "application/json", 422, "/points"});
  add({"postprocess extra field", pp, "POST", ppt,
       R"({"points": [[1, 2, 3, 0, 0, 1]], "bogus": 1})", "application/json",
       422, "/bogus"});
  add({"postprocess constraint a string", pp, "POST", ppt,
       R"({"points": [[1, 2, 3, 0, 0, 1]], "x_axis_constraint": "yes"})",
       "application/json", 422, "/x_axis_constraint"});
  add({"postprocess deep nesting", pp, "POST", ppt,
       R"({"points": )" + Nested('[', ']', 100000) + "}", "application/json",
       422, "/points/0"});
  add({"postprocess xml", pp, "POST", ppt, "<points/>", "application/xml",
       415});

  const std::string cr = "POST /api/v1/calibrations/robots";
  const std::string crt = "/api/v1/calibrations/robots";
  add({"calibration two pairs", cr, "POST", crt,
       R"({"master_points_mm": [[0,0,0],[1,0,0]], "slave_points_mm": [[0,0,0],[1,0,0]]})",
       "application/json", 422, "/master_points_mm"});
  add({"calibration mismatched counts", cr, "POST", crt,
       R"({"master_points_mm": [[0,0,0],[1,0,0],[0,1,0]], "slave_points_mm": [[0,0,0],[1,0,0]]})",
       "application/json", 422, ""});
  add({"calibration collinear", cr, "POST", crt,
       R"({"master_points_mm": [[0,0,0],[1,0,0],[2,0,0]], "slave_points_mm": [[0,0,0],[1,0,0],[2,0,0]]})",
       "application/json", 422, ""});
  add({"calibration point of 2", cr, "POST", crt,
       R"({"master_points_mm": [[0,0],[1,0,0],[0,1,0]], "slave_points_mm": [[0,0,0],[1,0,0],[0,1,0]]})",
       "application/json", 422, "/master_points_mm/0"});
  add({"calibration missing slave", cr, "POST", crt,
       R"({"master_points_mm": [[0,0,0],[1,0,0],[0,1,0]]})", "application/json",
       422, "/slave_points_mm"});
  add({"calibration method unknown", cr, "POST", crt,
       R"({"master_points_mm": [[0,0,0],[1,0,0],[0,1,0]], "slave_points_mm": [[0,0,0],[1,0,0],[0,1,0]], "method": "guess"})",
       "application/json", 422, "/method"});
  add({"calibration NaN literal", cr, "POST", crt,
       R"({"master_points_mm": [[NaN,0,0]]})", "application/json", 400});
  const std::string cw = "POST /api/v1/calibrations/workpiece";
  const std::string cwt = "/api/v1/calibrations/workpiece";
  add({"workpiece missing origin", cw, "POST", cwt,
       R"({"x_point_mm": [1,0,0], "xy_point_mm": [0,1,0]})", "application/json",
       422, "/origin_mm"});
  add({"workpiece x point at the origin", cw, "POST", cwt,
       R"({"origin_mm": [0,0,0], "x_point_mm": [0,0,0], "xy_point_mm": [0,1,0]})",
       "application/json", 422, ""});
  add({"workpiece collinear", cw, "POST", cwt,
       R"({"origin_mm": [0,0,0], "x_point_mm": [1,0,0], "xy_point_mm": [2,0,0]})",
       "application/json", 422, ""});
  add({"workpiece X_SM junk", cw, "POST", cwt,
       R"({"origin_mm": [0,0,0], "x_point_mm": [1,0,0], "xy_point_mm": [0,1,0], "X_SM": 5})",
       "application/json", 422, "/X_SM"});
  add({"workpiece origin of strings", cw, "POST", cwt,
       R"({"origin_mm": ["0","0","0"], "x_point_mm": [1,0,0], "xy_point_mm": [0,1,0]})",
       "application/json", 422, "/origin_mm"});

  const std::string wp = "POST /api/v1/welds/plan";
  std::vector<Mutation> weld_mutations = {
      {"/weld", kRemove},
      {"/weld/type", "spiral_weld"},
      {"/weld/r1_mm", -300},
      {"/weld/r1_mm", 0},
      {"/weld/r2_mm", "350"},
      {"/weld/gamma_deg", 1e308},
      {"/motion/type", "zigzag"},
      {"/motion/resolution_mm", 0},
      {"/motion/resolution_mm", -6},
      {"/motion/sweep_spacing_mm", -30},
      {"/motion/speed_mm_per_s", 0},
      {"/reparametrization", "magic"},
      {"/bogus", 1},
  };
  for (const auto& m : weld_mutations) {
    json body = With(WeldPlan(), m.pointer, m.value);
    add({"weld " + m.pointer + " = " +
             (m.value.is_discarded() ? std::string("(removed)")
                                     : m.value.dump()),
         wp, "POST", "/api/v1/welds/plan", body.dump(), "application/json",
         m.status, m.names.empty() ? m.pointer : m.names});
  }
  {
    json body = With(WeldPlan(), "/motion/resolution_mm", 1e-9);
    add({"weld billions of points", wp, "POST", "/api/v1/welds/plan",
         body.dump(), "application/json", 422, ""});
  }

  // --- POST /api/v1/parts: weld parts with their wall (issue 31) ----------
  const json weld_part = json::parse(R"({
      "name": "circ", "material": "steel", "wall_mm": 12, "haz_mm": 3,
      "shape": {"type": "pipe_circumferential_weld", "radius_mm": 150,
                "z_mm": 0},
      "bead": {"cap_width_mm": 20},
      "defects": [
        {"id": "sdh", "type": "side_drilled_hole", "s_mm": 60, "y_mm": -3,
         "d_mm": 8},
        {"id": "lof", "type": "lack_of_fusion", "s_mm": 110, "d_mm": 9,
         "side": -1},
        {"id": "root", "type": "notch", "s_mm": 160, "y_mm": -1,
         "height_mm": 1.5}]})");
  std::vector<Mutation> weld_part_mutations = {
      {"/wall_mm", kRemove},
      {"/wall_mm", 0},
      {"/wall_mm", -12},
      {"/wall_mm", 1e308},
      {"/wall_mm", "12"},
      {"/wall_mm", 100},
      {"/haz_mm", -1},
      {"/haz_mm", kArr},
      {"/bead", 5},
      {"/bead/cap_width_mm", 1},
      {"/bead/bevel_angle_deg", 90},
      {"/bead/haz_width_mm", 3},
      {"/bead/bogus", 1},
      {"/material", "pmma"},
      {"/material", kObj, "/material/name"},
      {"/material",
       {{"name", "x"},
        {"longitudinal_m_per_s", 5920},
        {"shear_m_per_s", 5000},
        {"density_kg_per_m3", 7850},
        {"longitudinal_db_per_mm", 0},
        {"shear_db_per_mm", 0}},
       "/material/shear_m_per_s"},
      {"/defects", kObj},
      {"/defects", json(std::vector<json>(51, json::object())), "/defects"},
      {"/defects/0", 7},
      {"/defects/0/id", kRemove},
      {"/defects/1/id", "sdh"},
      {"/defects/0/type", "crack"},
      {"/defects/0/s_mm", kRemove},
      {"/defects/0/s_mm", -1},
      {"/defects/0/s_mm", 1e9},
      {"/defects/0/s_mm", "60"},
      {"/defects/0/d_mm", 11.8},
      {"/defects/0/d_mm", -0.1},
      {"/defects/0/d_mm", 1e308},
      {"/defects/0/diameter_mm", 0},
      {"/defects/0/bogus", 1},
      {"/defects/1/y_mm", 2},
      {"/defects/1/side", 0},
      {"/defects/1/d_mm", 11.5},
      {"/defects/2/height_mm", 6.5},
      {"/defects/2/position", "middle"},
      {"/defects/2/d_mm", 3},
  };
  for (const auto& m : weld_part_mutations) {
    json body = With(weld_part, m.pointer, m.value);
    add({"weld part " + m.pointer + " = " +
             (m.value.is_discarded() ? std::string("(removed)")
                                     : m.value.dump().substr(0, 40)),
         kParts, "POST", "/api/v1/parts", body.dump(), "application/json",
         m.status, m.names.empty() ? m.pointer : m.names});
  }
  add({"plate part with a wall_mm", kParts, "POST", "/api/v1/parts",
       With(box, "/wall_mm", 12).dump(), "application/json", 422, "/wall_mm"});

  // --- POST /api/v1/jobs: pulse_echo_weld with a stored weld part ----------
  const json weld_job = {{"mode", "pulse_echo_weld"},
                         {"part_id", part},
                         {"motion",
                          {{"type", "meander"},
                           {"sweep_spacing_mm", 4},
                           {"sweep_length_mm", 29},
                           {"sweep_offset_mm", 11},
                           {"resolution_mm", 1}}},
                         {"inspection", json::object()}};
  add({"weld job part_id of a box", kJobs, "POST", "/api/v1/jobs",
       weld_job.dump(), "application/json", 422, "/part_id"});
  add({"weld job unknown part_id", kJobs, "POST", "/api/v1/jobs",
       With(weld_job, "/part_id", "nosuchpart").dump(), "application/json",
       404});
  add({"weld job part_id SQL", kJobs, "POST", "/api/v1/jobs",
       With(weld_job, "/part_id", "' OR '1'='1").dump(), "application/json",
       404});
  add({"weld job part_id a number", kJobs, "POST", "/api/v1/jobs",
       With(weld_job, "/part_id", 7).dump(), "application/json", 422,
       "/part_id"});
  add({"weld job part_id empty", kJobs, "POST", "/api/v1/jobs",
       With(weld_job, "/part_id", "").dump(), "application/json", 422,
       "/part_id"});
  add({"weld job part_id and an inline weld", kJobs, "POST", "/api/v1/jobs",
       With(weld_job, "/weld", weld_part["shape"]).dump(), "application/json",
       422, "/weld"});
  add({"weld job part_id and inline defects", kJobs, "POST", "/api/v1/jobs",
       With(weld_job, "/inspection/defects", weld_part["defects"]).dump(),
       "application/json", 422, "/inspection/defects"});
  add({"weld job part_id and an inline wall", kJobs, "POST", "/api/v1/jobs",
       With(weld_job, "/inspection/wall_mm", 12).dump(), "application/json",
       422, "/inspection/wall_mm"});
  {
    json inline_job = With(weld_job, "/part_id", kRemove);
    inline_job["weld"] = weld_part["shape"];
    inline_job["inspection"] = {{"wall_mm", 12},
                                {"material", {{"name", "x"}}},
                                {"defects", weld_part["defects"]}};
    add({"weld job inline material object without velocities", kJobs, "POST",
         "/api/v1/jobs", inline_job.dump(), "application/json", 422,
         "/inspection/material/shear_m_per_s"});
    inline_job["inspection"]["material"] = "unobtainium";
    add({"weld job inline unknown material", kJobs, "POST", "/api/v1/jobs",
         inline_job.dump(), "application/json", 422, "/inspection/material"});
  }

  for (const char* q : {"frequency_mhz=abc&element_diameter_mm=12.7",
                        "frequency_mhz=0&element_diameter_mm=12.7",
                        "frequency_mhz=-1&element_diameter_mm=12.7",
                        "frequency_mhz=nan&element_diameter_mm=12.7",
                        "frequency_mhz=inf&element_diameter_mm=12.7",
                        "frequency_mhz=%FF&element_diameter_mm=12.7",
                        "element_diameter_mm=12.7"}) {
    add({std::string("beam ") + q, "GET /api/v1/probes/beam", "GET",
         std::string("/api/v1/probes/beam?") + q, "", "", 422,
         "/query/frequency_mhz"});
  }
  add({"beam diameter 1e308", "GET /api/v1/probes/beam", "GET",
       "/api/v1/probes/beam?frequency_mhz=2.25&element_diameter_mm=1e308", "",
       "", 422, "/query/element_diameter_mm"});
  add({"beam no diameter", "GET /api/v1/probes/beam", "GET",
       "/api/v1/probes/beam?frequency_mhz=2.25", "", "", 422,
       "/query/element_diameter_mm"});
  add({"beam medium mercury", "GET /api/v1/probes/beam", "GET",
       "/api/v1/probes/beam?frequency_mhz=2.25&element_diameter_mm=12.7&"
       "medium=mercury",
       "", "", 422, "/query/medium"});
  add({"beam unknown parameter", "GET /api/v1/probes/beam", "GET",
       "/api/v1/probes/beam?frequency_mhz=2.25&element_diameter_mm=12.7&"
       "bogus=1",
       "", "", 422, "/query/bogus"});
  add({"beam points 1e12", "GET /api/v1/probes/beam", "GET",
       "/api/v1/probes/beam?frequency_mhz=2.25&element_diameter_mm=12.7&"
       "points=1000000000000",
       "", "", 422, "/query/points"});
  add({"beam.png width abc", "GET /api/v1/probes/beam.png", "GET",
       "/api/v1/probes/beam.png?frequency_mhz=2.25&element_diameter_mm=12.7&"
       "width=abc",
       "", "", 422, "/query/width"});
  add({"beam.png width 1e9", "GET /api/v1/probes/beam.png", "GET",
       "/api/v1/probes/beam.png?frequency_mhz=2.25&element_diameter_mm=12.7&"
       "width=1000000000",
       "", "", 422, "/query/width"});
  add({"beam.png palette unknown", "GET /api/v1/probes/beam.png", "GET",
       "/api/v1/probes/beam.png?frequency_mhz=2.25&element_diameter_mm=12.7&"
       "palette=rainbowz",
       "", "", 422, "/query/palette"});
  add({"beam.png no frequency", "GET /api/v1/probes/beam.png", "GET",
       "/api/v1/probes/beam.png?element_diameter_mm=12.7", "", "", 422,
       "/query/frequency_mhz"});

  // --- methods -------------------------------------------------------------
  add({"PUT healthz", "GET /healthz", "PUT", "/healthz", "", "", 405});
  add({"POST metrics", "GET /metrics", "POST", "/metrics", "{}",
       "application/json", 405});
  add({"DELETE openapi", "GET /api/v1/openapi.json", "DELETE",
       "/api/v1/openapi.json", "", "", 405});
  add({"PATCH a job", "GET /api/v1/jobs/{id}", "PATCH", j, "{}",
       "application/json", 405});
  add({"PUT parts", "POST /api/v1/parts", "PUT", "/api/v1/parts", kBox,
       "application/json", 405});
  add({"BREW healthz", "GET /healthz", "BREW", "/healthz", "", "", 405});
  add({"GET postprocess", pp, "GET", ppt, "", "", 405});
  add({"GET cancel", "POST /api/v1/jobs/{id}/cancel", "GET", j + "/cancel", "",
       "", 405});
  add({"unknown route", "", "GET", "/api/v2/jobs", "", "", 404});
  add({"unknown route with traversal", "", "GET", "/api/v1/../../../etc/passwd",
       "", "", 404});
  add({"openapi with a traversal suffix", "GET /api/v1/openapi.json", "GET",
       "/api/v1/openapi.json/..%2F..%2Fetc%2Fpasswd", "", "", 404});
  add({"metrics sub-path", "GET /metrics", "GET", "/metrics/%00", "", "", 404});
  add({"healthz non-UTF-8 suffix", "GET /healthz", "GET", "/healthz/%FF", "",
       "", 404});

  // --- HTTP framing (raw) --------------------------------------------------
  auto raw = [&](std::string name, std::string route, std::string bytes,
                 int status, bool silent = false) {
    Case c;
    c.name = std::move(name);
    c.route = std::move(route);
    c.raw = std::move(bytes);
    c.status = status;
    c.silent_close_ok = silent;
    add(std::move(c));
  };
  raw("header of 40 kB", "GET /healthz",
      "GET /healthz HTTP/1.1\r\nHost: x\r\nX-Big: " + std::string(40000, 'a') +
          "\r\n\r\n",
      431);
  {
    std::string many = "GET /api/v1/parts HTTP/1.1\r\nHost: x\r\n";
    for (int i = 0; i < 2000; ++i)
      many += "X-H" + std::to_string(i) + ": v\r\n";
    raw("2000 headers", "GET /api/v1/parts", many + "\r\n", 431);
  }
  raw("request line of 40 kB", "GET /api/v1/parts/{id}",
      "GET /api/v1/parts/" + std::string(40000, 'p') +
          " HTTP/1.1\r\nHost: x\r\n\r\n",
      431);
  raw("body over the limit, by Content-Length", kJobs,
      "POST /api/v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: "
      "application/json\r\nContent-Length: 100000000\r\n\r\n{",
      413);
  raw("body over the limit, sent", kParts,
      "POST /api/v1/parts?name=m&thickness_mm=5&material=pmma HTTP/1.1\r\n"
      "Host: x\r\nContent-Type: model/stl\r\nContent-Length: 1100000\r\n\r\n" +
          std::string(1100000, 's'),
      413);
  {
    std::string chunked =
        "POST /api/v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: "
        "application/json\r\nTransfer-Encoding: chunked\r\n\r\n";
    for (int i = 0; i < 300; ++i)
      chunked += "1000\r\n" + std::string(4096, ' ') + "\r\n";
    raw("chunked body over the limit", kJobs, chunked + "0\r\n\r\n", 413);
  }
  raw("truncated body (Content-Length larger than sent)", kJobs,
      "POST /api/v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: "
      "application/json\r\nContent-Length: 500\r\n\r\n{\"mode\": \"plan\"",
      400, true);
  raw("truncated STL upload", kParts,
      "POST /api/v1/parts?name=m&thickness_mm=5&material=pmma HTTP/1.1\r\n"
      "Host: x\r\nContent-Type: model/stl\r\nContent-Length: 684\r\n\r\n" +
          BinaryStl(12, 2),
      400, true);
  raw("truncated chunked body", kJobs,
      "POST /api/v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: "
      "application/json\r\nTransfer-Encoding: chunked\r\n\r\n100\r\n{\"mo",
      400, true);
  raw("negative Content-Length", kJobs,
      "POST /api/v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: "
      "application/json\r\nContent-Length: -1\r\n\r\n{}",
      400);
  raw("Content-Length abc", kJobs,
      "POST /api/v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: "
      "application/json\r\nContent-Length: abc\r\n\r\n{}",
      400);
  raw("two different Content-Lengths", kJobs,
      "POST /api/v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: "
      "application/json\r\nContent-Length: 2\r\nContent-Length: 3\r\n\r\n{}x",
      400);
  raw("Content-Length 2^64", kJobs,
      "POST /api/v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: "
      "application/json\r\nContent-Length: 18446744073709551616\r\n\r\n{}",
      400);
  raw("bad chunk size", kJobs,
      "POST /api/v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: "
      "application/json\r\nTransfer-Encoding: chunked\r\n\r\nzz\r\n{}\r\n0\r\n"
      "\r\n",
      400);
  raw("HTTP/9.9", "GET /healthz", "GET /healthz HTTP/9.9\r\nHost: x\r\n\r\n",
      400);
  raw("no target", "GET /healthz", "GET  HTTP/1.1\r\nHost: x\r\n\r\n", 400);
  raw("header without a colon", "GET /healthz",
      "GET /healthz HTTP/1.1\r\nHost x\r\n\r\n", 400);
  raw("space in a header name", "GET /healthz",
      "GET /healthz HTTP/1.1\r\nHo st: x\r\n\r\n", 400);
  raw("NUL in a header value", "GET /healthz",
      Bytes("GET /healthz HTTP/1.1\r\nHost: x\0y\r\n\r\n"), 400);
  raw("raw non-UTF-8 bytes in the path", "GET /api/v1/parts/{id}",
      "GET /api/v1/parts/\xff\xfe\x80 HTTP/1.1\r\nHost: x\r\nConnection: "
      "close\r\n\r\n",
      404);
  raw("absolute-form target", "GET /healthz",
      "GET http://evil.example/healthz HTTP/1.1\r\nHost: x\r\nConnection: "
      "close\r\n\r\n",
      400);
  raw("asterisk target", "GET /healthz",
      "OPTIONS * HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n", 400);
  raw("TLS hello", "GET /healthz",
      Bytes("\x16\x03\x01\x02\x00\x01\x00\x01\xfc\x03\x03") + "\r\n\r\n", 400);
  raw("bare LF line endings garbage", "GET /healthz",
      "GET /healthz HTTP/1.1\nHost: x\n\n", 400);
  return cases;
}

/// The stored state the table must not change: the part and job resources,
/// the job's results and the lists (the uploaded programs' among them).
std::vector<std::pair<std::string, HttpResult>> Snapshot(
    HttpClient& client, const std::string& part, const std::string& job) {
  std::vector<std::pair<std::string, HttpResult>> out;
  for (std::string target :
       {"/api/v1/parts/" + part, "/api/v1/jobs/" + job,
        "/api/v1/jobs/" + job + "/trajectory",
        "/api/v1/jobs/" + job + "/trajectory?robot=slave&format=csv",
        "/api/v1/jobs/" + job + "/report", std::string("/api/v1/parts"),
        std::string("/api/v1/jobs"), std::string("/api/v1/cells"),
        std::string("/api/v1/cells/dual_staubli"),
        std::string("/api/v1/programs")}) {
    out.emplace_back(target, client.Get(target));
  }
  return out;
}

class HostileInput : public ::testing::Test {
 protected:
  void SetUp() override {
    server_ = std::make_unique<ServerProcess>(
        dir_.path() / "hostile.db",
        std::vector<std::string>{"--max-body-bytes", "1048576",
                                 "--header-timeout-ms", "1000",
                                 "--body-timeout-ms", "1000"});
    client_ = std::make_unique<HttpClient>(server_->port());
    auto part = client_->Request("POST", "/api/v1/parts", kBox);
    ASSERT_EQ(part.status, 201) << part.body;
    part_ = part.Json()["id"];
    auto job = client_->Post("/api/v1/jobs", PlanJob(part_));
    ASSERT_EQ(job.status, 202) << job.body;
    job_ = job.Json()["id"];
    auto done = WaitForJob(*client_, job_, IsTerminal);
    ASSERT_EQ(done["state"], "completed") << done.dump();
  }
  TempDir dir_;
  std::unique_ptr<ServerProcess> server_;
  std::unique_ptr<HttpClient> client_;
  std::string part_, job_;
};

TEST_F(HostileInput, EveryCaseIsItsFourHundredAndNothingChanges) {
  auto before = Snapshot(*client_, part_, job_);
  for (const auto& [target, r] : before) ASSERT_EQ(r.status, 200) << target;

  auto cases = BuildCases(part_, job_);
  EXPECT_GE(cases.size(), 200u);
  int failures = 0;
  for (const auto& c : cases) {
    RawExchange x =
        SendRaw(server_->port(), Serialize(c), std::chrono::seconds(10));
    std::string why = Judge(c, x);
    if (!why.empty()) ++failures;
    EXPECT_EQ(why, "") << "case '" << c.name << "' (" << c.route << ")";
  }
  std::cout << "[ hostile ] " << cases.size() << " cases, " << failures
            << " failed\n";

  EXPECT_EQ(HttpClient(server_->port()).Get("/healthz").status, 200);
  HttpClient after_client(server_->port());
  auto after = Snapshot(after_client, part_, job_);
  ASSERT_EQ(after.size(), before.size());
  for (size_t i = 0; i < before.size(); ++i) {
    EXPECT_EQ(after[i].second.status, before[i].second.status)
        << before[i].first;
    EXPECT_TRUE(after[i].second.body == before[i].second.body)
        << before[i].first
        << " changed: " << after[i].second.body.substr(0, 300);
  }
  // The server logged no unhandled exception (MapException's 500 path).
  EXPECT_EQ(server_->Log().find("unhandled"), std::string::npos)
      << server_->Log().substr(0, 2000);
}

TEST_F(HostileInput, TheTableCoversEveryRouteOfTheOpenApiDocument) {
  auto doc = client_->Get("/api/v1/openapi.json");
  ASSERT_EQ(doc.status, 200);
  std::set<std::string> covered;
  for (const auto& c : BuildCases(part_, job_)) covered.insert(c.route);
  int routes = 0;
  const json paths = doc.Json()["paths"];
  for (const auto& [path, item] : paths.items()) {
    for (const auto& [method, op] : item.items()) {
      std::string m = method;
      for (auto& ch : m) ch = static_cast<char>(std::toupper(ch));
      if (m != "GET" && m != "POST" && m != "DELETE" && m != "PUT" &&
          m != "PATCH")
        continue;
      ++routes;
      EXPECT_TRUE(covered.count(m + " " + path))
          << m << " " << path << " has no hostile case";
    }
  }
  EXPECT_GE(routes, 20);
}

// ------------------------------------------------------------ slow clients

/// Opens a connection and sends `bytes` one per `gap`; returns when the
/// server closes it (or `give_up` passes), with the time it took and what
/// came back.
struct Trickle {
  Clock::duration until_closed{};
  bool closed = false;
  std::string response;
  size_t bytes_sent = 0;
};

Trickle TrickleBytes(unsigned short port, const std::string& bytes,
                     std::chrono::milliseconds gap,
                     std::chrono::seconds give_up) {
  Trickle out;
  int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(port);
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(fd);
    return out;
  }
  auto start = Clock::now();
  size_t i = 0;
  while (Clock::now() - start < give_up) {
    char buf[4096];
    ssize_t n = ::recv(fd, buf, sizeof buf, MSG_DONTWAIT);
    if (n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK)) {
      out.closed = true;
      break;
    }
    if (n > 0) {
      out.response.append(buf, static_cast<size_t>(n));
      continue;
    }
    if (i < bytes.size()) {
      if (::send(fd, bytes.data() + i, 1, MSG_NOSIGNAL) != 1) {
        out.closed = true;
        break;
      }
      ++i;
    }
    std::this_thread::sleep_for(gap);
  }
  out.until_closed = Clock::now() - start;
  out.bytes_sent = i;
  ::close(fd);
  return out;
}

class HostileSlowClients : public ::testing::Test {
 protected:
  void SetUp() override {
    server_ = std::make_unique<ServerProcess>(
        dir_.path() / "slow.db",
        std::vector<std::string>{"--header-timeout-ms", "1000",
                                 "--body-timeout-ms", "1000"});
  }
  /// Runs `slow` clients trickling `bytes` while this thread polls /healthz;
  /// checks every slow client is closed within a few timeouts and every
  /// health check is answered promptly meanwhile.
  void RunWithSlowClients(const std::string& bytes, int slow) {
    std::vector<Trickle> results(static_cast<size_t>(slow));
    std::vector<std::thread> threads;
    std::atomic<int> finished{0};
    for (int i = 0; i < slow; ++i) {
      threads.emplace_back([&, i] {
        results[static_cast<size_t>(i)] =
            TrickleBytes(server_->port(), bytes, std::chrono::milliseconds(200),
                         std::chrono::seconds(15));
        ++finished;
      });
    }
    Clock::duration worst{};
    int served = 0;
    HttpClient client(server_->port());
    while (finished.load() < slow) {
      auto t0 = Clock::now();
      auto r = client.Get("/healthz");
      worst = std::max(worst, Clock::now() - t0);
      EXPECT_EQ(r.status, 200);
      ++served;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    for (auto& t : threads) t.join();
    EXPECT_GT(served, 5);
    // Generous against a loaded CI machine: the point is "not after the slow
    // clients", which take >= 1 s each.
    EXPECT_LT(worst, std::chrono::milliseconds(900))
        << "a health check waited behind the slow clients";
    for (const auto& r : results) {
      EXPECT_TRUE(r.closed) << "still open after " << r.bytes_sent << " bytes";
      EXPECT_LT(r.until_closed, std::chrono::seconds(5));
      EXPECT_EQ(r.response.find("HTTP/1.1 2"), std::string::npos) << r.response;
      EXPECT_LT(r.bytes_sent, bytes.size()) << "the whole request got through";
    }
  }
  TempDir dir_;
  std::unique_ptr<ServerProcess> server_;
};

TEST_F(HostileSlowClients, TrickledHeadersAreClosedWhileOthersAreServed) {
  RunWithSlowClients(
      "GET /api/v1/parts HTTP/1.1\r\nHost: 127.0.0.1\r\nUser-Agent: "
      "slowloris\r\nX-Padding: aaaaaaaaaaaaaaaaaaaaaaaa\r\n\r\n",
      8);
}

TEST_F(HostileSlowClients, TrickledBodiesAreClosedWhileOthersAreServed) {
  // The header arrives at once (as one write of the first bytes would), the
  // body one byte per 200 ms.
  std::string header =
      "POST /api/v1/jobs HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: "
      "application/json\r\nContent-Length: 60\r\n\r\n";
  std::string body =
      R"({"mode": "plan", "part_id": "x", "scan": {"surface": "x+"}})";
  body.resize(60, ' ');
  // Send the header in one go on each connection, then trickle the body.
  std::vector<Trickle> results(4);
  std::vector<std::thread> threads;
  std::atomic<int> finished{0};
  for (size_t i = 0; i < results.size(); ++i) {
    threads.emplace_back([&, i] {
      int fd = ::socket(AF_INET, SOCK_STREAM, 0);
      sockaddr_in addr{};
      addr.sin_family = AF_INET;
      addr.sin_port = htons(server_->port());
      addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
      Trickle& out = results[i];
      if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
          ::send(fd, header.data(), header.size(), MSG_NOSIGNAL) !=
              static_cast<ssize_t>(header.size())) {
        ADD_FAILURE() << "cannot send the header";
        ::close(fd);
        ++finished;
        return;
      }
      auto start = Clock::now();
      size_t k = 0;
      while (Clock::now() - start < std::chrono::seconds(15)) {
        char buf[4096];
        ssize_t n = ::recv(fd, buf, sizeof buf, MSG_DONTWAIT);
        if (n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK)) {
          out.closed = true;
          break;
        }
        if (n > 0) {
          out.response.append(buf, static_cast<size_t>(n));
          continue;
        }
        if (k < body.size() &&
            ::send(fd, body.data() + k, 1, MSG_NOSIGNAL) == 1) {
          ++k;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
      }
      out.until_closed = Clock::now() - start;
      out.bytes_sent = k;
      ::close(fd);
      ++finished;
    });
  }
  Clock::duration worst{};
  int served = 0;
  HttpClient client(server_->port());
  while (finished.load() < static_cast<int>(results.size())) {
    auto t0 = Clock::now();
    EXPECT_EQ(client.Get("/healthz").status, 200);
    worst = std::max(worst, Clock::now() - t0);
    ++served;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  for (auto& t : threads) t.join();
  EXPECT_GT(served, 5);
  EXPECT_LT(worst, std::chrono::milliseconds(900));
  for (const auto& r : results) {
    EXPECT_TRUE(r.closed);
    EXPECT_LT(r.until_closed, std::chrono::seconds(5));
    EXPECT_LT(r.bytes_sent, body.size());
    EXPECT_EQ(r.response.find("HTTP/1.1 2"), std::string::npos) << r.response;
  }
}

}  // namespace
}  // namespace utcell::testing
