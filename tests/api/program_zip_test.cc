#include "api/program_zip.h"

#include <gtest/gtest.h>

#include <string>

#include "api/problem.h"
#include "tests/api/val3_zip_support.h"

namespace utcell::api {
namespace {

using testing::MakeZip;
using testing::WriterPair;

int StatusOf(const std::string& zip, const ProgramZipLimits& limits = {}) {
  try {
    ExtractProgramZip(zip, limits);
    return 200;
  } catch (const ApiError& e) {
    return e.status();
  }
}

TEST(ProgramZip, ExtractsTheLayoutWithItsDirectories) {
  testing::ZipEntries e = WriterPair();
  e.emplace_back("master/", "");
  const auto files = ExtractProgramZip(MakeZip(e));
  EXPECT_EQ(files.size(), 10u);
  ASSERT_TRUE(files.contains("slave/slave.dtx"));
  EXPECT_NE(files.at("slave/slave.dtx").find("pScan"), std::string::npos);
  const ProgramPair pair = ReadProgramPair(files);
  EXPECT_EQ(pair.master.name, "master");
  EXPECT_EQ(pair.slave.data.points.at("pScan").points.size(), 14u);
  const auto summary = ApplicationSummary(pair.slave, files, "slave");
  EXPECT_EQ(summary["lines"], 3);
  EXPECT_EQ(summary["input_waits"], 6);
}

TEST(ProgramZip, RefusesPathsOutsideTheLayout) {
  for (const char* path :
       {"../master/x.pgx", "master/../x.pgx", "/master/x.pgx", "C:/x.pgx",
        "master\\x.pgx", "master/./x.pgx", "x.pgx", "master/a/b.pgx",
        "master/\x01.pgx", "slave//x.pgx"}) {
    testing::ZipEntries e = WriterPair();
    e.emplace_back(path, "x");
    EXPECT_EQ(StatusOf(MakeZip(e)), 422) << path;
  }
}

TEST(ProgramZip, ChecksSizesAndRatiosBeforeExtracting) {
  testing::ZipEntries e = WriterPair();
  e.emplace_back("slave/big.txt", std::string(3u << 20, 'a'));
  const std::string zip = MakeZip(e);
  EXPECT_EQ(StatusOf(zip), 413);  // 3 MiB of one letter: ratio in the 1000s
  EXPECT_EQ(StatusOf(zip, {.max_ratio = 1e9}), 200);
  EXPECT_EQ(StatusOf(zip, {.max_entry_bytes = 1u << 20, .max_ratio = 1e9}),
            413);
  EXPECT_EQ(StatusOf(zip, {.max_total_bytes = 2u << 20, .max_ratio = 1e9}),
            413);
  EXPECT_EQ(StatusOf(zip, {.max_entries = 10, .max_ratio = 1e9}), 413);
  try {
    ExtractProgramZip(zip);
    ADD_FAILURE();
  } catch (const ApiError& e) {
    EXPECT_EQ(e.members().value("file", ""), "slave/big.txt");
  }
}

TEST(ProgramZip, RefusesWhatIsNotAZip) {
  EXPECT_EQ(StatusOf(""), 400);
  EXPECT_EQ(StatusOf("hello"), 422);
  std::string zip = MakeZip(WriterPair());
  EXPECT_EQ(StatusOf(zip.substr(0, zip.size() / 2)), 422);
  // A damaged member: its data changed (the CRC no longer matches).
  std::string damaged = zip;
  damaged[200] = static_cast<char>(damaged[200] ^ 0x55);
  EXPECT_EQ(StatusOf(damaged), 422);
}

TEST(ProgramZip, NamesTheReadersRefusalAtBody) {
  testing::ZipEntries e =
      testing::With(WriterPair(), "slave/stop.pgx", "<Programs/>");
  try {
    ReadProgramPair(ExtractProgramZip(MakeZip(e)));
    ADD_FAILURE();
  } catch (const ApiError& err) {
    EXPECT_EQ(err.status(), 422);
    ASSERT_EQ(err.errors().size(), 1u);
    EXPECT_EQ(err.errors()[0].pointer, "/body");
    EXPECT_EQ(err.members().value("file", ""), "slave/stop.pgx");
    EXPECT_EQ(err.members().value("line", 0), 1);
  }
}

}  // namespace
}  // namespace utcell::api
