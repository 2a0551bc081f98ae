#pragma once

// A scan job's A-scans and C-scans as a file of the NDE open format 4.x
// (HDF5 with a JSON setup; docs/nde-export.md): the root `Properties`
// dataset, `/Public/Setup`, and in `/Public/Groups/0/Datasets/` the A-scans
// on the regular (u, v) grid of the job's C-scans (u × v × samples, int16,
// one chunk a scan line, deflate), their status bits and each
// gate's C-scans; the records' exact positions under `/Private/utcell/`.
//
// The A-scans are read from storage a chunk of records at a time (two
// passes: the records, then their samples) and gathered a scan line at a
// time; each whole line is deflated on a worker thread and written as
// filtered chunks. The memory held is one storage chunk, at most 8 lines
// being gathered (64 MiB together, or one longer line) and 4 being deflated,
// and 13 bytes a grid cell (which record each node holds and its status)
// besides the C-scans, whatever the scan's length. Nothing here knows HTTP; the
// Setup and Properties documents come in as JSON text (NdeSetupJson builds the
// Setup of a through-transmission scan).

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "storage/acquisition_settings.h"
#include "storage/scan_repository.h"

namespace utcell::api {

/// The regular grid of the file's (u, v) datasets, mm: node (c, r) at
/// (u0 + c · pitch_u, v0 + r · pitch_v), as the job's C-scan grid
/// (cscan.json) places its cells.
struct NdeGrid {
  double u0_mm = 0.0;
  double v0_mm = 0.0;
  double pitch_u_mm = 1.0;
  double pitch_v_mm = 1.0;
  int width = 0;   ///< nodes along u
  int height = 0;  ///< nodes along v
  /// > 0: v wraps with this period (a tube's circumference), as in the
  /// C-scan's gridding.
  double v_period_mm = 0.0;
  /// The scan lines run along u (a line is one row of constant v): the
  /// A-scan dataset's chunks are one row; else one column.
  bool lines_along_u = true;
};

/// The node a record at (u, v) is assigned to: the nearest, each coordinate
/// rounded half up (floor(x / pitch + 0.5)) and v wrapped into
/// [−pitch_v / 2, period − pitch_v / 2) on a periodic grid, as the C-scans
/// grid their samples, so |u − u_node| and |v − v_node| are at most half a
/// pitch. nullopt when the node lies outside the grid or (u, v) is not
/// finite. Never throws.
std::optional<std::pair<int, int>> NdeNodeOf(const NdeGrid& grid, double u_mm,
                                             double v_mm);

/// One gate's C-scans, row-major by v as imaging::Cscan (values[r · width +
/// c]), NaN where the gate found no A-scan.
struct NdeGateCscans {
  std::string name;                  ///< "Gate A"
  std::vector<double> peak_percent;  ///< peak amplitude, % of full scale
  std::vector<double> time_s;        ///< time of the peak after the pulse, s
};

/// Bits of the `1-AScanStatus` dataset (one byte a node). hasData,
/// noSynchro and saturated are the format's (declared in the Setup);
/// no_signal is utcell's own, declared in the dataset's attributes.
inline constexpr std::uint8_t kNdeHasData = 1;
inline constexpr std::uint8_t kNdeNoSynchro = 2;  ///< no pulse, no A-scan
inline constexpr std::uint8_t kNdeSaturated = 4;
inline constexpr std::uint8_t kNdeNoSignal = 8;

/// What the file holds besides the stored records.
struct NdeContent {
  std::string properties_json;  ///< the root Properties dataset
  std::string setup_json;       ///< /Public/Setup
  NdeGrid grid;
  std::vector<NdeGateCscans> gates;  ///< each gate's CScanPeak, CScanTime
  int full_scale_counts = 2047;
  /// Attributes of /Private/utcell (numbers and strings), e.g. the job id.
  nlohmann::json private_attributes = nlohmann::json::object();
};

/// What WriteNdeFile placed.
struct NdeExportStats {
  std::int64_t records = 0;
  std::int64_t records_outside = 0;  ///< nearest node outside the grid
  std::int64_t cells_with_ascan = 0;
  double max_offset_u_mm = 0.0;  ///< largest |u − u_node| of a record placed
  double max_offset_v_mm = 0.0;
};

/// An HDF5 write that failed, with the operating system's error number when
/// HDF5 reported one (ENOSPC, EDQUOT, EFBIG: disk_full()), else 0.
class NdeWriteError : public std::runtime_error {
 public:
  NdeWriteError(const std::string& what, int error_number)
      : std::runtime_error(what), error_number_(error_number) {}
  int error_number() const { return error_number_; }
  bool disk_full() const;

 private:
  int error_number_;
};

/// Bytes the file can take at most: every node's A-scan uncompressed plus
/// the status, C-scans, positions and documents (deflate only makes it
/// smaller), for a free-space check before writing.
std::uint64_t NdeFileBoundBytes(const NdeContent& content,
                                const storage::ScanInfo& info);

/// Writes the file at `path` (created or truncated) from the stored scan of
/// `job_id` in `scans`. Each node holds the A-scan of the record nearest to
/// it (NdeNodeOf; ties: the lower record index); a node no record with an
/// A-scan reached has zeros and no hasData bit, noSynchro when a record
/// without an A-scan (a missed trigger, a pulse the PRF refused) was
/// assigned to it. Throws std::invalid_argument for a grid that
/// is empty or whose C-scans are not width × height, std::runtime_error when
/// the job has no stored scan, NdeWriteError when HDF5 fails (the file is
/// then partial: the caller removes it), and what the repository throws.
NdeExportStats WriteNdeFile(const std::filesystem::path& path,
                            const NdeContent& content,
                            storage::ScanRepository& scans,
                            std::string_view job_id);

/// What the Setup of a scan is built from: its stored settings, the part's
/// shape (the API's "shape" object) and material, the grid and the gate.
struct NdeScanDescription {
  storage::AcquisitionSettings settings;
  nlohmann::json shape;  ///< {"type": "plate" | "semi_enclosed_box" | ...}
  std::string surface;   ///< the scanned surface ("top", "x+", "outer")
  NdeGrid grid;
  double gate_start_us = 0.0;
  double gate_length_us = 0.0;
  double gate_threshold_percent_fsh = 0.0;
  double trigger_rate_hz = 0.0;  ///< 0: unknown (the setup needs > 0)
  /// A weld scan's settings member "weld" (server/jobs/weld_ascan_store.h:
  /// the wedge, refracted angle, wave, material, raster); null otherwise.
  nlohmann::json weld;
};

/// The Setup document (Setup-Schema-4.3.0) of a scan whose settings' mode
/// is through_transmission (a pitch-catch conventional process between the
/// transmitting and the receiving probe, each on a water column) or
/// pulse_echo_weld (a pulse-echo process of one probe on its angle-beam
/// wedge, the wave and refracted angle of `weld`). Every
/// length in m, time in s, frequency in Hz. Throws std::invalid_argument
/// naming the mode for a scan kind it cannot describe (another kind adds its
/// process here).
nlohmann::json NdeSetupJson(const NdeScanDescription& scan);

/// The Properties document (Properties-Schema-4.3.0), created now
/// (`creation_date` in ISO 8601, UTC).
nlohmann::json NdePropertiesJson(const std::string& creation_date);

/// Whether the scan kind of settings.mode has an NDE export.
bool NdeExportable(std::string_view mode);

}  // namespace utcell::api
