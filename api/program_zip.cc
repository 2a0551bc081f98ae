#include "api/program_zip.h"

#include <zip.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <memory>
#include <numbers>
#include <set>
#include <utility>
#include <vector>

#include "api/problem.h"
#include "engine/programs/val3_path.h"
#include "engine/programs/val3_writer.h"

namespace utcell::api {
namespace {

struct ZipCloser {
  void operator()(zip_t* z) const { zip_discard(z); }
};
struct FileCloser {
  void operator()(zip_file_t* f) const { zip_fclose(f); }
};

ApiError BadEntry(const std::string& name, const std::string& why) {
  return ApiError::Unprocessable(
             "/body", "zip entry '" + name.substr(0, 200) + "' " + why)
      .WithMember("file", name.substr(0, 200));
}

ApiError TooLarge(const std::string& name, const std::string& why) {
  ApiError e = ApiError::PayloadTooLarge(
      name.empty() ? why : "zip entry '" + name.substr(0, 200) + "' " + why);
  if (!name.empty()) e.WithMember("file", name.substr(0, 200));
  return e;
}

// A path of the layout: "master/" or "slave/", then one plain file name.
void CheckPath(const std::string& name) {
  if (name.empty() || name.size() > 255)
    throw BadEntry(name, "has an empty or overlong path");
  if (name.front() == '/' || name.find(':') != std::string::npos)
    throw BadEntry(name, "has an absolute path");
  if (name.find('\\') != std::string::npos)
    throw BadEntry(name, "has a backslash in its path");
  for (unsigned char c : name) {
    if (c < 0x20 || c >= 0x7f)
      throw BadEntry(name, "has a control or non-ASCII character");
  }
  std::vector<std::string> parts;
  std::size_t b = 0;
  for (std::size_t i = 0; i <= name.size(); ++i) {
    if (i == name.size() || name[i] == '/') {
      parts.push_back(name.substr(b, i - b));
      b = i + 1;
    }
  }
  for (const std::string& p : parts) {
    if (p == ".." || p == ".")
      throw BadEntry(name, "has '..' or '.' in its path");
  }
  const bool dir = name.back() == '/';
  if (parts[0] != "master" && parts[0] != "slave")
    throw BadEntry(name, "is outside master/ and slave/");
  if (dir ? parts.size() != 2 : parts.size() != 2 || parts[1].empty())
    throw BadEntry(name, "is not a file directly in master/ or slave/");
}

}  // namespace

std::map<std::string, std::string> ExtractProgramZip(
    std::string_view body, const ProgramZipLimits& limits) {
  if (body.empty())
    throw ApiError::BadRequest("the body is empty; send the zip");
  zip_error_t error;
  zip_error_init(&error);
  zip_source_t* src =
      zip_source_buffer_create(body.data(), body.size(), 0, &error);
  if (!src) {
    zip_error_fini(&error);
    throw std::runtime_error("zip_source_buffer_create failed");
  }
  std::unique_ptr<zip_t, ZipCloser> z(
      zip_open_from_source(src, ZIP_RDONLY | ZIP_CHECKCONS, &error));
  if (!z) {
    zip_source_free(src);
    const std::string why = zip_error_strerror(&error);
    zip_error_fini(&error);
    throw ApiError::Unprocessable("/body", "the body is not a zip: " + why);
  }
  zip_error_fini(&error);
  const zip_int64_t n = zip_get_num_entries(z.get(), 0);
  if (n < 0 || static_cast<std::uint64_t>(n) > limits.max_entries) {
    throw TooLarge("",
                   "the zip has " + std::to_string(n) + " entries; at most " +
                       std::to_string(limits.max_entries) + " are accepted");
  }
  // The directory first: names, sizes, ratios, before any byte is inflated.
  std::uint64_t total = 0;
  std::set<std::string> names;
  std::vector<std::pair<zip_uint64_t, std::string>> files;
  for (zip_int64_t i = 0; i < n; ++i) {
    zip_stat_t st;
    zip_stat_init(&st);
    if (zip_stat_index(z.get(), static_cast<zip_uint64_t>(i), ZIP_FL_ENC_RAW,
                       &st) != 0 ||
        !(st.valid & ZIP_STAT_NAME) || !(st.valid & ZIP_STAT_SIZE) ||
        !(st.valid & ZIP_STAT_COMP_SIZE)) {
      throw ApiError::Unprocessable("/body", "the zip's directory is damaged");
    }
    const std::string name = st.name;
    CheckPath(name);
    if (!names.insert(name).second) throw BadEntry(name, "is in the zip twice");
    if (name.back() == '/') continue;
    if ((st.valid & ZIP_STAT_ENCRYPTION_METHOD) &&
        st.encryption_method != ZIP_EM_NONE) {
      throw BadEntry(name, "is encrypted");
    }
    if (st.size > limits.max_entry_bytes) {
      throw TooLarge(name, "has " + std::to_string(st.size) +
                               " bytes uncompressed; at most " +
                               std::to_string(limits.max_entry_bytes) +
                               " are accepted");
    }
    total += st.size;
    if (total > limits.max_total_bytes) {
      throw TooLarge(name, "takes the zip past " +
                               std::to_string(limits.max_total_bytes) +
                               " bytes uncompressed");
    }
    if (st.size > limits.max_ratio_from_bytes &&
        static_cast<double>(st.size) >
            limits.max_ratio * static_cast<double>(st.comp_size)) {
      throw TooLarge(name, "inflates " + std::to_string(st.comp_size) +
                               " bytes to " + std::to_string(st.size) +
                               " (a zip bomb?)");
    }
    files.emplace_back(static_cast<zip_uint64_t>(i), name);
  }
  std::map<std::string, std::string> out;
  for (const auto& [index, name] : files) {
    std::unique_ptr<zip_file_t, FileCloser> f(
        zip_fopen_index(z.get(), index, 0));
    if (!f) {
      throw BadEntry(name,
                     std::string("cannot be read: ") + zip_strerror(z.get()));
    }
    std::string data;
    char buf[1 << 16];
    for (;;) {
      const zip_int64_t got = zip_fread(f.get(), buf, sizeof buf);
      if (got < 0) {
        throw BadEntry(name, std::string("cannot be inflated: ") +
                                 zip_file_strerror(f.get()));
      }
      if (got == 0) break;
      data.append(buf, static_cast<std::size_t>(got));
      if (data.size() > limits.max_entry_bytes) {
        throw TooLarge(name, "inflates past " +
                                 std::to_string(limits.max_entry_bytes) +
                                 " bytes");
      }
    }
    out.emplace(name, std::move(data));
  }
  return out;
}

ProgramPair ReadProgramPair(const std::map<std::string, std::string>& files,
                            const programs::Val3Limits& limits) {
  auto read = [&](const std::string& folder) {
    const std::string prefix = folder + "/";
    std::vector<std::string> projects;
    for (const auto& [name, text] : files) {
      if (name.starts_with(prefix) && name.ends_with(".pjx"))
        projects.push_back(name.substr(prefix.size()));
    }
    if (projects.size() != 1) {
      throw ApiError::Unprocessable(
          "/body", projects.empty()
                       ? "the zip has no " + prefix + "<name>.pjx project"
                       : "the zip has more than one project in " + prefix)
          .WithMember("file", prefix);
    }
    const programs::Val3FileSource source =
        [&](const std::string& name) -> std::optional<std::string_view> {
      const auto it = files.find(prefix + name);
      if (it == files.end()) return std::nullopt;
      return std::string_view(it->second);
    };
    try {
      return programs::ReadVal3Application(source, projects[0], prefix, limits);
    } catch (const programs::Val3Error& e) {
      throw ApiError::Unprocessable("/body", e.what())
          .WithMember("file", e.file())
          .WithMember("line", e.line())
          .WithMember("construct", e.construct());
    }
  };
  ProgramPair pair{read("master"), read("slave")};
  return pair;
}

double LinearMotionSeconds(const programs::Val3ReadApplication& app,
                           double accel_mm_per_s2) {
  using Kind = programs::Val3Step::Kind;
  double seconds = 0.0;
  const programs::Val3PointRx* prev = nullptr;
  double ramp = 0.0;  // v/a of the run under way
  bool moving = false;
  const auto end_run = [&] {
    if (moving) seconds += ramp;
    moving = false;
    ramp = 0.0;
  };
  for (const programs::Val3Step& s : app.steps) {
    if (s.kind == Kind::kWaitEndMove || s.kind == Kind::kWaitDio) {
      end_run();
      continue;
    }
    if (s.kind != Kind::kMoveL && s.kind != Kind::kMoveJ) continue;
    const programs::Val3PointRx* p = nullptr;
    if (!s.joint_target) {
      const auto a = app.data.points.find(std::string(s.array));
      if (a != app.data.points.end() && s.index < a->second.points.size())
        p = &a->second.points[s.index];
    }
    if (s.kind == Kind::kMoveJ) {
      // Not counted (no cell here: its joint speeds are the arm's); it ends
      // a run, as the controller stops next to a movej.
      end_run();
      prev = p;
      continue;
    }
    const auto m = app.data.mdescs.find(std::string(s.mdesc));
    if (!p || !prev || m == app.data.mdescs.end() ||
        s.mdesc_index >= m->second.size()) {
      prev = p;
      continue;
    }
    const programs::Val3Mdesc& md = m->second[s.mdesc_index];
    const Eigen::Isometry3d a = programs::IsometryOf(prev->pose);
    const Eigen::Isometry3d b = programs::IsometryOf(p->pose);
    const double chord = (b.translation() - a.translation()).norm();
    const double turn_deg =
        Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() * 180.0 /
        std::numbers::pi;
    if (md.tvel_mm_per_s > 0 && md.rvel_deg_per_s > 0) {
      const double length =
          std::max(chord, turn_deg * md.tvel_mm_per_s / md.rvel_deg_per_s);
      seconds += length / md.tvel_mm_per_s;
      const double accel = accel_mm_per_s2 *
                           std::max(std::min(md.accel_pct, md.decel_pct), 1.0) /
                           100.0;
      ramp = std::max(ramp, md.tvel_mm_per_s / accel);
      moving = true;
    }
    if (md.blend == "off") end_run();
    prev = p;
  }
  end_run();
  return seconds;
}

nlohmann::json ApplicationSummary(
    const programs::Val3ReadApplication& app,
    const std::map<std::string, std::string>& files,
    const std::string& folder) {
  using Kind = programs::Val3Step::Kind;
  nlohmann::json names = nlohmann::json::array();
  std::size_t extracted = 0;  // what a scan job's planning extracts again
  for (const auto& [name, text] : files) {
    if (!name.starts_with(folder + "/")) continue;
    names.push_back(name);
    extracted += text.size();
  }
  std::size_t movel = 0, movej = 0, lines = 0, waits = 0;
  std::set<std::pair<std::string_view, std::uint32_t>> targets;
  for (const programs::Val3Step& s : app.steps) {
    if (s.kind == Kind::kMoveL) ++movel;
    if (s.kind == Kind::kMoveJ) ++movej;
    if (s.kind == Kind::kMoveL || s.kind == Kind::kMoveJ)
      targets.emplace(s.array, s.index);
    if (s.kind == Kind::kWaitDio) {
      ++waits;
      if (s.value) ++lines;
    }
  }
  const programs::Val3Path path = programs::PathOf(app);
  std::size_t points = 0;
  for (const auto& [name, array] : app.data.points)
    points += array.points.size();
  nlohmann::json tools = nlohmann::json::object();
  for (const auto& [name, v] : app.data.tools) {
    const programs::Val3Pose& p = v[0].pose;
    tools[name] = {{"x_mm", p.x_mm},     {"y_mm", p.y_mm},
                   {"z_mm", p.z_mm},     {"rx_deg", p.rx_deg},
                   {"ry_deg", p.ry_deg}, {"rz_deg", p.rz_deg}};
  }
  return {{"application", app.name},
          {"files", names},
          {"points", points},
          {"targets", targets.size()},
          {"moves", {{"movel", movel}, {"movej", movej}}},
          {"lines", lines},
          {"input_waits", waits},
          {"gated_lines", path.lines},
          {"movel_seconds", LinearMotionSeconds(app)},
          {"steps", app.steps.size()},
          {"extracted_bytes", extracted},
          {"tools", tools}};
}

}  // namespace utcell::api

namespace utcell::api {

nlohmann::json PairAgreement(const ProgramPair& pair) {
  const auto d =
      programs::ComparePaths(pair.master, programs::PathOf(pair.master),
                             pair.slave, programs::PathOf(pair.slave));
  if (!d) return {{"ok", true}};
  return {{"ok", false}, {"point", d->point}, {"reason", d->reason}};
}

}  // namespace utcell::api
