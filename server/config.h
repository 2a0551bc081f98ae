#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace utcell::server {

/// Half the machine's physical memory (bytes), the default limit of a job's
/// estimated peak memory; 0 when the system does not say. Never throws.
std::uint64_t DefaultJobMemoryBytes();

/// The server's command line (shared/API.md): everything that can be set at
/// start-up.
struct Config {
  std::string bind = "127.0.0.1";
  uint16_t port = 8080;
  std::string db_path = "var/utcell.db";
  int workers = 1;          ///< job worker threads
  int io_threads = 2;       ///< threads running the sockets
  int handler_threads = 2;  ///< threads running request handlers
  std::vector<std::string> tokens;
  bool auth_reads = false;           ///< tokens also required for GET
  bool allow_insecure_bind = false;  ///< non-loopback bind without a token
  bool diagnostics = false;          ///< accept "mode": "diagnostic" jobs
  /// A-scan sample blocks: "none" or "zstd" (see the scan storage note in
  /// README.md for the measurement behind the default).
  std::string scan_compression = "bitpack";
  size_t max_body_bytes = 64u << 20;
  size_t max_header_bytes = 16u << 10;
  size_t max_pipelined = 16;  ///< requests read ahead on one connection
  size_t max_connections = 1024;
  size_t max_queued_jobs = 64;
  /// Quota on the database file and its scan files together (bytes, 0 =
  /// none; else 1 MiB to 1 TiB): the database file's connections get PRAGMA
  /// max_page_count = what the scan files leave (server/database_provider.h
  /// ApplyQuota), so SQLite answers SQLITE_FULL instead of growing past it.
  /// The WAL beside it is not counted (it is reset at each checkpoint, a few
  /// MB at most).
  std::uint64_t max_db_bytes = 0;
  /// A job whose estimated peak memory exceeds this is refused at
  /// submission (422); 0 = none. Defaults to half the machine's physical
  /// memory (DefaultJobMemoryBytes).
  std::uint64_t max_job_memory_bytes = DefaultJobMemoryBytes();
  std::chrono::milliseconds header_timeout{10000};
  std::chrono::milliseconds body_timeout{60000};
  std::chrono::milliseconds idle_timeout{30000};
  std::chrono::milliseconds sse_heartbeat{15000};
  std::chrono::milliseconds shutdown_grace{10000};
};

/// Parses argv. Returns the config, or nullopt with `error` set (the message
/// names the option); `--help` sets `error` to the usage text and `help` to
/// true.
std::optional<Config> ParseCommandLine(int argc, const char* const* argv,
                                       std::string& error, bool& help);

/// The usage text.
std::string Usage();

/// True when `address` is a loopback address (127.0.0.0/8, ::1, "localhost").
bool IsLoopback(const std::string& address);

}  // namespace utcell::server
