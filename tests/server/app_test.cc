#include "server/app.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <random>

namespace utcell::server {
namespace {

TEST(EndpointUrl, FormatsV4AndV6) {
  using boost::asio::ip::make_address;
  EXPECT_EQ(EndpointUrl({make_address("127.0.0.1"), 8080}),
            "http://127.0.0.1:8080");
  EXPECT_EQ(EndpointUrl({make_address("::1"), 9}), "http://[::1]:9");
}

TEST(App, CreatesTheDatabaseDirectoryAndServes) {
  auto dir = std::filesystem::temp_directory_path() /
             ("app-" + std::to_string(std::random_device()()));
  Config config;
  config.port = 0;
  config.db_path = (dir / "nested" / "utcell.db").string();
  {
    App app(config);
    auto endpoint = app.Start();
    EXPECT_NE(endpoint.port(), 0);
    EXPECT_TRUE(std::filesystem::exists(config.db_path));
    EXPECT_EQ(app.context().job_modes.count("diagnostic"), 1u);
    app.Stop();
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace utcell::server
