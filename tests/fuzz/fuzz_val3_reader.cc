// libFuzzer target: the VAL3 subset reader (engine/programs/val3_reader.h).
// The first byte picks what the rest is: 0 a data file (.dtx) read alone,
// 1 the `start` program of a small project whose data holds a point array,
// a tool, an mdesc, dios and nums, 2 that project's .pjx, 3 its data file.
// Oracle: the reader throws only programs::Val3Error, with a file and a
// non-negative line; every step it records names an element inside its
// array; its path (val3_path.h) agrees with itself. Anything else escaping
// is a finding.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <map>
#include <optional>
#include <string>
#include <string_view>

#include "engine/programs/val3_path.h"
#include "engine/programs/val3_reader.h"

namespace {

using utcell::programs::Val3Error;
using utcell::programs::Val3ReadApplication;
using utcell::programs::Val3Step;

const char* const kProject =
    "<Project xmlns=\"http://www.staubli.com/robotics/VAL3/Project/3\">"
    "<Parameters version=\"s7.3.1\"/><Programs><Program file=\"start.pgx\"/>"
    "<Program file=\"sub.pgx\"/></Programs>"
    "<Database><Data file=\"a.dtx\"/></Database><Libraries/></Project>\n";

const char* const kData =
    "<Database xmlns=\"http://www.staubli.com/robotics/VAL3/Data/2\">\n"
    "<Datas>\n"
    "<Data name=\"p\" type=\"pointRx\" size=\"2\">\n"
    "<Value key=\"0\" x=\"1\" y=\"2\" z=\"3\" rx=\"0\" ry=\"90\" rz=\"0\" "
    "shoulder=\"lefty\" elbow=\"epositive\" wrist=\"wpositive\"/>\n"
    "<Value key=\"1\" x=\"4\" y=\"2\" z=\"3\" rx=\"0\" ry=\"90\" rz=\"0\" "
    "shoulder=\"righty\" elbow=\"enegative\" wrist=\"wnegative\"/>\n"
    "</Data>\n"
    "<Data name=\"j\" type=\"jointRx\" size=\"1\"><Value key=\"0\" j1=\"0\" "
    "j2=\"0\" j3=\"90\" j4=\"0\" j5=\"45\" j6=\"0\"/></Data>\n"
    "<Data name=\"t\" type=\"tool\" size=\"1\"><Value key=\"0\" x=\"0\" "
    "y=\"0\" z=\"100\" rx=\"0\" ry=\"0\" rz=\"0\"/></Data>\n"
    "<Data name=\"m\" type=\"mdesc\" size=\"1\"><Value key=\"0\" accel=\"100\" "
    "vel=\"100\" decel=\"100\" tvel=\"50\" rvel=\"90\" blend=\"Cartesian\" "
    "leave=\"1\" reach=\"1\"/></Data>\n"
    "<Data name=\"dOut\" type=\"dio\" size=\"1\"><Value key=\"0\" "
    "link=\"B\\%Q0\"/></Data>\n"
    "<Data name=\"dIn\" type=\"dio\" size=\"1\"><Value key=\"0\" "
    "link=\"B\\%I0\"/></Data>\n"
    "<Data name=\"n\" type=\"num\" size=\"3\"><Value key=\"0\" value=\"0\"/>"
    "<Value key=\"1\" value=\"1\"/><Value key=\"2\" value=\"-1\"/></Data>\n"
    "<Data name=\"b\" type=\"bool\" size=\"1\"><Value key=\"0\" "
    "value=\"true\"/></Data>\n"
    "</Datas>\n</Database>\n";

const char* const kStart =
    "<Programs xmlns=\"http://www.staubli.com/robotics/VAL3/Program/2\">"
    "<Program name=\"start\"><Locals><Local name=\"i\" type=\"num\" "
    "size=\"1\"/></Locals><Code><![CDATA[begin\n"
    "  movej(j, t, m)\n  for i = 0 to size(p) - 1\n    movel(p[i], t, m)\n"
    "  endFor\n  waitEndMove()\n  dOut = true\n  wait(dIn == true)\n"
    "  call sub()\nend\n]]></Code></Program></Programs>\n";

const char* const kSub =
    "<Programs xmlns=\"http://www.staubli.com/robotics/VAL3/Program/2\">"
    "<Program name=\"sub\"><Code><![CDATA[begin\n  dOut = false\nend\n]]>"
    "</Code></Program></Programs>\n";

[[noreturn]] void Finding(const char* what) {
  std::fprintf(stderr, "FUZZ ORACLE: %s\n", what);
  std::abort();
}

void CheckSteps(const Val3ReadApplication& app) {
  for (const Val3Step& s : app.steps) {
    if (s.file >= app.files.size()) Finding("a step's file out of range");
    if (s.kind == Val3Step::Kind::kMoveL || s.kind == Val3Step::Kind::kMoveJ) {
      const std::size_t size =
          s.joint_target
              ? app.data.joints.at(std::string(s.array)).size()
              : app.data.points.at(std::string(s.array)).points.size();
      if (s.index >= size) Finding("a move's target outside its array");
      if (s.tool_index >= app.data.tools.at(std::string(s.tool)).size())
        Finding("a move's tool outside its array");
      if (s.mdesc_index >= app.data.mdescs.at(std::string(s.mdesc)).size())
        Finding("a move's mdesc outside its array");
    }
    if (s.kind == Val3Step::Kind::kSetDio ||
        s.kind == Val3Step::Kind::kWaitDio) {
      if (s.dio_index >= app.data.dios.at(std::string(s.dio)).size())
        Finding("a dio step outside its array");
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const int mode = data[0] % 4;
  const std::string_view text(reinterpret_cast<const char*>(data) + 1,
                              size - 1);
  // Small limits: the fuzzer looks for crashes, not for big loops.
  const utcell::programs::Val3Limits limits{.max_array_size = 10'000,
                                            .max_values = 20'000,
                                            .max_steps = 100'000,
                                            .max_motions = 10'000};
  try {
    if (mode == 0) {
      utcell::programs::ReadVal3Data(text, "fuzz.dtx", limits);
      return 0;
    }
    std::map<std::string, std::string_view> files = {{"p.pjx", kProject},
                                                     {"a.dtx", kData},
                                                     {"start.pgx", kStart},
                                                     {"sub.pgx", kSub}};
    if (mode == 1) files["start.pgx"] = text;
    if (mode == 2) files["p.pjx"] = text;
    if (mode == 3) files["a.dtx"] = text;
    const Val3ReadApplication app = utcell::programs::ReadVal3Application(
        [&](const std::string& name) -> std::optional<std::string_view> {
          const auto it = files.find(name);
          if (it == files.end()) return std::nullopt;
          return it->second;
        },
        "p.pjx", "fuzz/", limits);
    CheckSteps(app);
    // A run agrees with itself; its path holds every move once.
    const utcell::programs::Val3Path path = utcell::programs::PathOf(app);
    if (utcell::programs::ComparePaths(app, path, app, path))
      Finding("a run disagrees with itself");
    if (!path.on_line.empty() && path.on_line.size() != path.moves.size())
      Finding("on_line and moves of different sizes");
  } catch (const Val3Error& e) {
    if (e.line() < 0 || e.file().empty()) Finding("a Val3Error without place");
  }
  return 0;
}
