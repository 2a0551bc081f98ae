#include "server/config.h"

#include <gtest/gtest.h>

namespace utcell::server {
namespace {

std::optional<Config> Parse(std::vector<std::string> args,
                            std::string* error = nullptr) {
  std::vector<const char*> argv = {"utcell-server"};
  for (auto& a : args) argv.push_back(a.c_str());
  std::string e;
  bool help = false;
  auto c =
      ParseCommandLine(static_cast<int>(argv.size()), argv.data(), e, help);
  if (error) *error = e;
  return c;
}

TEST(Config, DefaultsMatchTheApiContract) {
  auto c = Parse({});
  ASSERT_TRUE(c);
  EXPECT_EQ(c->bind, "127.0.0.1");
  EXPECT_EQ(c->port, 8080);
  EXPECT_EQ(c->db_path, "var/utcell.db");
  EXPECT_TRUE(c->tokens.empty());
}

TEST(Config, ParsesOptionsInBothSpellings) {
  auto c = Parse({"--port", "0", "--db=/tmp/x.db", "--workers", "3", "--token",
                  "abcdefgh1", "--token=ijklmnop2", "--diagnostics"});
  ASSERT_TRUE(c);
  EXPECT_EQ(c->port, 0);
  EXPECT_EQ(c->db_path, "/tmp/x.db");
  EXPECT_EQ(c->workers, 3);
  EXPECT_EQ(c->tokens, (std::vector<std::string>{"abcdefgh1", "ijklmnop2"}));
  EXPECT_TRUE(c->diagnostics);
}

TEST(Config, RejectsBadValuesNamingTheOption) {
  std::string e;
  EXPECT_FALSE(Parse({"--port", "70000"}, &e));
  EXPECT_NE(e.find("--port"), std::string::npos);
  EXPECT_FALSE(Parse({"--workers", "0"}, &e));
  EXPECT_FALSE(Parse({"--port"}, &e));
  EXPECT_NE(e.find("needs a value"), std::string::npos);
  EXPECT_FALSE(Parse({"--frobnicate"}, &e));
  EXPECT_NE(e.find("unknown option"), std::string::npos);
}

TEST(Config, DatabaseQuotaInBytes) {
  EXPECT_EQ(Parse({})->max_db_bytes, 0u);
  EXPECT_EQ(Parse({"--max-db-bytes", "8388608"})->max_db_bytes, 8388608u);
  EXPECT_EQ(Parse({"--max-db-bytes=0"})->max_db_bytes, 0u);
  std::string e;
  // Below 1 MiB not even the schema and a job fit; above 1 TiB is a typo.
  EXPECT_FALSE(Parse({"--max-db-bytes", "1000"}, &e));
  EXPECT_NE(e.find("--max-db-bytes"), std::string::npos);
  EXPECT_FALSE(Parse({"--max-db-bytes", "2000000000000"}, &e));
  EXPECT_FALSE(Parse({"--max-db-bytes", "-5"}, &e));
  EXPECT_FALSE(Parse({"--max-db-bytes", "8M"}, &e));
  EXPECT_NE(Usage().find("--max-db-bytes"), std::string::npos);
}

// --help states the bounds the parser applies and what the quota covers.
TEST(Config, HelpGivesTheDatabaseQuotasBoundsAndScope) {
  const std::string usage = Usage();
  const std::size_t begin = usage.find("--max-db-bytes");
  const std::size_t end = usage.find("--max-job-memory-bytes");
  ASSERT_LT(begin, end);
  const std::string entry = usage.substr(begin, end - begin);
  EXPECT_NE(entry.find("database file and its scan files together"),
            std::string::npos)
      << entry;
  EXPECT_NE(entry.find("WAL is not counted"), std::string::npos) << entry;
  EXPECT_NE(entry.find("1048576"), std::string::npos) << entry;
  EXPECT_NE(entry.find("1099511627776"), std::string::npos) << entry;
  EXPECT_TRUE(Parse({"--max-db-bytes", "1048576"}));
  EXPECT_FALSE(Parse({"--max-db-bytes", "1048575"}));
  EXPECT_TRUE(Parse({"--max-db-bytes", "1099511627776"}));
  EXPECT_FALSE(Parse({"--max-db-bytes", "1099511627777"}));
}

TEST(Config, JobMemoryLimitDefaultsToHalfTheMachine) {
  const std::uint64_t half = DefaultJobMemoryBytes();
  EXPECT_GT(half, std::uint64_t{64} << 20);  // Linux reports its memory
  EXPECT_EQ(Parse({})->max_job_memory_bytes, half);
  EXPECT_EQ(
      Parse({"--max-job-memory-bytes", "1073741824"})->max_job_memory_bytes,
      1073741824u);
  EXPECT_EQ(Parse({"--max-job-memory-bytes=0"})->max_job_memory_bytes, 0u);
  std::string e;
  EXPECT_FALSE(Parse({"--max-job-memory-bytes", "-1"}, &e));
  EXPECT_NE(e.find("--max-job-memory-bytes"), std::string::npos);
  EXPECT_FALSE(Parse({"--max-job-memory-bytes", "4G"}, &e));
  EXPECT_NE(Usage().find("--max-job-memory-bytes"), std::string::npos);
}

TEST(Config, ShortTokensAreRefusedWithoutEchoingThem) {
  std::string e;
  EXPECT_FALSE(Parse({"--token", "abc"}, &e));
  EXPECT_EQ(e.find("abc"), std::string::npos);
}

TEST(Config, NonLoopbackBindNeedsATokenOrOverride) {
  std::string e;
  EXPECT_FALSE(Parse({"--bind", "0.0.0.0"}, &e));
  EXPECT_NE(e.find("--allow-insecure-bind"), std::string::npos);
  EXPECT_TRUE(Parse({"--bind", "0.0.0.0", "--token", "abcdefgh1"}));
  EXPECT_TRUE(Parse({"--bind", "0.0.0.0", "--allow-insecure-bind"}));
  EXPECT_TRUE(Parse({"--bind", "::1"}));
}

TEST(Config, HelpIsNotAnError) {
  std::vector<const char*> argv = {"utcell-server", "--help"};
  std::string text;
  bool help = false;
  EXPECT_FALSE(ParseCommandLine(2, argv.data(), text, help));
  EXPECT_TRUE(help);
  EXPECT_NE(text.find("--bind"), std::string::npos);
}

TEST(IsLoopback, Addresses) {
  EXPECT_TRUE(IsLoopback("127.0.0.1"));
  EXPECT_TRUE(IsLoopback("127.1.2.3"));
  EXPECT_TRUE(IsLoopback("::1"));
  EXPECT_TRUE(IsLoopback("localhost"));
  EXPECT_FALSE(IsLoopback("0.0.0.0"));
  EXPECT_FALSE(IsLoopback("10.0.0.1"));
  EXPECT_FALSE(IsLoopback("not-an-address"));
}

}  // namespace
}  // namespace utcell::server
