#pragma once

// An uploaded zip of VAL3 applications (POST /api/v1/programs, the layout
// GET /api/v1/jobs/{id}/programs/val3.zip writes: master/ and slave/, each
// with its .pjx, .pgx and .dtx), checked before anything is extracted and
// read with the VAL3 subset reader (engine/programs/val3_reader.h).

#include <cstddef>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "engine/programs/val3_reader.h"

namespace utcell::api {

/// Bounds on an upload, checked on the zip's central directory before
/// anything is extracted and again while extracting (a zip whose directory
/// lies about its sizes is cut at the bound).
struct ProgramZipLimits {
  std::size_t max_entries = 64;
  std::uint64_t max_entry_bytes = 256ull << 20;  ///< uncompressed, one file
  std::uint64_t max_total_bytes = 512ull << 20;  ///< uncompressed, all files
  /// Uncompressed / compressed of an entry above max_ratio_from_bytes
  /// (a zip bomb's ratio is in the thousands; VAL3 XML about 20–40).
  double max_ratio = 400;
  std::uint64_t max_ratio_from_bytes = 1u << 20;
  programs::Val3Limits val3;
};

/// The files of an upload by their path in the zip ("master/scan.pgx").
/// Throws ApiError: 422 naming /body for a body that is not a zip, an entry
/// whose path is absolute, has `..`, a backslash, or lies outside master/
/// and slave/ (the entry named), twice the same path; 413 for more entries
/// or more bytes than `limits` (the entry named).
std::map<std::string, std::string> ExtractProgramZip(
    std::string_view zip, const ProgramZipLimits& limits = {});

/// Both robots' applications of an upload.
struct ProgramPair {
  programs::Val3ReadApplication master, slave;
};

/// Reads master/ and slave/ of `files` (each folder holds exactly one
/// .pjx). Throws ApiError 422 naming /body, with the members file, line
/// and construct of programs::Val3Error, for anything the reader refuses
/// or a missing folder or project.
ProgramPair ReadProgramPair(const std::map<std::string, std::string>& files,
                            const programs::Val3Limits& limits = {});

/// What the resource says of one robot's application: its name, files,
/// the points its moves reach, the moves by kind, its lines (the waits for
/// an input to rise: the line handshake of the writer's programs), its
/// gated lines (an output high while it moves: the master's board gate,
/// programs::PathOf) and its tools; and what a scan job's planning reads
/// again (its import's memory, jobs::EstimateProgramImport): the bytes of
/// its folder's files extracted (`extracted_bytes`) and the steps of its run
/// (`steps`).
/// About how long the application's movels take on a controller (s): each
/// movel's length (its chord, or its turn at tvel/rvel when longer) at its
/// tvel, and per run (rest to rest: a waitEndMove, a wait, blend off, a
/// movej) tvel/a for the ramps, a = accel_mm_per_s2 × the mdesc's smaller of
/// accel and decel. The movejs are not counted (their speed is the arm's).
/// What a scan job's memory estimate counts its executed setpoints from
/// (docs/programs.md). Never throws.
double LinearMotionSeconds(const programs::Val3ReadApplication& app,
                           double accel_mm_per_s2 = 1000.0);

nlohmann::json ApplicationSummary(
    const programs::Val3ReadApplication& app,
    const std::map<std::string, std::string>& files, const std::string& folder);

/// Whether the two arms move together point by point
/// (programs::ComparePaths): {"ok": true}, or {"ok": false, "point": k,
/// "reason": …} naming the first point where they do not.
nlohmann::json PairAgreement(const ProgramPair& pair);

}  // namespace utcell::api
