#pragma once
// Zips of VAL3 applications for the program upload tests: written with
// libzip into memory, the applications by the writer
// (engine/programs/val3_writer.h) on a small plan of three lines.

#include <zip.h>

#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "engine/kinematics/opw.h"
#include "engine/kinematics/staubli.h"
#include "engine/programs/val3_writer.h"

namespace utcell::api::testing {

using ZipEntries = std::vector<std::pair<std::string, std::string>>;

/// A zip of `entries` (deflated), in memory.
inline std::string MakeZip(const ZipEntries& entries) {
  zip_error_t error;
  zip_error_init(&error);
  zip_source_t* out = zip_source_buffer_create(nullptr, 0, 0, &error);
  zip_source_keep(out);
  zip_t* z = zip_open_from_source(out, ZIP_TRUNCATE, &error);
  if (!z) throw std::runtime_error("zip_open_from_source");
  for (const auto& [name, data] : entries) {
    if (name.ends_with("/")) {
      zip_dir_add(z, name.substr(0, name.size() - 1).c_str(), 0);
      continue;
    }
    void* copy = std::malloc(data.size() + 1);
    std::memcpy(copy, data.data(), data.size());
    zip_source_t* s = zip_source_buffer_create(copy, data.size(), 1, &error);
    if (zip_file_add(z, name.c_str(), s, ZIP_FL_ENC_RAW) < 0) {
      zip_source_free(s);
      throw std::runtime_error("zip_file_add " + name);
    }
  }
  if (zip_close(z) != 0) throw std::runtime_error("zip_close");
  zip_source_open(out);
  zip_source_seek(out, 0, SEEK_END);
  const zip_int64_t size = zip_source_tell(out);
  zip_source_seek(out, 0, SEEK_SET);
  std::string bytes(static_cast<std::size_t>(size), '\0');
  zip_source_read(out, bytes.data(), static_cast<zip_uint64_t>(size));
  zip_source_close(out);
  zip_source_free(out);
  zip_error_fini(&error);
  return bytes;
}

inline const std::vector<int> kWriterLines = {-1, -1, 0, 0,  0, 0, -1,
                                              1,  1,  1, -1, 2, 2, -1};

/// The writer's application of `role` on a plan of 14 points, 3 lines (or
/// the runs of `lines`, −1 off a line): the RX160's TCP (tool tProbe) at the
/// joints (0.1 + step_rad i, 0.3, 1.2, −0.5, 0.6, 0.2) of point i.
inline ZipEntries WriterApplication(
    const std::string& role, const std::vector<int>& lines = kWriterLines,
    double step_rad = 0.02) {
  const kinematics::OpwModel model = kinematics::Rx160();
  programs::Val3Application a;
  a.role = role;
  a.model = "RX160";
  a.job_id = "test";
  a.part = "box";
  a.cell = "preset";
  a.tool = {80, 0, 650, 0, 90, 0};
  a.points = lines.size();
  for (std::size_t i = 0; i < a.points; ++i) {
    if (a.runs.empty() || a.runs.back().line != lines[i]) {
      a.runs.push_back({i, i, lines[i]});
    } else {
      a.runs.back().last = i;
    }
  }
  std::string dtx;
  programs::Val3DataWriter w(a, [&](std::string_view s) { dtx.append(s); });
  w.Begin();
  for (std::size_t i = 0; i < a.points; ++i) {
    kinematics::Joints q;
    q << 0.1 + step_rad * static_cast<double>(i), 0.3, 1.2, -0.5, 0.6, 0.2;
    w.Point(programs::Val3PoseOf(kinematics::ForwardKinematics(model, q) *
                                 programs::IsometryOf(a.tool)),
            programs::Val3ConfigOf(model, q));
  }
  w.End();
  return {{role + "/" + role + ".pjx", programs::Val3ProjectXml(a)},
          {role + "/start.pgx", programs::Val3StartXml(a)},
          {role + "/stop.pgx", programs::Val3StopXml(a)},
          {role + "/scan.pgx", programs::Val3ScanXml(a)},
          {role + "/" + role + ".dtx", dtx}};
}

/// Both applications, as the export lays them out.
inline ZipEntries WriterPair() {
  ZipEntries e = WriterApplication("master");
  for (auto& f : WriterApplication("slave")) e.push_back(std::move(f));
  return e;
}

/// `entries` with the file `name` replaced by `data` (or removed when
/// `data` is nullptr).
inline ZipEntries With(ZipEntries entries, const std::string& name,
                       const char* data) {
  for (auto it = entries.begin(); it != entries.end(); ++it) {
    if (it->first == name) {
      if (data) {
        it->second = data;
      } else {
        entries.erase(it);
      }
      return entries;
    }
  }
  if (data) entries.emplace_back(name, data);
  return entries;
}

}  // namespace utcell::api::testing
