#include "api/nde_export.h"

#include <hdf5.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <future>
#include <limits>
#include <map>
#include <mutex>
#include <numbers>
#include <string_view>
#include <thread>
#include <utility>

#include "hw/acquisition.h"

namespace utcell::api {
namespace {

// The A-scans' chunks are deflated here from memory as int16 little-endian.
static_assert(std::endian::native == std::endian::little);

constexpr std::uint32_t kNoAscan =
    hw::kRecordMissedTrigger | hw::kRecordPrfLimited;
constexpr const char* kDatasets = "/Public/Groups/0/Datasets/";
/// An A-scan chunk of at most this many bytes: a scan line, or a part of a
/// long one.
constexpr std::uint64_t kMaxChunkBytes = std::uint64_t{8} << 20;

// --- HDF5 handles and errors ------------------------------------------------

/// The first "errno = N" of the HDF5 error stack (the sec2 driver's message
/// for a failed write), or 0.
herr_t FindErrno(unsigned, const H5E_error2_t* e, void* out) {
  if (e->desc) {
    const char* at = std::strstr(e->desc, "errno = ");
    if (at) {
      *static_cast<int*>(out) = std::atoi(at + 8);
      return 1;
    }
  }
  return 0;
}

[[noreturn]] void Fail(const std::string& what, int saved_errno) {
  int number = 0;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, FindErrno, &number);
  if (number == 0) number = saved_errno;
  H5Eclear2(H5E_DEFAULT);
  throw NdeWriteError(
      "HDF5: " + what +
          (number ? std::string(": ") + std::strerror(number) : std::string()),
      number);
}

template <typename T>
T Check(T result, const std::string& what) {
  const int saved = errno;
  if (result < 0) Fail(what, saved);
  return result;
}

/// An HDF5 identifier closed by its function.
class Handle {
 public:
  Handle() = default;
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Handle() {
    if (id_ >= 0 && close_) close_(id_);
  }
  Handle(Handle&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  Handle& operator=(Handle&& o) noexcept {
    std::swap(id_, o.id_);
    std::swap(close_, o.close_);
    return *this;
  }
  hid_t get() const { return id_; }
  /// Closes now, reporting a failure (a close writes what is cached).
  void Close(const std::string& what) {
    const hid_t id = std::exchange(id_, -1);
    if (id >= 0) Check(close_(id), "closing " + what);
  }

 private:
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
};

Handle Space(std::initializer_list<hsize_t> dims) {
  const std::vector<hsize_t> d(dims);
  return {Check(H5Screate_simple(static_cast<int>(d.size()), d.data(), nullptr),
                "a dataspace"),
          H5Sclose};
}

Handle Group(hid_t parent, const char* name) {
  Handle lcpl(Check(H5Pcreate(H5P_LINK_CREATE), "a property list"), H5Pclose);
  Check(H5Pset_create_intermediate_group(lcpl.get(), 1), "a property list");
  return {Check(H5Gcreate2(parent, name, lcpl.get(), H5P_DEFAULT, H5P_DEFAULT),
                std::string("group ") + name),
          H5Gclose};
}

/// A scalar UTF-8 string dataset (variable length) holding `text`.
void WriteString(hid_t parent, const char* name, const std::string& text) {
  Handle type(Check(H5Tcopy(H5T_C_S1), "a string type"), H5Tclose);
  Check(H5Tset_size(type.get(), H5T_VARIABLE), "a string type");
  Check(H5Tset_cset(type.get(), H5T_CSET_UTF8), "a string type");
  Handle space(Check(H5Screate(H5S_SCALAR), "a dataspace"), H5Sclose);
  Handle set(Check(H5Dcreate2(parent, name, type.get(), space.get(),
                              H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                   std::string("dataset ") + name),
             H5Dclose);
  const char* data = text.c_str();
  Check(H5Dwrite(set.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &data),
        std::string("writing ") + name);
  set.Close(name);
}

void StringAttribute(hid_t object, const char* name, const std::string& text) {
  Handle type(Check(H5Tcopy(H5T_C_S1), "a string type"), H5Tclose);
  Check(H5Tset_size(type.get(), H5T_VARIABLE), "a string type");
  Check(H5Tset_cset(type.get(), H5T_CSET_UTF8), "a string type");
  Handle space(Check(H5Screate(H5S_SCALAR), "a dataspace"), H5Sclose);
  Handle a(Check(H5Acreate2(object, name, type.get(), space.get(), H5P_DEFAULT,
                            H5P_DEFAULT),
                 std::string("attribute ") + name),
           H5Aclose);
  const char* data = text.c_str();
  Check(H5Awrite(a.get(), type.get(), &data), std::string("attribute ") + name);
}

void NumberAttribute(hid_t object, const char* name, double value) {
  Handle space(Check(H5Screate(H5S_SCALAR), "a dataspace"), H5Sclose);
  Handle a(Check(H5Acreate2(object, name, H5T_IEEE_F64LE, space.get(),
                            H5P_DEFAULT, H5P_DEFAULT),
                 std::string("attribute ") + name),
           H5Aclose);
  Check(H5Awrite(a.get(), H5T_NATIVE_DOUBLE, &value),
        std::string("attribute ") + name);
}

/// A dataset of `dims`, chunked by `chunk`, deflated at level 1, zlib's
/// fastest: zlib is most of the export's time (the byte shuffle filter made
/// a plate scan's A-scans larger: 0.35 of raw against 0.33).
Handle Dataset(hid_t parent, const std::string& name, hid_t file_type,
               std::initializer_list<hsize_t> dims,
               std::initializer_list<hsize_t> chunk, const void* fill = nullptr,
               hid_t fill_type = -1, hid_t dapl = H5P_DEFAULT) {
  Handle space = Space(dims);
  Handle dcpl(Check(H5Pcreate(H5P_DATASET_CREATE), "a property list"),
              H5Pclose);
  const std::vector<hsize_t> c(chunk);
  Check(H5Pset_chunk(dcpl.get(), static_cast<int>(c.size()), c.data()),
        "chunking " + name);
  Check(H5Pset_deflate(dcpl.get(), 1), "deflate of " + name);
  if (fill) Check(H5Pset_fill_value(dcpl.get(), fill_type, fill), "fill");
  return {Check(H5Dcreate2(parent, name.c_str(), file_type, space.get(),
                           H5P_DEFAULT, dcpl.get(), dapl),
                "dataset " + name),
          H5Dclose};
}

/// Writes `data` (in memory type `type`) into the hyperslab `start` +
/// `count` of `set`.
void WriteSlab(hid_t set, hid_t type, std::initializer_list<hsize_t> start,
               std::initializer_list<hsize_t> count, const void* data,
               const std::string& what) {
  Handle file_space(Check(H5Dget_space(set), "a dataspace"), H5Sclose);
  const std::vector<hsize_t> s(start), n(count);
  Check(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, s.data(), nullptr,
                            n.data(), nullptr),
        "selecting in " + what);
  Handle memory(
      Check(H5Screate_simple(static_cast<int>(n.size()), n.data(), nullptr),
            "a dataspace"),
      H5Sclose);
  Check(H5Dwrite(set, type, memory.get(), file_space.get(), H5P_DEFAULT, data),
        "writing " + what);
}

/// A (u, v) dataset of the grid written whole from `values` (u-major).
template <typename T>
void WriteGrid(hid_t parent, const std::string& name, hid_t file_type,
               hid_t memory_type, const NdeGrid& g,
               const std::vector<T>& values) {
  const auto w = static_cast<hsize_t>(g.width);
  const auto h = static_cast<hsize_t>(g.height);
  Handle set = Dataset(parent, name, file_type, {w, h},
                       {g.lines_along_u ? w : 1, g.lines_along_u ? 1 : h});
  Check(H5Dwrite(set.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT,
                 values.data()),
        "writing " + name);
  set.Close(name);
}

/// A C-scan given row-major by v, as a u-major (u, v) dataset.
void WriteCscan(hid_t parent, const std::string& name, const NdeGrid& g,
                const std::vector<double>& by_v, const char* unit) {
  std::vector<double> by_u(by_v.size());
  for (int r = 0; r < g.height; ++r) {
    for (int c = 0; c < g.width; ++c) {
      by_u[static_cast<std::size_t>(c) * g.height + r] =
          by_v[static_cast<std::size_t>(r) * g.width + c];
    }
  }
  WriteGrid(parent, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, g, by_u);
  Handle set(Check(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), name),
             H5Dclose);
  StringAttribute(set.get(), "unit", unit);
  StringAttribute(set.get(), "missing", "NaN: no A-scan gated in the cell");
}

}  // namespace

bool NdeWriteError::disk_full() const {
  return error_number_ == ENOSPC || error_number_ == EDQUOT ||
         error_number_ == EFBIG;
}

std::optional<std::pair<int, int>> NdeNodeOf(const NdeGrid& grid, double u_mm,
                                             double v_mm) {
  if (!std::isfinite(u_mm) || !std::isfinite(v_mm)) return std::nullopt;
  const double cu = std::floor((u_mm - grid.u0_mm) / grid.pitch_u_mm + 0.5);
  double dv = v_mm - grid.v0_mm;
  if (grid.v_period_mm > 0.0) {
    dv -= grid.v_period_mm *
          std::floor((dv + 0.5 * grid.pitch_v_mm) / grid.v_period_mm);
  }
  const double cv = std::floor(dv / grid.pitch_v_mm + 0.5);
  if (!(cu >= 0.0 && cu < grid.width && cv >= 0.0 && cv < grid.height))
    return std::nullopt;
  return std::pair<int, int>{static_cast<int>(cu), static_cast<int>(cv)};
}

std::uint64_t NdeFileBoundBytes(const NdeContent& content,
                                const storage::ScanInfo& info) {
  const auto cells = static_cast<std::uint64_t>(content.grid.width) *
                     static_cast<std::uint64_t>(content.grid.height);
  const auto samples = static_cast<std::uint64_t>(info.samples_per_record);
  const auto records = static_cast<std::uint64_t>(info.records_stored);
  return cells * (samples * 2 + 1 + 8 + 16 * content.gates.size()) +
         records * (16 + 8) + content.setup_json.size() +
         content.properties_json.size() + (std::uint64_t{1} << 20);
}

NdeExportStats WriteNdeFile(const std::filesystem::path& path,
                            const NdeContent& content,
                            storage::ScanRepository& scans,
                            std::string_view job_id) {
  const NdeGrid& g = content.grid;
  if (g.width < 1 || g.height < 1 || !(g.pitch_u_mm > 0) || !(g.pitch_v_mm > 0))
    throw std::invalid_argument("NDE export: an empty grid");
  const auto cells = static_cast<std::size_t>(g.width) * g.height;
  for (const NdeGateCscans& gate : content.gates) {
    if (gate.peak_percent.size() != cells || gate.time_s.size() != cells)
      throw std::invalid_argument("NDE export: the C-scans of " + gate.name +
                                  " are not width × height");
  }
  const auto info = scans.Info(job_id);
  if (!info)
    throw std::runtime_error("job '" + std::string(job_id) +
                             "' stored no scan");
  const auto n = static_cast<std::size_t>(info->samples_per_record);
  const auto u_major = [&](int c, int r) {
    return static_cast<std::size_t>(c) * g.height + static_cast<std::size_t>(r);
  };

  // Pass 1, the records alone: each node's nearest record with an A-scan,
  // the status bits, and every record's exact position.
  NdeExportStats stats;
  std::vector<std::int64_t> node_record(cells, -1);
  std::vector<float> node_distance(cells,
                                   std::numeric_limits<float>::infinity());
  std::vector<std::uint8_t> status(cells, 0);
  const auto records = static_cast<hsize_t>(info->records_stored);

  // A file whose write failed (a full disk) cannot be closed cleanly: HDF5
  // keeps what it could not flush, and its exit handler, closing it again,
  // crashes. No exit handler, then: every file written here is closed here,
  // and a failed one stays unflushed until the process ends. Only the first
  // HDF5 call of the process can ask it.
  static std::once_flag library;
  std::call_once(library, [] {
    H5dont_atexit();
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  });
  Handle file(
      Check(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT),
            "creating " + path.string()),
      H5Fclose);
  WriteString(file.get(), "Properties", content.properties_json);
  Handle public_group = Group(file.get(), "Public");
  WriteString(public_group.get(), "Setup", content.setup_json);
  Handle datasets = Group(file.get(), kDatasets);
  Handle private_group = Group(file.get(), "/Private/utcell");
  for (const auto& [key, value] : content.private_attributes.items()) {
    if (value.is_number())
      NumberAttribute(private_group.get(), key.c_str(), value.get<double>());
    else if (value.is_string())
      StringAttribute(private_group.get(), key.c_str(),
                      value.get<std::string>());
  }

  const int minus_one = -1;
  const hsize_t table_chunk = std::clamp<hsize_t>(records, 1, 65536);
  Handle positions =
      Dataset(private_group.get(), "RecordPositions", H5T_IEEE_F64LE,
              {std::max<hsize_t>(records, 1), 2}, {table_chunk, 2});
  StringAttribute(positions.get(), "columns", "u_mm, v_mm");
  StringAttribute(positions.get(), "description",
                  "Each record's exact surface position (mm), by record index");
  Handle record_nodes =
      Dataset(private_group.get(), "RecordNodes", H5T_STD_I32LE,
              {std::max<hsize_t>(records, 1), 2}, {table_chunk, 2}, &minus_one,
              H5T_NATIVE_INT);
  StringAttribute(record_nodes.get(), "columns", "u_index, v_index");
  StringAttribute(record_nodes.get(), "description",
                  "The (u, v) node each record was assigned to (nearest node; "
                  "-1 outside the grid)");
  std::vector<double> uv;
  std::vector<std::int32_t> nodes;
  scans.ForEachChunkRecords(job_id, [&](const storage::ScanChunkView& chunk) {
    uv.clear();
    nodes.clear();
    for (std::size_t i = 0; i < chunk.records.size(); ++i) {
      const storage::ScanRecord& r = chunk.records[i];
      const std::int64_t index =
          chunk.first_record + static_cast<std::int64_t>(i);
      uv.push_back(r.u_mm);
      uv.push_back(r.v_mm);
      const auto node = NdeNodeOf(g, r.u_mm, r.v_mm);
      ++stats.records;
      if (!node) {
        ++stats.records_outside;
        nodes.push_back(-1);
        nodes.push_back(-1);
        continue;
      }
      const auto [c, row] = *node;
      nodes.push_back(c);
      nodes.push_back(row);
      const std::size_t k = u_major(c, row);
      if (r.flags & kNoAscan) {
        if (node_record[k] < 0) status[k] |= kNdeNoSynchro;
        continue;
      }
      double du = r.u_mm - (g.u0_mm + c * g.pitch_u_mm);
      double dv = r.v_mm - (g.v0_mm + row * g.pitch_v_mm);
      if (g.v_period_mm > 0.0)
        dv -= g.v_period_mm * std::round(dv / g.v_period_mm);
      const auto d = static_cast<float>(std::hypot(du, dv));
      if (d < node_distance[k]) {
        node_distance[k] = d;
        node_record[k] = index;
        status[k] = kNdeHasData;
        if (r.flags & hw::kRecordSaturated) status[k] |= kNdeSaturated;
        if (r.flags & hw::kRecordNoSignal) status[k] |= kNdeNoSignal;
      }
      stats.max_offset_u_mm = std::max(stats.max_offset_u_mm, std::abs(du));
      stats.max_offset_v_mm = std::max(stats.max_offset_v_mm, std::abs(dv));
    }
    const auto first = static_cast<hsize_t>(chunk.first_record);
    const auto count = static_cast<hsize_t>(chunk.records.size());
    WriteSlab(positions.get(), H5T_NATIVE_DOUBLE, {first, 0}, {count, 2},
              uv.data(), "RecordPositions");
    WriteSlab(record_nodes.get(), H5T_NATIVE_INT32, {first, 0}, {count, 2},
              nodes.data(), "RecordNodes");
  });
  positions.Close("RecordPositions");
  record_nodes.Close("RecordNodes");
  node_distance = {};
  for (std::int64_t r : node_record) stats.cells_with_ascan += r >= 0;

  // Pass 2, the samples: each node's record written into its place, a scan
  // line at a time. A line's A-scans are gathered in a buffer and written
  // whole (whole chunks: HDF5 compresses them once and never reads them
  // back) as soon as every record it holds has come, which on a raster is
  // as its line ends. At most a few lines are gathered at once (records that
  // come back to a line, at a turn-around); past that the oldest is written
  // as it is and its later records one at a time, which the chunk cache
  // (a few lines) takes without reading the chunk back.
  const auto w = static_cast<hsize_t>(g.width);
  const auto h = static_cast<hsize_t>(g.height);
  const auto nn = static_cast<hsize_t>(std::max<std::size_t>(n, 1));
  const hsize_t line = g.lines_along_u ? w : h;
  const hsize_t lines = g.lines_along_u ? h : w;
  const hsize_t line_part =
      std::clamp<hsize_t>(kMaxChunkBytes / (2 * nn), 1, line);
  const hsize_t chunk_bytes = line_part * nn * 2;
  Handle dapl(Check(H5Pcreate(H5P_DATASET_ACCESS), "a property list"),
              H5Pclose);
  Check(H5Pset_chunk_cache(dapl.get(), 1031, 4 * chunk_bytes, 1.0),
        "the chunk cache");
  const std::int16_t zero = 0;
  Handle amplitude = Dataset(
      datasets.get(), "0-AScanAmplitude", H5T_STD_I16LE, {w, h, nn},
      {g.lines_along_u ? line_part : 1, g.lines_along_u ? 1 : line_part, nn},
      &zero, H5T_NATIVE_INT16, dapl.get());
  std::vector<std::int32_t> held(lines, 0);  // nodes of a line with an A-scan
  for (int c = 0; c < g.width; ++c) {
    for (int r = 0; r < g.height; ++r) {
      if (node_record[u_major(c, r)] >= 0) ++held[g.lines_along_u ? r : c];
    }
  }
  struct Line {
    std::vector<std::int16_t> samples;
    std::int32_t received = 0;
    std::uint64_t used = 0;
  };
  std::map<hsize_t, Line> open;
  std::vector<bool> written(lines, false);
  const std::size_t line_bytes = line * nn * 2;
  const std::size_t max_open = std::clamp<std::size_t>(
      (std::size_t{64} << 20) / std::max<std::size_t>(line_bytes, 1), 1, 8);
  std::uint64_t clock = 0;
  // A whole line's chunks are deflated on worker threads (zlib is most of
  // the export's time) and written by this thread, in order, as HDF5 chunks
  // filtered already (H5Dwrite_chunk: the serial HDF5 library is not
  // thread-safe). At most `in_flight` lines are being deflated.
  const std::size_t in_flight =
      std::clamp<std::size_t>(std::thread::hardware_concurrency(), 1, 4);
  struct Deflated {
    std::array<hsize_t, 3> offset;
    std::vector<Bytef> bytes;
  };
  std::deque<std::future<std::vector<Deflated>>> pending;
  const auto write_deflated = [&] {
    std::vector<Deflated> parts = pending.front().get();
    pending.pop_front();
    for (const Deflated& part : parts) {
      Check(H5Dwrite_chunk(amplitude.get(), H5P_DEFAULT, 0, part.offset.data(),
                           part.bytes.size(), part.bytes.data()),
            "writing 0-AScanAmplitude");
    }
  };
  const auto write_line = [&](std::map<hsize_t, Line>::iterator it) {
    const hsize_t l = it->first;
    written[l] = true;
    pending.push_back(std::async(
        std::launch::async, [samples = std::move(it->second.samples), l, line,
                             line_part, nn, along_u = g.lines_along_u] {
          std::vector<Deflated> parts;
          std::vector<std::int16_t> chunk(line_part * nn, 0);
          for (hsize_t first = 0; first < line; first += line_part) {
            const hsize_t count = std::min(line_part, line - first);
            std::fill(std::copy_n(samples.begin() + first * nn, count * nn,
                                  chunk.begin()),
                      chunk.end(), 0);
            Deflated part{.offset = along_u
                                        ? std::array<hsize_t, 3>{first, l, 0}
                                        : std::array<hsize_t, 3>{l, first, 0}};
            const uLong raw = chunk.size() * sizeof(std::int16_t);
            uLongf size = compressBound(raw);
            part.bytes.resize(size);
            if (compress2(part.bytes.data(), &size,
                          reinterpret_cast<const Bytef*>(chunk.data()), raw,
                          1) != Z_OK)
              throw NdeWriteError("deflate failed on a line", 0);
            part.bytes.resize(size);
            parts.push_back(std::move(part));
          }
          return parts;
        }));
    open.erase(it);
    while (pending.size() > in_flight) write_deflated();
  };
  scans.ForEachChunk(job_id, [&](const storage::ScanChunkView& chunk) {
    for (std::size_t i = 0; i < chunk.records.size(); ++i) {
      const storage::ScanRecord& r = chunk.records[i];
      const std::int64_t index =
          chunk.first_record + static_cast<std::int64_t>(i);
      if (r.flags & kNoAscan) continue;
      const auto node = NdeNodeOf(g, r.u_mm, r.v_mm);
      if (!node) continue;
      const auto [c, row] = *node;
      if (node_record[u_major(c, row)] != index) continue;
      const std::int16_t* a = chunk.samples.data() + i * n;
      const auto l = static_cast<hsize_t>(g.lines_along_u ? row : c);
      const auto at = static_cast<std::size_t>(g.lines_along_u ? c : row);
      if (written[l]) {
        // The line's own chunks first, or they would overwrite this.
        while (!pending.empty()) write_deflated();
        WriteSlab(amplitude.get(), H5T_NATIVE_INT16,
                  {static_cast<hsize_t>(c), static_cast<hsize_t>(row), 0},
                  {1, 1, nn}, a, "0-AScanAmplitude");
        continue;
      }
      auto it = open.find(l);
      if (it == open.end()) {
        if (open.size() >= max_open) {
          auto oldest = open.begin();
          for (auto o = open.begin(); o != open.end(); ++o) {
            if (o->second.used < oldest->second.used) oldest = o;
          }
          write_line(oldest);
        }
        it = open.emplace(l, Line{}).first;
        it->second.samples.assign(line * nn, 0);
      }
      Line& buffer = it->second;
      std::copy(a, a + n, buffer.samples.begin() + at * nn);
      buffer.used = ++clock;
      if (++buffer.received == held[l]) write_line(it);
    }
  });
  while (!open.empty()) write_line(open.begin());
  while (!pending.empty()) write_deflated();
  amplitude.Close("0-AScanAmplitude");

  WriteGrid(datasets.get(), "1-AScanStatus", H5T_STD_U8LE, H5T_NATIVE_UINT8, g,
            status);
  {
    Handle set(Check(H5Dopen2(datasets.get(), "1-AScanStatus", H5P_DEFAULT),
                     "1-AScanStatus"),
               H5Dclose);
    StringAttribute(
        set.get(), "bits",
        "1 hasData, 2 noSynchro (a missed trigger or a pulse the PRF "
        "refused, and no A-scan), "
        "4 saturated, 8 no_signal (utcell's own)");
  }
  WriteGrid(private_group.get(), "NodeRecords", H5T_STD_I64LE, H5T_NATIVE_INT64,
            g, node_record);
  {
    Handle set(Check(H5Dopen2(private_group.get(), "NodeRecords", H5P_DEFAULT),
                     "NodeRecords"),
               H5Dclose);
    StringAttribute(set.get(), "description",
                    "The record index whose A-scan each node holds (-1: none)");
  }
  int id = 2;
  for (const NdeGateCscans& gate : content.gates) {
    WriteCscan(datasets.get(), std::to_string(id++) + "-CScanPeak", g,
               gate.peak_percent, "Percent");
    WriteCscan(datasets.get(), std::to_string(id++) + "-CScanTime", g,
               gate.time_s, "Seconds");
  }
  datasets.Close("the datasets");
  private_group.Close("/Private");
  public_group.Close("/Public");
  Check(H5Fflush(file.get(), H5F_SCOPE_GLOBAL), "flushing the file");
  file.Close(path.string());
  return stats;
}

// --- the Setup document -----------------------------------------------------

nlohmann::json NdePropertiesJson(const std::string& creation_date) {
  return {{"$schema", "./Properties-Schema-4.3.0.json"},
          {"file",
           {{"createdByAppName", "utcell"},
            {"createdByAppVersion", "0.1.0"},
            {"creationDate", creation_date},
            {"formatVersion", "4.3.0"},
            {"description",
             "Robotic through-transmission scan exported by utcell"}}},
          {"methods", {"UT"}}};
}

namespace {

constexpr double kMm = 1e-3;

nlohmann::json Axis(const char* axis, double offset_mm, double pitch_mm,
                    int quantity) {
  return {{"axis", axis},
          {"offset", offset_mm * kMm},
          {"resolution", pitch_mm * kMm},
          {"quantity", quantity}};
}

double Number(const nlohmann::json& shape, const char* key) {
  const auto it = shape.find(key);
  return it != shape.end() && it->is_number() ? it->get<double>() : 0.0;
}

/// The shear (transverse) velocity of a built-in wall material in m/s,
/// which the format requires and through transmission at normal incidence
/// neither uses nor measures: handbook values (J. and H. Krautkrämer,
/// Ultrasonic Testing of Materials, 4th ed., Table A: mild steel 3230,
/// aluminium 3130, Perspex 1430 m/s). Otherwise (a composite such as GFRP,
/// whose shear velocity depends on its lay-up, or a material of the
/// request's own) the isotropic estimate for a Poisson's ratio of 1/3,
/// cT = cL * sqrt((1 - 2 nu) / (2 (1 - nu))) = cL / 2.
double ShearVelocity(const storage::AcquisitionSettings::Material& m) {
  static constexpr std::pair<std::string_view, double> kHandbook[] = {
      {"steel", 3230.0}, {"aluminium", 3130.0}, {"pmma", 1430.0}};
  for (const auto& [name, c_t] : kHandbook)
    if (m.name == name) return c_t;
  return 0.5 * m.velocity_m_per_s;
}

// The specimen's material; a weld scan's shear velocity is its wall
// material's (welds::FindWallMaterial, stored with the scan).
nlohmann::json Material(const NdeScanDescription& scan) {
  const storage::AcquisitionSettings& s = scan.settings;
  const double shear =
      scan.weld.is_object()
          ? scan.weld.value("material", nlohmann::json::object())
                .value("shear_m_per_s", ShearVelocity(s.wall_material))
          : ShearVelocity(s.wall_material);
  nlohmann::json m = {
      {"name", s.wall_material.name.empty() ? "unknown" : s.wall_material.name},
      {"longitudinalWave",
       {{"nominalVelocity", s.wall_material.velocity_m_per_s}}},
      {"transversalVerticalWave", {{"nominalVelocity", shear}}}};
  if (s.wall_material.density_kg_per_m3 > 0)
    m["density"] = s.wall_material.density_kg_per_m3 * 1e-3;  // g/cm³
  return m;
}

/// The specimen: a tube as a pipe, a plate as a plate, one wall of a box as
/// a plate of that wall, a mesh part as a plate of its wall thickness (the
/// format has no free-form shell).
nlohmann::json Specimen(const NdeScanDescription& scan) {
  const storage::AcquisitionSettings& s = scan.settings;
  const std::string type = scan.shape.value("type", "");
  const double thickness_mm = s.wall_thickness_mm > 0
                                  ? s.wall_thickness_mm
                                  : Number(scan.shape, "thickness_mm");
  if (type == "tube") {
    nlohmann::json pipe = {
        {"thickness", thickness_mm * kMm},
        {"outerRadius", 0.5 * Number(scan.shape, "outer_diameter_mm") * kMm},
        {"angularOpening", 360.0},
        {"material", Material(scan)},
        {"surfaces", {{{"id", 0}, {"name", "Outside"}}}}};
    if (Number(scan.shape, "length_mm") > 0)
      pipe["length"] = Number(scan.shape, "length_mm") * kMm;
    nlohmann::json specimen = {{"id", 0}, {"pipeGeometry", pipe}};
    if (scan.weld.is_object() && scan.weld.contains("bead")) {
      // A weld scan's single-V bead (weld_part.h): the bevel angle from the
      // wall normal, the cap's width and reinforcement, the HAZ's width.
      const nlohmann::json& bead = scan.weld["bead"];
      specimen["weldGeometry"] = {
          {"weldAngle", Number(bead, "bevel_angle_deg")},
          {"bevelShape", "V"},
          {"symmetry", "Symmetric"},
          {"material", Material(scan)},
          {"heatAffectedZoneWidth", Number(bead, "haz_width_mm") * kMm},
          {"upperCap",
           {{"width", Number(bead, "cap_width_mm") * kMm},
            {"height", Number(bead, "reinforcement_mm") * kMm}}}};
    }
    return specimen;
  }
  nlohmann::json plate = {{"thickness", thickness_mm * kMm},
                          {"material", Material(scan)},
                          {"surfaces", {{{"id", 0}, {"name", "Top"}}}}};
  double length_mm = 0, width_mm = 0;
  if (type == "plate") {
    length_mm = Number(scan.shape, "length_mm");
    width_mm = Number(scan.shape, "width_mm");
  } else if (type == "semi_enclosed_box") {
    const double x = Number(scan.shape, "length_mm");
    const double y = Number(scan.shape, "width_mm");
    const double z = Number(scan.shape, "height_mm");
    if (scan.surface == "bottom") {
      length_mm = x;
      width_mm = y;
    } else {
      length_mm = scan.surface.starts_with('x') ? y : x;
      width_mm = z;
    }
  }
  if (length_mm > 0) plate["length"] = length_mm * kMm;
  if (width_mm > 0) plate["width"] = width_mm * kMm;
  return {{"id", 0}, {"plateGeometry", plate}};
}

nlohmann::json Probe(int id, const storage::AcquisitionSettings& s,
                     const char* role) {
  return {{"id", id},
          {"model", std::string("utcell ") + role},
          {"serie", "Immersion"},
          {"conventionalRound",
           {{"centralFrequency", s.frequency_mhz * 1e6},
            {"diameter", s.element_diameter_mm * kMm},
            {"elements",
             {{{"id", 0},
               {"acquisitionUnitId", 0},
               {"connectorName", id == 0 ? "P1" : "R1"}}}}}},
          {"wedgeAssociation", {{"wedgeId", id}, {"mountingLocationId", 0}}}};
}

nlohmann::json WaterColumn(int id, const storage::AcquisitionSettings& s,
                           double water_path_mm, double skew_deg) {
  const double water =
      s.water.velocity_m_per_s > 0 ? s.water.velocity_m_per_s : 1480.0;
  return {{"id", id},
          {"model", "Water column"},
          {"fluidColumn",
           {{"nominalHeight", water_path_mm * kMm},
            {"longitudinalVelocity", water},
            {"mountingLocations",
             {{{"id", 0},
               {"wedgeAngle", 0.0},
               {"primaryOffset", 0.0},
               {"secondaryOffset", 0.0},
               {"tertiaryOffset", 0.0}}}}}},
          {"positioning",
           {{"specimenId", 0},
            {"surfaceId", 0},
            {"uCoordinateOffset", 0.0},
            {"vCoordinateOffset", 0.0},
            {"skewAngle", skew_deg}}}};
}

/// What a scan kind puts into the Setup: the member of the conventional UT
/// process that names its probes (pulseEcho, pitchCatch or tofd), the probes
/// and their wedges. One per mode that exports (kScanKinds); the rest of the
/// Setup is the same for every kind.
struct ScanKind {
  std::string_view mode;
  nlohmann::json (*probe_roles)(const NdeScanDescription&);
  nlohmann::json (*probes)(const NdeScanDescription&);
  nlohmann::json (*wedges)(const NdeScanDescription&);
  /// The conventional process's waveMode, velocity, wedgeDelay and the
  /// beam's refractedAngle.
  nlohmann::json (*beam)(const NdeScanDescription&);
};

// Through transmission: a pitch-catch pair, the transmitter (probe 0) on one
// side of the wall and the receiver (probe 1) on the other, each on its water
// column, the receiver facing back.
nlohmann::json PitchCatchRoles(const NdeScanDescription&) {
  return {{"pitchCatch", {{"pulserProbeId", 0}, {"receiverProbeId", 1}}}};
}
nlohmann::json PitchCatchProbes(const NdeScanDescription& scan) {
  const storage::AcquisitionSettings& s = scan.settings;
  const bool master_transmits = s.transmitter != "slave";
  return {
      Probe(0, s,
            master_transmits ? "master (transmitter)" : "slave (transmitter)"),
      Probe(1, s, master_transmits ? "slave (receiver)" : "master (receiver)")};
}
nlohmann::json PitchCatchWedges(const NdeScanDescription& scan) {
  const storage::AcquisitionSettings& s = scan.settings;
  return {WaterColumn(0, s, s.water_path_tx_mm, 0.0),
          WaterColumn(1, s, s.water_path_rx_mm, 180.0)};
}
// At normal incidence through the wall, longitudinal, no wedge.
nlohmann::json NormalBeam(const NdeScanDescription& scan) {
  return {{"waveMode", "Longitudinal"},
          {"velocity", scan.settings.wall_material.velocity_m_per_s},
          {"wedgeDelay", 0.0},
          {"refractedAngle", 0.0}};
}

// The pulse-echo weld scans (issue 31): one contact probe (0) on its
// angle-beam wedge, transmitting and receiving; the beam refracted into the
// wall in the wave of the probe, the wedge's delay there and back.
nlohmann::json PulseEchoRoles(const NdeScanDescription&) {
  return {{"pulseEcho", {{"probeId", 0}}}};
}
nlohmann::json PulseEchoProbes(const NdeScanDescription& scan) {
  nlohmann::json probe = Probe(0, scan.settings, "angle-beam probe");
  probe["serie"] = "Contact angle beam";
  return {probe};
}
nlohmann::json PulseEchoWedges(const NdeScanDescription& scan) {
  const nlohmann::json wedge =
      scan.weld.value("wedge", nlohmann::json::object());
  // The exit point lies exit_offset_mm from the element's foot towards the
  // beam (primary axis), the element height_mm above the contact face. The
  // wedge's outline (width, length) is not modelled: 0.
  return {{{"id", 0},
           {"model", "utcell angle-beam wedge"},
           {"angleBeamWedge",
            {{"width", 0.0},
             {"height", wedge.value("height_mm", 0.0) * kMm},
             {"length", 0.0},
             {"longitudinalVelocity", wedge.value("velocity_m_per_s", 0.0)},
             {"mountingLocations",
              {{{"id", 0},
                {"wedgeAngle", wedge.value("angle_deg", 0.0)},
                {"primaryOffset", -wedge.value("exit_offset_mm", 0.0) * kMm},
                {"secondaryOffset", 0.0},
                {"tertiaryOffset", wedge.value("height_mm", 0.0) * kMm}}}}}},
           {"positioning",
            {{"specimenId", 0},
             {"surfaceId", 0},
             {"uCoordinateOffset", 0.0},
             {"vCoordinateOffset", 0.0},
             {"skewAngle", 90.0}}}}};
}
nlohmann::json RefractedBeam(const NdeScanDescription& scan) {
  const nlohmann::json wedge =
      scan.weld.value("wedge", nlohmann::json::object());
  return {{"waveMode", scan.weld.value("wave", "shear") == "shear"
                           ? "TransversalVertical"
                           : "Longitudinal"},
          {"velocity", scan.weld.value("beam_velocity_m_per_s", 0.0)},
          {"wedgeDelay", 2.0 * wedge.value("delay_us", 0.0) * 1e-6},
          {"refractedAngle", scan.weld.value("refracted_angle_deg", 0.0)}};
}

constexpr ScanKind kScanKinds[] = {
    {"through_transmission", PitchCatchRoles, PitchCatchProbes,
     PitchCatchWedges, NormalBeam},
    {"pulse_echo_weld", PulseEchoRoles, PulseEchoProbes, PulseEchoWedges,
     RefractedBeam},
};

const ScanKind* KindOf(std::string_view mode) {
  for (const ScanKind& kind : kScanKinds) {
    if (kind.mode == mode) return &kind;
  }
  return nullptr;
}

}  // namespace

bool NdeExportable(std::string_view mode) { return KindOf(mode) != nullptr; }

nlohmann::json NdeSetupJson(const NdeScanDescription& scan) {
  const storage::AcquisitionSettings& s = scan.settings;
  const ScanKind* kind = KindOf(s.mode);
  if (!kind)
    throw std::invalid_argument("no NDE export for scans of mode '" + s.mode +
                                "' yet");
  const NdeGrid& g = scan.grid;
  const double rate_hz = s.sample_rate_mhz * 1e6;
  const nlohmann::json u = Axis("UCoordinate", g.u0_mm, g.pitch_u_mm, g.width);
  const nlohmann::json v = Axis("VCoordinate", g.v0_mm, g.pitch_v_mm, g.height);
  const nlohmann::json ultrasound = {{"axis", "Ultrasound"},
                                     {"offset", s.start_us * 1e-6},
                                     {"resolution", 1.0 / rate_hz},
                                     {"quantity", s.samples_per_record}};
  const std::string base = kDatasets;
  const double fs = s.full_scale_counts;
  const double record_end_s =
      (s.start_us + s.samples_per_record / s.sample_rate_mhz) * 1e-6;
  const nlohmann::json datasets = {
      {{"id", 0},
       {"name", "A-scans"},
       {"dataClass", "AScanAmplitude"},
       {"storageMode", "Paintbrush"},
       {"dataTransformations", {{{"processId", 0}}}},
       {"dataValue",
        {{"min", -fs},
         {"max", fs},
         {"unitMin", -100.0},
         {"unitMax", 100.0},
         {"unit", "Percent"}}},
       {"path", base + "0-AScanAmplitude"},
       {"dimensions", {u, v, ultrasound}}},
      {{"id", 1},
       {"name", "A-scan status"},
       {"dataClass", "AScanStatus"},
       {"storageMode", "Paintbrush"},
       {"dataTransformations", {{{"processId", 0}}}},
       {"dataValue",
        {{"unit", "Bitfield"},
         {"hasData", kNdeHasData},
         {"noSynchro", kNdeNoSynchro},
         {"saturated", kNdeSaturated}}},
       {"path", base + "1-AScanStatus"},
       {"dimensions", {u, v}}},
      {{"id", 2},
       {"name", "Gate A peak"},
       {"dataClass", "CScanPeak"},
       {"storageMode", "Paintbrush"},
       {"dataTransformations", {{{"processId", 1}}}},
       {"dataValue",
        {{"min", 0.0},
         {"max", 100.0},
         {"unitMin", 0.0},
         {"unitMax", 100.0},
         {"unit", "Percent"}}},
       {"path", base + "2-CScanPeak"},
       {"dimensions", {u, v}}},
      {{"id", 3},
       {"name", "Gate A time"},
       {"dataClass", "CScanTime"},
       {"storageMode", "Paintbrush"},
       {"dataTransformations", {{{"processId", 1}}}},
       {"dataValue",
        {{"min", s.start_us * 1e-6},
         {"max", record_end_s},
         {"unitMin", s.start_us * 1e-6},
         {"unitMax", record_end_s},
         {"unit", "Seconds"}}},
       {"path", base + "3-CScanTime"},
       {"dimensions", {u, v}}}};
  nlohmann::json ultrasonic = kind->probe_roles(scan);
  const nlohmann::json beam = kind->beam(scan);
  ultrasonic.update({{"waveMode", beam["waveMode"]},
                     {"velocity", beam["velocity"]},
                     {"wedgeDelay", beam["wedgeDelay"]},
                     {"rectification", "None"},
                     {"gain", s.gain_db},
                     {"digitizingFrequency", rate_hz},
                     {"beams",
                      {{{"id", 0},
                        {"refractedAngle", beam["refractedAngle"]},
                        {"ascanStart", s.start_us * 1e-6},
                        {"ascanLength", s.samples_per_record / rate_hz}}}}});
  const nlohmann::json acquisition = {
      {"id", 0},
      {"inputs", nlohmann::json::array()},
      {"outputs",
       {{{"id", 0}, {"datasetId", 0}, {"dataClass", "AScanAmplitude"}},
        {{"id", 1}, {"datasetId", 1}, {"dataClass", "AScanStatus"}}}},
      {"dataMappingId", 0},
      {"implementation", "Hardware"},
      {"ultrasonicConventional", ultrasonic}};
  const nlohmann::json gate_params = {{"gateId", 0},
                                      {"gateDetection", "MaximumPeak"}};
  const nlohmann::json gates = {
      {"id", 1},
      {"inputs", {{{"processId", 0}}}},
      {"outputs",
       {{{"id", 2},
         {"datasetId", 2},
         {"dataClass", "CScanPeak"},
         {"parameters", gate_params}},
        {{"id", 3},
         {"datasetId", 3},
         {"dataClass", "CScanTime"},
         {"parameters", gate_params}}}},
      {"dataMappingId", 0},
      {"implementation", "Software"},
      {"ultrasonicGates",
       {{{"id", 0},
         {"name", "Gate A"},
         {"geometry", "SoundPath"},
         {"start", scan.gate_start_us * 1e-6},
         {"length", scan.gate_length_us * 1e-6},
         {"threshold", scan.gate_threshold_percent_fsh},
         {"thresholdPolarity", "Absolute"},
         {"synchronization",
          {{"mode", "Pulse"}, {"triggeringEvent", "Peak"}}}}}}};
  nlohmann::json setup = {
      {"$schema", "./Setup-Schema-4.3.0.json"},
      {"version", "4.3.0"},
      {"scenario", "General Mapping"},
      {"groups",
       {{{"id", 0},
         {"name", "GR-1"},
         {"usage", s.mode},
         {"datasets", datasets},
         {"processes", {acquisition, gates}}}}},
      {"dataMappings",
       {{{"id", 0},
         {"specimenId", 0},
         {"surfaceId", 0},
         {"discreteGrid",
          {{"scanPattern", "RasterScan"},
           {"uCoordinateOrientation",
            scan.shape.value(
                "u_orientation",
                scan.shape.value("type", "") == "tube" ? "Along" : "Length")},
           {"dimensions", {u, v}}}}}}},
      {"specimens", {Specimen(scan)}},
      {"probes", kind->probes(scan)},
      {"wedges", kind->wedges(scan)},
      {"acquisitionUnits",
       {{{"id", 0},
         {"platform", "utcell"},
         {"model", "emulated pulser-receiver and digitizer"},
         {"name", "utcell cell"},
         {"acquisitionRate",
          scan.trigger_rate_hz > 0 ? scan.trigger_rate_hz : 1.0}}}}};
  return setup;
}

}  // namespace utcell::api
