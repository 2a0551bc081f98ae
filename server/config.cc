#include "server/config.h"

#include <unistd.h>

#include <boost/asio/ip/address.hpp>
#include <charconv>
#include <functional>
#include <map>

namespace utcell::server {

std::string Usage() {
  return R"(usage: utcell-server [options]
  --bind ADDR             address to listen on (default 127.0.0.1)
  --port N                TCP port, 0 for any free port (default 8080)
  --db PATH               SQLite database file (default var/utcell.db)
  --workers N             job worker threads (default 1)
  --io-threads N          socket threads (default 2)
  --handler-threads N     request handler threads (default 2)
  --token TOKEN           API bearer token; repeat for several. With tokens set every
                          non-GET request needs "Authorization: Bearer TOKEN"
  --auth-reads            require the token for GET requests too
  --allow-insecure-bind   allow a non-loopback --bind without --token
  --max-body-bytes N      request body limit (default 67108864)
  --max-queued-jobs N     queued jobs before POST /jobs answers 503 (default 64)
  --max-db-bytes N        quota on the database file and its scan files together
                          (the WAL is not counted): a scan whose estimate does not
                          fit is refused (507), a write beyond it fails with "disk
                          full"; N from 1048576 (1 MiB) to 1099511627776 (1 TiB),
                          or 0 for none (default 0)
  --max-job-memory-bytes N  refuse (422) a job whose estimated peak memory exceeds N;
                          0 for no limit (default: half the machine's memory)
  --header-timeout-ms N   time allowed to send the request header (default 10000)
  --body-timeout-ms N     time allowed to send the request body (default 60000)
  --idle-timeout-ms N     keep-alive idle time (default 30000)
  --sse-heartbeat-ms N    heartbeat comment interval of event streams (default 15000)
  --diagnostics           accept "mode": "diagnostic" jobs (queue self-test)
  --scan-compression C    A-scan sample blocks stored as bitpack|zstd|none
                          (default bitpack)
  --help                  this text
)";
}

std::uint64_t DefaultJobMemoryBytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES);
  const long page = ::sysconf(_SC_PAGESIZE);
  if (pages <= 0 || page <= 0) return 0;
  return static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(page) /
         2;
}

bool IsLoopback(const std::string& address) {
  if (address == "localhost") return true;
  boost::system::error_code ec;
  auto parsed = boost::asio::ip::make_address(address, ec);
  return !ec && parsed.is_loopback();
}

namespace {
template <typename T>
bool ParseNumber(const std::string& s, T& out, T min, T max) {
  T value{};
  auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (ec != std::errc() || ptr != s.data() + s.size()) return false;
  if (value < min || value > max) return false;
  out = value;
  return true;
}
}  // namespace

namespace {

using Setter = std::function<bool(const std::string&)>;

// Every option of the command line: those that take a value, each with the
// setter that checks and stores it in the Config, and the flags.
struct OptionTable {
  std::map<std::string, Setter> with_value;
  std::map<std::string, bool*> flags;
};

// The options that set `c`'s members; `c` must outlive the table.
OptionTable Options(Config& c) {
  auto ms = [](std::chrono::milliseconds& field) {
    return Setter([&field](const std::string& v) {
      long long n = 0;
      if (!ParseNumber<long long>(v, n, 1, 86'400'000)) return false;
      field = std::chrono::milliseconds(n);
      return true;
    });
  };
  auto size = [](size_t& field, size_t min, size_t max) {
    return Setter([&field, min, max](const std::string& v) {
      return ParseNumber<size_t>(v, field, min, max);
    });
  };
  auto integer = [](int& field, int min, int max) {
    return Setter([&field, min, max](const std::string& v) {
      return ParseNumber<int>(v, field, min, max);
    });
  };
  OptionTable t;
  t.with_value = {
      {"--bind",
       [&](const std::string& v) {
         c.bind = v;
         return !v.empty();
       }},
      {"--port",
       [&](const std::string& v) {
         return ParseNumber<uint16_t>(v, c.port, 0, 65535);
       }},
      {"--db",
       [&](const std::string& v) {
         c.db_path = v;
         return !v.empty();
       }},
      {"--workers", integer(c.workers, 1, 64)},
      {"--io-threads", integer(c.io_threads, 1, 64)},
      {"--handler-threads", integer(c.handler_threads, 1, 64)},
      {"--token",
       [&](const std::string& v) {
         if (v.size() < 8) return false;
         c.tokens.push_back(v);
         return true;
       }},
      {"--max-body-bytes", size(c.max_body_bytes, 1024, size_t{4} << 30)},
      {"--max-queued-jobs", size(c.max_queued_jobs, 1, 1'000'000)},
      // At least 1 MiB: below that not even the schema and one job fit.
      {"--max-db-bytes",
       [&](const std::string& v) {
         if (v == "0") {
           c.max_db_bytes = 0;
           return true;
         }
         return ParseNumber<std::uint64_t>(v, c.max_db_bytes, 1u << 20,
                                           std::uint64_t{1} << 40);
       }},
      {"--max-job-memory-bytes",
       [&](const std::string& v) {
         return ParseNumber<std::uint64_t>(v, c.max_job_memory_bytes, 0,
                                           std::uint64_t{1} << 50);
       }},
      {"--header-timeout-ms", ms(c.header_timeout)},
      {"--body-timeout-ms", ms(c.body_timeout)},
      {"--idle-timeout-ms", ms(c.idle_timeout)},
      {"--sse-heartbeat-ms", ms(c.sse_heartbeat)},
      {"--scan-compression",
       [&](const std::string& v) {
         c.scan_compression = v;
         return v == "none" || v == "zstd" || v == "bitpack";
       }},
  };
  t.flags = {
      {"--auth-reads", &c.auth_reads},
      {"--allow-insecure-bind", &c.allow_insecure_bind},
      {"--diagnostics", &c.diagnostics},
  };
  return t;
}

}  // namespace

std::optional<Config> ParseCommandLine(int argc, const char* const* argv,
                                       std::string& error, bool& help) {
  Config c;
  help = false;
  const OptionTable options = Options(c);
  const auto& with_value = options.with_value;
  const auto& flags = options.flags;
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i];
    std::string value;
    bool has_inline = false;
    if (auto eq = arg.find('=');
        arg.starts_with("--") && eq != std::string::npos) {
      value = arg.substr(eq + 1);
      arg = arg.substr(0, eq);
      has_inline = true;
    }
    if (arg == "--help" || arg == "-h") {
      help = true;
      error = Usage();
      return std::nullopt;
    }
    if (auto f = flags.find(arg); f != flags.end()) {
      *f->second = true;
      continue;
    }
    auto s = with_value.find(arg);
    if (s == with_value.end()) {
      error = "unknown option '" + arg + "'\n" + Usage();
      return std::nullopt;
    }
    if (!has_inline) {
      if (i + 1 >= argc) {
        error = "option " + arg + " needs a value";
        return std::nullopt;
      }
      value = argv[++i];
    }
    if (!s->second(value)) {
      error = "invalid value '" +
              (arg == "--token" ? std::string("***") : value) + "' for " + arg +
              (arg == "--token" ? " (tokens have at least 8 characters)" : "");
      return std::nullopt;
    }
  }
  if (!c.tokens.empty() || c.allow_insecure_bind || IsLoopback(c.bind)) {
    return c;
  }
  error = "refusing to bind to non-loopback address " + c.bind +
          " without --token (pass --allow-insecure-bind to override)";
  return std::nullopt;
}

}  // namespace utcell::server
