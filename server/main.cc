// utcell-server: see shared/API.md ("The server process") and README.md.
#include <csignal>
#include <iostream>
#include <string>

#include "server/app.h"

int main(int argc, char** argv) {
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
