// utcell-server: see shared/API.md ("The server process") and README.md.
#include <unistd.h>

#include <csignal>
#include <cstdlib>
#include <iostream>
#include <string>

#include "server/app.h"

namespace {

// Planning a large scan allocates about 3 kB per point (a 349 k-point tube
// scan peaks near 1 GB); touched 4 kB page by 4 kB page, on some virtual
// machines that first touch costs more than the planning itself (15 µs a
// page measured on the CI machine, against 0.4 µs per 4 kB with transparent
// huge pages). glibc only backs malloc with huge pages when its
// glibc.malloc.hugetlb tunable is set in the environment at start-up, so the
// server sets it and re-executes itself once, the same process (pid) and
// arguments. UTCELL_MALLOC_HUGE_PAGES=0 turns this off; a tunable already
// set is respected. With transparent huge pages disabled in the kernel the
// setting does nothing.
void UseHugePagesForMalloc(char** argv) {
  const char* opt_out = std::getenv("UTCELL_MALLOC_HUGE_PAGES");
  if (opt_out != nullptr && std::string(opt_out) == "0") return;
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  const std::string current = tunables != nullptr ? tunables : "";
  if (current.find("glibc.malloc.hugetlb") != std::string::npos) return;
  const std::string value =
      (current.empty() ? "" : current + ":") + "glibc.malloc.hugetlb=1";
  if (setenv("GLIBC_TUNABLES", value.c_str(), 1) != 0) return;
  execv("/proc/self/exe", argv);
  // No /proc (or exec refused): run on with the default allocator.
  unsetenv("GLIBC_TUNABLES");
  if (!current.empty()) setenv("GLIBC_TUNABLES", current.c_str(), 1);
}

}  // namespace

int main(int argc, char** argv) {
  UseHugePagesForMalloc(argv);
  std::string error;
  bool help = false;
  auto config = utcell::server::ParseCommandLine(argc, argv, error, help);
  if (!config) {
    (help ? std::cout : std::cerr) << error << (help ? "" : "\n");
    return help ? 0 : 2;
  }
  // Block the stop signals in every thread; the main thread waits for them
  // below.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  std::signal(SIGPIPE, SIG_IGN);

  try {
    utcell::server::App app(*config);
    std::cerr << app.recovery_summary() << "\n";
    auto endpoint = app.Start();
    std::cout << "listening on " << utcell::server::EndpointUrl(endpoint)
              << std::endl;
    int received = 0;
    sigwait(&signals, &received);
    std::cerr << "signal " << received << ": stopping\n";
    app.Stop();
  } catch (const std::exception& e) {
    std::cerr << "utcell-server: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
