#include "api/program_import_routes.h"

#include <gtest/gtest.h>

#include <string>

#include "storage/job_repository.h"
#include "tests/api/api_test_support.h"
#include "tests/api/val3_zip_support.h"

namespace utcell::api {
namespace {

using testing::Body;
using testing::MakeZip;
using testing::TestApi;
using testing::With;
using testing::WriterPair;

std::int64_t StoredPrograms(TestApi& api) {
  return api.db.QueryInt64("SELECT COUNT(*) FROM programs");
}

TEST(ProgramImportRoutes, UploadsTheExportLayoutListsGetsAndDeletes) {
  TestApi api;
  const std::string zip = MakeZip(WriterPair());
  const Response r = api.Call("POST", "/api/v1/programs?name=box%20wall", zip,
                              "application/zip");
  ASSERT_EQ(r.status, 201) << r.body;
  const auto body = Body(r);
  const std::string id = body["id"];
  EXPECT_EQ(r.Header("Location"), "/api/v1/programs/" + id);
  EXPECT_EQ(body["name"], "box wall");
  EXPECT_EQ(body["zip_bytes"], zip.size());
  EXPECT_EQ(body["checksum"].get<std::string>().size(), 5u + 16u);
  for (const char* role : {"master", "slave"}) {
    const auto& robot = body["robots"][role];
    EXPECT_EQ(robot["application"], role);
    EXPECT_EQ(robot["points"], 14);
    EXPECT_EQ(robot["targets"], 14);
    EXPECT_EQ(robot["moves"]["movel"], 14);
    EXPECT_EQ(robot["moves"]["movej"], 1);
    EXPECT_EQ(robot["lines"], 3);
    EXPECT_EQ(robot["files"].size(), 5u);
    EXPECT_DOUBLE_EQ(robot["tools"]["tProbe"]["z_mm"].get<double>(), 650);
    EXPECT_EQ(robot["gated_lines"], std::string(role) == "master" ? 3 : 0);
  }
  EXPECT_EQ(body["agreement"], (nlohmann::json{{"ok", true}}));
  const Response list = api.Call("GET", "/api/v1/programs");
  ASSERT_EQ(list.status, 200);
  ASSERT_EQ(Body(list)["items"].size(), 1u);
  EXPECT_EQ(Body(list)["items"][0]["id"], id);
  const Response got = api.Call("GET", "/api/v1/programs/" + id);
  ASSERT_EQ(got.status, 200);
  EXPECT_EQ(Body(got), body);
  // The same zip again: another resource with the same checksum.
  const Response again =
      api.Call("POST", "/api/v1/programs", zip, "application/zip");
  ASSERT_EQ(again.status, 201);
  EXPECT_EQ(Body(again)["checksum"], body["checksum"]);
  EXPECT_EQ(Body(again)["name"], "master");
  EXPECT_EQ(api.Call("DELETE", "/api/v1/programs/" + id).status, 204);
  EXPECT_EQ(api.Call("GET", "/api/v1/programs/" + id).status, 404);
  EXPECT_EQ(api.Call("DELETE", "/api/v1/programs/" + id).status, 404);
  EXPECT_EQ(StoredPrograms(api), 1);
}

// Programs whose arms do not move together are stored (they read), and
// say where they part.
TEST(ProgramImportRoutes, TheAgreementNamesTheFirstPointWhereTheArmsPart) {
  TestApi api;
  std::vector<int> lines = testing::kWriterLines;
  lines[7] = -1;  // the slave's second line starts a point later
  testing::ZipEntries e = testing::WriterApplication("master");
  for (auto& f : testing::WriterApplication("slave", lines))
    e.push_back(std::move(f));
  const Response r =
      api.Call("POST", "/api/v1/programs", MakeZip(e), "application/zip");
  ASSERT_EQ(r.status, 201) << r.body;
  const auto body = Body(r);
  const auto& a = body["agreement"];
  EXPECT_EQ(a["ok"], false);
  EXPECT_EQ(a["point"], 8);
  EXPECT_NE(a["reason"].get<std::string>().find("slave/scan.pgx:"),
            std::string::npos)
      << a;
}

TEST(ProgramImportRoutes, DeleteIsRefusedWhileAQueuedJobUsesThem) {
  TestApi api;
  const Response r = api.Call("POST", "/api/v1/programs", MakeZip(WriterPair()),
                              "application/zip");
  ASSERT_EQ(r.status, 201);
  const std::string id = Body(r)["id"];
  storage::JobRepository jobs(api.db);
  const auto job = jobs.Insert(
      {.mode = "through_transmission",
       .request_json =
           R"({"motion":{"type":"val3","program_id":")" + id + R"("}})"});
  const Response d = api.Call("DELETE", "/api/v1/programs/" + id);
  EXPECT_EQ(d.status, 409);
  EXPECT_NE(Body(d)["detail"].get<std::string>().find("queued or running"),
            std::string::npos);
  jobs.SetState(job.id, storage::JobState::kCancelled);
  EXPECT_EQ(api.Call("DELETE", "/api/v1/programs/" + id).status, 204);
}

struct Hostile {
  std::string what;
  std::string body;
  int status;
  std::string file;       // the problem's member `file` ("" none)
  int line = -1;          // the member `line` (-1 none)
  std::string construct;  // a part of the member `construct`
  std::string type = "application/zip";
};

TEST(ProgramImportRoutes,
     HostileUploadsAreRefusedNamingTheFileAndStoreNothing) {
  const testing::ZipEntries good = WriterPair();
  std::string dtx, scan;
  for (const auto& [name, data] : good) {
    if (name == "master/master.dtx") dtx = data;
    if (name == "master/scan.pgx") scan = data;
  }
  auto replace = [](std::string s, const std::string& from,
                    const std::string& to) {
    const std::size_t at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  };
  testing::ZipEntries many = good;
  for (int i = 0; i < 70; ++i)
    many.emplace_back("slave/x" + std::to_string(i) + ".txt", "x");
  const std::vector<Hostile> cases = {
      {"empty body", "", 400, ""},
      {"not a zip", "PK\x03\x04 not really a zip", 422, ""},
      {"JSON", "{}", 415, "", -1, "", "application/json"},
      {"dot-dot", MakeZip(With(good, "master/../../etc/passwd", "x")), 422,
       "master/../../etc/passwd"},
      {"absolute", MakeZip(With(good, "/master/x.pgx", "x")), 422,
       "/master/x.pgx"},
      {"backslash", MakeZip(With(good, "master\\x.pgx", "x")), 422,
       "master\\x.pgx"},
      {"outside the layout", MakeZip(With(good, "other/a.pgx", "x")), 422,
       "other/a.pgx"},
      {"nested", MakeZip(With(good, "master/sub/a.pgx", "x")), 422,
       "master/sub/a.pgx"},
      {"zip bomb", "", 413, "slave/zeros.bin"},  // its body: in the loop
      {"too many entries", MakeZip(many), 413, ""},
      {"no slave", MakeZip(testing::WriterApplication("master")), 422,
       "slave/"},
      {"missing data", MakeZip(With(good, "master/master.dtx", nullptr)), 422,
       "master/master.pjx", 11, "master.dtx"},
      {"missing program", MakeZip(With(good, "slave/scan.pgx", nullptr)), 422,
       "slave/slave.pjx", 8, "scan.pgx"},
      {"bad XML",
       MakeZip(With(good, "master/master.dtx",
                    replace(dtx, "</Datas>", "</Data>").c_str())),
       422, "master/master.dtx", -1, "</Data>"},
      {"unknown statement",
       MakeZip(With(good, "master/scan.pgx",
                    replace(scan, "  waitEndMove()\n  for",
                            "  waitEndMove()\n  taskCreate \"x\", 10, "
                            "run()\n  for")
                        .c_str())),
       422, "master/scan.pgx", -1, "taskCreate"},
      {"huge array",
       MakeZip(With(good, "master/master.dtx",
                    replace(dtx, "type=\"pointRx\" size=\"14\"",
                            "type=\"pointRx\" size=\"900000000000\"")
                        .c_str())),
       422, "master/master.dtx", -1, "size"},
  };
  TestApi api;
  for (Hostile c : cases) {
    if (c.what == "zip bomb") {
      testing::ZipEntries bomb = good;
      bomb.emplace_back("slave/zeros.bin", std::string(8u << 20, '\0'));
      c.body = MakeZip(bomb);
    }
    const Response r = api.Call("POST", "/api/v1/programs", c.body, c.type);
    EXPECT_EQ(r.status, c.status) << c.what << ": " << r.body;
    EXPECT_EQ(r.content_type, "application/problem+json") << c.what;
    const auto p = Body(r);
    if (!c.file.empty()) {
      EXPECT_EQ(p.value("file", ""), c.file) << c.what << ": " << r.body;
      EXPECT_NE(p["detail"].get<std::string>().find(c.file), std::string::npos)
          << c.what << ": " << r.body;
    }
    if (c.line >= 0) {
      EXPECT_EQ(p.value("line", -1), c.line) << c.what;
    }
    if (c.line == -1 && !c.construct.empty()) {
      EXPECT_GT(p.value("line", 0), 0) << c.what << ": " << r.body;
    }
    if (!c.construct.empty()) {
      EXPECT_NE(p.value("construct", "").find(c.construct), std::string::npos)
          << c.what << ": " << r.body;
    }
    if (r.status == 422 && c.what != "not a zip") {
      ASSERT_TRUE(p.contains("errors")) << r.body;
      EXPECT_EQ(p["errors"][0]["pointer"], "/body");
    }
  }
  EXPECT_EQ(StoredPrograms(api), 0);
}

}  // namespace
}  // namespace utcell::api
