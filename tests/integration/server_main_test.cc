// The server's start-up in main(): malloc backed by transparent huge pages via
// glibc's tunable, set by the server re-executing itself once.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>

#include "server_process.h"

namespace utcell::testing {
namespace {

// GLIBC_TUNABLES of a running process, nullopt when unset.
std::optional<std::string> TunablesOf(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/environ",
                   std::ios::binary);
  std::stringstream all;
  all << in.rdbuf();
  std::string entry;
  while (std::getline(all, entry, '\0')) {
    if (entry.rfind("GLIBC_TUNABLES=", 0) == 0) return entry.substr(15);
  }
  return std::nullopt;
}

// Sets (or unsets, with nullptr) an environment variable for one scope; the
// server started in it inherits it.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    if (value != nullptr) {
      setenv(name, value, 1);
    } else {
      unsetenv(name);
    }
  }
  ~ScopedEnv() {
    if (old_) {
      setenv(name_.c_str(), old_->c_str(), 1);
    } else {
      unsetenv(name_.c_str());
    }
  }

 private:
  std::string name_;
  std::optional<std::string> old_;
};

TEST(ServerMain, ReexecutesOnceWithHugePageMallocAndKeepsItsPid) {
  ScopedEnv tunables("GLIBC_TUNABLES", nullptr);
  ScopedEnv opt_out("UTCELL_MALLOC_HUGE_PAGES", nullptr);
  TempDir dir;
  ServerProcess server(dir.path() / "a.db");
  // The pid forked by the test is the one listening (exec keeps it).
  EXPECT_EQ(TunablesOf(server.pid()), "glibc.malloc.hugetlb=1");
  EXPECT_EQ(server.Terminate(), 0);
}

TEST(ServerMain, RespectsAHugePageChoiceAlreadyMade) {
  ScopedEnv opt_out("UTCELL_MALLOC_HUGE_PAGES", nullptr);
  ScopedEnv tunables("GLIBC_TUNABLES", "glibc.malloc.hugetlb=0");
  TempDir dir;
  ServerProcess server(dir.path() / "b.db");
  EXPECT_EQ(TunablesOf(server.pid()), "glibc.malloc.hugetlb=0");
}

TEST(ServerMain, OptOutLeavesTheAllocatorAlone) {
  ScopedEnv tunables("GLIBC_TUNABLES", nullptr);
  ScopedEnv opt_out("UTCELL_MALLOC_HUGE_PAGES", "0");
  TempDir dir;
  ServerProcess server(dir.path() / "d.db");
  EXPECT_EQ(TunablesOf(server.pid()), std::nullopt);
}

}  // namespace
}  // namespace utcell::testing
