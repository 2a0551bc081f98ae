// Access control on the real server: bearer tokens (several), reads behind
// them with --auth-reads, tokens kept out of the logs, and the refusal to
// bind a non-loopback address without a token.
#include <gtest/gtest.h>

#include <regex>

#include "server_process.h"

namespace utcell::testing {
namespace {

const std::string kTokenA = "alpha-token-0123456789abcdef";
const std::string kTokenB = "bravo-token-fedcba9876543210";

const char* kPlate = R"({"name": "plate", "material": "pmma",
  "shape": {"type": "plate", "length_mm": 300, "width_mm": 200,
            "thickness_mm": 10}})";

/// utcell-server with stdout and stderr both in one file (ServerProcess keeps
/// stdout in a pipe), so a test sees every byte the server prints.
class LoggedServer {
 public:
  LoggedServer(const std::filesystem::path& dir, std::vector<std::string> args)
      : log_(dir / "server.out") {
    // Emptied here, not in the child: the parent must not read an earlier
    // server's output.
    { std::ofstream truncate(log_, std::ios::trunc); }
    pid_ = fork();
    if (pid_ == 0) {
      int fd = ::open(log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd >= 0) {
        dup2(fd, STDOUT_FILENO);
        dup2(fd, STDERR_FILENO);
      }
      args.insert(args.begin(), UTCELL_SERVER_BINARY);
      args.push_back("--db");
      args.push_back((dir / "access.db").string());
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(argv[0], argv.data());
      _exit(127);
    }
    // Up to 30 s for the "listening on" line or the exit.
    const std::regex listening(R"(listening on http://[^:]+:(\d+))");
    for (int i = 0; i < 3000; ++i) {
      std::smatch m;
      const std::string out = Output();
      if (std::regex_search(out, m, listening)) {
        port_ = static_cast<unsigned short>(std::stoi(m[1]));
        return;
      }
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        exit_status_ = status;
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  ~LoggedServer() { Stop(); }

  /// SIGTERM and reap (SIGKILL after 10 s).
  void Stop() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGTERM);
    for (int i = 0; i < 1000; ++i) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        exit_status_ = status;
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ::kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }
  bool listening() const { return port_ != 0; }
  unsigned short port() const { return port_; }
  /// The exit status (waitpid's) once the process ended.
  std::optional<int> exit_status() const { return exit_status_; }
  std::string Output() const {
    std::ifstream in(log_);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }

 private:
  std::filesystem::path log_;
  pid_t pid_ = -1;
  unsigned short port_ = 0;
  std::optional<int> exit_status_;
};

std::map<std::string, std::string> Bearer(const std::string& token) {
  return {{"Authorization", "Bearer " + token}};
}

/// A 401 as the contract says: problem+json and a Bearer challenge.
void ExpectUnauthorized(const HttpResult& r, const std::string& what) {
  EXPECT_EQ(r.status, 401) << what << ": " << r.body;
  EXPECT_EQ(r.Header("www-authenticate").rfind("Bearer", 0), 0u)
      << what << ": '" << r.Header("www-authenticate") << "'";
  EXPECT_EQ(r.Header("content-type"), "application/problem+json") << what;
}

TEST(Access, EveryNonGetRequestNeedsOneOfTheTokens) {
  TempDir dir;
  LoggedServer server(dir.path(), {"--bind", "127.0.0.1", "--port", "0",
                                   "--token", kTokenA, "--token", kTokenB});
  ASSERT_TRUE(server.listening()) << server.Output();
  HttpClient client(server.port());

  // No header, another scheme, an empty bearer, a wrong token, a token of the
  // right length differing in one byte (first, middle, last), a prefix and an
  // extension of a valid one, the two tokens glued together.
  std::string one_off_first = kTokenA, one_off_middle = kTokenA,
              one_off_last = kTokenB;
  one_off_first[0] ^= 1;
  one_off_middle[kTokenA.size() / 2] ^= 1;
  one_off_last.back() ^= 1;
  const std::vector<std::pair<std::string, std::map<std::string, std::string>>>
      refused = {
          {"no Authorization", {}},
          {"Basic scheme", {{"Authorization", "Basic " + kTokenA}}},
          {"empty bearer", {{"Authorization", "Bearer "}}},
          {"bearer without space", {{"Authorization", "Bearer" + kTokenA}}},
          {"wrong token", Bearer("not-the-token-at-all")},
          {"equal length, first byte", Bearer(one_off_first)},
          {"equal length, middle byte", Bearer(one_off_middle)},
          {"equal length, last byte", Bearer(one_off_last)},
          {"prefix", Bearer(kTokenA.substr(0, kTokenA.size() - 1))},
          {"extension", Bearer(kTokenA + "x")},
          {"both glued", Bearer(kTokenA + kTokenB)},
          // (A trailing space is not a case: HTTP strips it from the field.)
          {"two spaces before the token", Bearer(" " + kTokenA)},
          {"token with its case changed", Bearer("ALPHA" + kTokenA.substr(5))},
      };
  for (const auto& [what, headers] : refused) {
    ExpectUnauthorized(client.Request("POST", "/api/v1/parts", kPlate,
                                      "application/json", headers),
                       what);
  }
  // Every method that writes.
  ExpectUnauthorized(client.Request("DELETE", "/api/v1/parts/p_nothing"),
                     "DELETE");
  ExpectUnauthorized(client.Request("POST", "/api/v1/jobs", "{}"), "POST job");
  ExpectUnauthorized(client.Request("POST", "/api/v1/jobs/j_x/cancel"),
                     "cancel");
  ExpectUnauthorized(client.Request("PUT", "/api/v1/parts/p_x", kPlate), "PUT");
  // Nothing was stored by the refused requests.
  EXPECT_EQ(client.Get("/api/v1/parts").Json()["items"].size(), 0u);

  // Both tokens work, the scheme name in any case (RFC 9110: case-insensitive).
  auto a = client.Request("POST", "/api/v1/parts", kPlate, "application/json",
                          Bearer(kTokenA));
  EXPECT_EQ(a.status, 201) << a.body;
  auto b = client.Request("POST", "/api/v1/parts", kPlate, "application/json",
                          {{"Authorization", "bearer " + kTokenB}});
  EXPECT_EQ(b.status, 201) << b.body;
  auto del = client.Request(
      "DELETE", "/api/v1/parts/" + b.Json()["id"].get<std::string>(), {},
      "application/json", Bearer(kTokenB));
  EXPECT_EQ(del.status, 204) << del.body;

  // Reads stay open without --auth-reads.
  EXPECT_EQ(client.Get("/api/v1/parts").status, 200);
  EXPECT_EQ(
      client.Get("/api/v1/parts/" + a.Json()["id"].get<std::string>()).status,
      200);
  EXPECT_EQ(client.Get("/healthz").status, 200);
  EXPECT_EQ(client.Get("/metrics").status, 200);
}

TEST(Access, AuthReadsPutsGetsBehindTheTokensButNotHealthz) {
  TempDir dir;
  LoggedServer server(dir.path(), {"--port", "0", "--token", kTokenA, "--token",
                                   kTokenB, "--auth-reads"});
  ASSERT_TRUE(server.listening()) << server.Output();
  HttpClient client(server.port());
  for (const std::string target :
       {"/api/v1/parts", "/api/v1/jobs", "/api/v1/openapi.json", "/metrics",
        "/api/v1/parts/p_nothing"}) {
    ExpectUnauthorized(client.Get(target), "GET " + target);
    ExpectUnauthorized(client.Request("GET", target, {}, "application/json",
                                      Bearer(kTokenA + "0")),
                       "GET " + target + " with a wrong token");
    EXPECT_NE(
        client.Request("GET", target, {}, "application/json", Bearer(kTokenB))
            .status,
        401)
        << target;
  }
  EXPECT_EQ(client
                .Request("GET", "/api/v1/parts", {}, "application/json",
                         Bearer(kTokenA))
                .status,
            200);
  // Liveness stays open: an orchestrator probes it without a secret, and it
  // says nothing but {"status":"ok"}.
  auto health = client.Get("/healthz");
  EXPECT_EQ(health.status, 200);
  EXPECT_EQ(health.Json()["status"], "ok");
  // On a keep-alive connection the server answers the probe on its I/O
  // thread after the route's first answer: the same bytes, no token either.
  const std::string ask = "GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n";
  const std::string three = client.Raw(
      ask + ask +
      "GET /healthz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  const std::string one =
      "HTTP/1.1 200 OK\r\nServer: utcell\r\n"
      "Content-Type: application/json\r\n"
      "Content-Length: 15\r\n\r\n{\"status\":\"ok\"}";
  EXPECT_EQ(three.substr(0, 2 * one.size()), one + one) << three;
  // So do the viewer's files (code, no data): the page must load to ask for
  // the token it then sends on every API call.
  for (const std::string target : {"/", "/app.js", "/app.css"}) {
    auto page = client.Get(target);
    EXPECT_EQ(page.status, 200) << target;
    EXPECT_FALSE(page.Header("content-security-policy").empty()) << target;
  }
  ExpectUnauthorized(client.Get("/api/v1/jobs/j_nothing/artifacts"),
                     "GET artifacts");
  // Writes still need it.
  ExpectUnauthorized(client.Request("POST", "/api/v1/parts", kPlate), "POST");
}

TEST(Access, TokensNeverAppearInTheServerOutput) {
  TempDir dir;
  const std::string wrong = "wrong-secret-7f3a9c1e5b2d";
  const std::string in_url = "url-secret-c0ffee123456";
  {
    LoggedServer server(
        dir.path(), {"--port", "0", "--token", kTokenA, "--token", kTokenB});
    ASSERT_TRUE(server.listening()) << server.Output();
    HttpClient client(server.port());
    // Wrong and valid tokens, tokens in query strings of good and bad
    // targets, in a malformed request line and a bad header, and requests
    // that fail in handlers (404, 422, 400).
    for (const std::string& t : {wrong, kTokenA, kTokenB}) {
      auto r = client.Request("POST", "/api/v1/parts?token=" + t,
                              "{\"x\":", "application/json", Bearer(t));
      EXPECT_EQ(r.body.find(t), std::string::npos) << r.body;
      r = client.Request("POST", "/api/v1/jobs?access_token=" + t,
                         R"({"mode":"nope"})", "application/json", Bearer(t));
      EXPECT_EQ(r.body.find(t), std::string::npos) << r.body;
      r = client.Get("/api/v1/parts/p_x?token=" + t);
      EXPECT_EQ(r.body.find(t), std::string::npos) << r.body;
      r = client.Request("DELETE", "/api/v1/jobs/j_" + t + "?token=" + t, {},
                         "application/json", Bearer(t));
      EXPECT_EQ(r.status == 401, t == wrong);
    }
    auto r = client.Get("/api/v1/jobs?limit=abc&token=" + in_url);
    EXPECT_EQ(r.body.find(in_url), std::string::npos) << r.body;
    client.Raw("GET /healthz?token=" + in_url + " HTTP/1.1\r\nHost: x\r\n" +
               "Authorization: Bearer " + wrong + "\r\nBad Header\r\n\r\n");
    client.Raw("POST /api/v1/parts?token=" + in_url +
               " HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " + wrong +
               "\r\nConnection: close\r\nContent-Length: 5\r\n\r\n{\"a\":");
    client.Raw("GARBAGE " + in_url + "\r\n\r\n");
    server.Stop();
    const std::string out = server.Output();
    ASSERT_NE(out.find("listening on"), std::string::npos) << out;
    for (const std::string& secret : {kTokenA, kTokenB, wrong, in_url}) {
      EXPECT_EQ(out.find(secret), std::string::npos)
          << "'" << secret << "' in the output:\n"
          << out;
    }
  }
  // Start-up errors do not echo a token either (a short one is refused).
  LoggedServer bad(dir.path(),
                   {"--port", "0", "--token", "short7", "--token", kTokenA});
  ASSERT_FALSE(bad.listening());
  const std::string out = bad.Output();
  EXPECT_NE(out.find("--token"), std::string::npos) << out;
  EXPECT_EQ(out.find("short7"), std::string::npos) << out;
}

TEST(Access, NonLoopbackBindNeedsATokenOrAnExplicitOverride) {
  TempDir dir;
  {
    LoggedServer server(dir.path(), {"--bind", "0.0.0.0", "--port", "0"});
    ASSERT_FALSE(server.listening()) << server.Output();
    ASSERT_TRUE(server.exit_status());
    EXPECT_TRUE(WIFEXITED(*server.exit_status()));
    EXPECT_NE(WEXITSTATUS(*server.exit_status()), 0);
    const std::string out = server.Output();
    EXPECT_NE(out.find("0.0.0.0"), std::string::npos) << out;
    EXPECT_NE(out.find("--allow-insecure-bind"), std::string::npos) << out;
  }
  {
    LoggedServer server(dir.path(), {"--bind", "::", "--port", "0"});
    EXPECT_FALSE(server.listening()) << server.Output();
    ASSERT_TRUE(server.exit_status());
    EXPECT_NE(WEXITSTATUS(*server.exit_status()), 0);
  }
  // With a token, or with the override, it starts (and stops cleanly).
  for (const auto& extra :
       {std::vector<std::string>{"--token", kTokenA},
        std::vector<std::string>{"--allow-insecure-bind"}}) {
    std::vector<std::string> args = {"--bind", "0.0.0.0", "--port", "0"};
    args.insert(args.end(), extra.begin(), extra.end());
    LoggedServer server(dir.path(), args);
    ASSERT_TRUE(server.listening()) << server.Output();
    EXPECT_NE(server.Output().find("listening on http://0.0.0.0:"),
              std::string::npos);
    HttpClient client(server.port());  // reached over loopback
    EXPECT_EQ(client.Get("/healthz").status, 200);
    server.Stop();
    ASSERT_TRUE(server.exit_status());
    EXPECT_TRUE(WIFEXITED(*server.exit_status()));
    EXPECT_EQ(WEXITSTATUS(*server.exit_status()), 0);
  }
}

}  // namespace
}  // namespace utcell::testing
