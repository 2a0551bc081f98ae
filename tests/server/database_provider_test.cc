#include "server/database_provider.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "storage/migrations.h"

namespace utcell::server {
namespace {

std::string TempDb() {
  return (std::filesystem::temp_directory_path() /
          ("provider-" + std::to_string(std::random_device()()) + ".db"))
      .string();
}

TEST(DatabaseProvider, MigratesOnOpenAndGivesEachThreadItsOwnConnection) {
  std::string path = TempDb();
  DatabaseProvider provider(path);
  storage::Database& mine = provider.ThisThread();
  EXPECT_EQ(mine.UserVersion(), storage::LatestSchemaVersion());
  EXPECT_EQ(&mine, &provider.ThisThread());
  storage::Database* other = nullptr;
  std::thread([&] { other = &provider.ThisThread(); }).join();
  EXPECT_NE(other, &mine);
  std::filesystem::remove(path);
}

TEST(DatabaseProvider, TwoProvidersOnOneThreadAreSeparate) {
  std::string a = TempDb(), b = TempDb();
  DatabaseProvider pa(a), pb(b);
  EXPECT_NE(pa.ThisThread().filename(), pb.ThisThread().filename());
  std::filesystem::remove(a);
  std::filesystem::remove(b);
}

TEST(DatabaseProvider, RefusesANonDatabaseFile) {
  std::string path = TempDb();
  { std::ofstream(path) << "this is not an SQLite file, just some text"; }
  EXPECT_THROW(DatabaseProvider{path}, storage::Error);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace utcell::server
