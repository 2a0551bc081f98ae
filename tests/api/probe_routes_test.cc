#include "api/probe_routes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "api/openapi.h"
#include "api/routes.h"
#include "engine/imaging/png.h"

namespace utcell::api {
namespace {

// The router with only the probe routes, as BuildRouter would register them.
struct ProbeApi {
  ApiContext context;
  Router router;
  ProbeApi() { RegisterProbeRoutes(router, context); }

  Response Get(const std::string& target,
               const std::string& if_none_match = {}) {
    Request r;
    r.method = "GET";
    r.target = target;
    EXPECT_TRUE(ParseTarget(target, r.path, r.query)) << target;
    if (!if_none_match.empty()) {
      r.headers.insert_or_assign("If-None-Match", if_none_match);
    }
    return router.Dispatch(r);
  }
};

nlohmann::json Body(const Response& r) { return nlohmann::json::parse(r.body); }

const char* kPaperProbe =
    "/api/v1/probes/"
    "beam?frequency_mhz=2.25&element_diameter_mm=12.7&medium=water";

TEST(ProbeRoutes, PaperProbeFigures) {
  // Seed 000 §2.3: 2.25 MHz, 12.7 mm (0.5 in) in water: N = 61.3 mm, the last
  // on-axis maximum at 61.1 mm, an optimal water path covering 58–70 mm.
  ProbeApi api;
  Response r = api.Get(kPaperProbe);
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.content_type, "application/json");
  auto b = Body(r);
  EXPECT_NEAR(b["near_field_mm"].get<double>(), 61.3, 0.05);
  EXPECT_NEAR(b["last_maximum_mm"].get<double>(), 61.1, 0.05);
  const double lo = b["optimal_water_path_mm"][0],
               hi = b["optimal_water_path_mm"][1];
  EXPECT_LE(lo, 58.0);
  EXPECT_GE(hi, 70.0);
  // The engine's 0.2 dB window is 53.8–70.8 mm.
  EXPECT_NEAR(lo, 53.8, 0.1);
  EXPECT_NEAR(hi, 70.8, 0.1);
  EXPECT_NEAR(b["peak_mm"].get<double>(), 61.1, 0.05);
  EXPECT_NEAR(b["wavelength_mm"].get<double>(), 1.48 / 2.25, 0.01);
  EXPECT_GT(b["beam_diameter_6db_mm"].get<double>(), 0.0);
  EXPECT_LT(b["beam_diameter_6db_mm"].get<double>(), 12.7);

  // Default sampling: 201 points from the face to 2.5 N.
  const auto& axis = b["on_axis"];
  ASSERT_EQ(axis.size(), 201u);
  EXPECT_EQ(axis[0]["z_mm"].get<double>(), 0.0);
  EXPECT_NEAR(axis[200]["z_mm"].get<double>(), 2.5 * 61.3, 0.2);
  double peak = 0.0, last_max_z = -1.0;
  for (size_t i = 0; i < axis.size(); ++i) {
    const double v = axis[i]["pressure"];
    EXPECT_GE(v, 0.0);
    EXPECT_LE(v, 2.0 + 1e-12);
    peak = std::max(peak, v);
    if (i > 0 && i + 1 < axis.size() && v > axis[i - 1]["pressure"] &&
        v >= axis[i + 1]["pressure"]) {
      last_max_z = axis[i]["z_mm"];
    }
  }
  // Every near-field maximum of the exact piston reaches 2 (rho c v0); the
  // sampled last one sits within a sample (0.77 mm) of 61.1 mm.
  EXPECT_NEAR(peak, 2.0, 1e-3);
  EXPECT_NEAR(last_max_z, 61.1, 0.8);
  // Beyond the near field the MGB model agrees with the exact piston.
  for (const auto& p : axis) {
    if (p["z_mm"].get<double>() > 61.3) {
      EXPECT_NEAR(p["pressure_mgb"].get<double>(), p["pressure"].get<double>(),
                  0.05)
          << p["z_mm"];
    }
  }
}

TEST(ProbeRoutes, OptionalSamplingAndToleranceAndDefaultMedium) {
  ProbeApi api;
  Response r = api.Get(
      "/api/v1/probes/beam?frequency_mhz=2.25&element_diameter_mm=12.7"
      "&z_max_mm=100&points=11&tolerance_db=0.17");
  ASSERT_EQ(r.status, 200) << r.body;
  auto b = Body(r);
  EXPECT_EQ(b["medium"]["name"], "water");
  ASSERT_EQ(b["on_axis"].size(), 11u);
  EXPECT_DOUBLE_EQ(b["on_axis"][10]["z_mm"].get<double>(), 100.0);
  EXPECT_DOUBLE_EQ(b["on_axis"][1]["z_mm"].get<double>(), 10.0);
  // beam.h: 0.17 dB gives 54.3–70.0 mm.
  EXPECT_NEAR(b["optimal_water_path_mm"][0].get<double>(), 54.3, 0.1);
  EXPECT_NEAR(b["optimal_water_path_mm"][1].get<double>(), 70.0, 0.1);
  // A faster medium shortens the near field by the speed ratio.
  auto steel = Body(
      api.Get("/api/v1/probes/"
              "beam?frequency_mhz=2.25&element_diameter_mm=12.7&medium=steel"));
  EXPECT_LT(steel["near_field_mm"].get<double>(), 61.3 / 3.0);
}

struct BadQuery {
  const char* query;
  const char* pointer;
};

TEST(ProbeRoutes, BadProbesAndMediaAre422NamingTheParameter) {
  ProbeApi api;
  const BadQuery cases[] = {
      {"element_diameter_mm=12.7", "/query/frequency_mhz"},
      {"frequency_mhz=2.25", "/query/element_diameter_mm"},
      {"frequency_mhz=abc&element_diameter_mm=12.7", "/query/frequency_mhz"},
      {"frequency_mhz=2.25&element_diameter_mm=", "/query/element_diameter_mm"},
      {"frequency_mhz=0&element_diameter_mm=12.7", "/query/frequency_mhz"},
      {"frequency_mhz=-1&element_diameter_mm=12.7", "/query/frequency_mhz"},
      {"frequency_mhz=nan&element_diameter_mm=12.7", "/query/frequency_mhz"},
      {"frequency_mhz=inf&element_diameter_mm=12.7", "/query/frequency_mhz"},
      {"frequency_mhz=1e308&element_diameter_mm=12.7", "/query/frequency_mhz"},
      {"frequency_mhz=1e400&element_diameter_mm=12.7", "/query/frequency_mhz"},
      {"frequency_mhz=2.25&element_diameter_mm=0.01",
       "/query/element_diameter_mm"},
      {"frequency_mhz=2.25&element_diameter_mm=5000",
       "/query/element_diameter_mm"},
      {"frequency_mhz=2.25&element_diameter_mm=12.7&medium=honey",
       "/query/medium"},
      {"frequency_mhz=2.25&element_diameter_mm=12.7&medium=", "/query/medium"},
      {"frequency_mhz=2.25&element_diameter_mm=12.7&points=1", "/query/points"},
      {"frequency_mhz=2.25&element_diameter_mm=12.7&points=2.5",
       "/query/points"},
      {"frequency_mhz=2.25&element_diameter_mm=12.7&points=1000000",
       "/query/points"},
      {"frequency_mhz=2.25&element_diameter_mm=12.7&z_max_mm=0",
       "/query/z_max_mm"},
      {"frequency_mhz=2.25&element_diameter_mm=12.7&z_max_mm=1e9",
       "/query/z_max_mm"},
      {"frequency_mhz=2.25&element_diameter_mm=12.7&tolerance_db=0",
       "/query/tolerance_db"},
      {"frequency_mhz=2.25&element_diameter_mm=12.7&tolerance_db=20",
       "/query/tolerance_db"},
  };
  for (const auto& c : cases) {
    Response r = api.Get(std::string("/api/v1/probes/beam?") + c.query);
    ASSERT_EQ(r.status, 422) << c.query << " → " << r.body;
    EXPECT_EQ(r.content_type, "application/problem+json");
    auto b = Body(r);
    ASSERT_TRUE(b.contains("errors")) << r.body;
    EXPECT_EQ(b["errors"][0]["pointer"], c.pointer) << c.query;
    EXPECT_FALSE(b["errors"][0]["message"].get<std::string>().empty());
    // The picture validates the same way.
    Response png = api.Get(std::string("/api/v1/probes/beam.png?") + c.query);
    EXPECT_EQ(png.status, 422) << c.query;
    EXPECT_EQ(Body(png)["errors"][0]["pointer"], c.pointer) << c.query;
  }
  // The unknown medium's message lists the known ones.
  auto honey =
      Body(api.Get(std::string("/api/v1/probes/beam?") + cases[12].query));
  EXPECT_NE(honey["detail"].get<std::string>().find("water"),
            std::string::npos);
}

TEST(ProbeRoutes, ExtremeButValidProbesAnswer200) {
  // The corners of ValidateProbe's range: no 500, finite figures.
  ProbeApi api;
  for (const char* q :
       {"frequency_mhz=0.1&element_diameter_mm=0.5",
        "frequency_mhz=100&element_diameter_mm=100",
        "frequency_mhz=0.1&element_diameter_mm=100",
        "frequency_mhz=100&element_diameter_mm=0.5&medium=steel"}) {
    Response r =
        api.Get(std::string("/api/v1/probes/beam?") + q + "&points=50");
    ASSERT_EQ(r.status, 200) << q << " " << r.body;
    auto b = Body(r);
    EXPECT_TRUE(std::isfinite(b["near_field_mm"].get<double>())) << q;
    EXPECT_EQ(b["on_axis"].size(), 50u);
    EXPECT_LE(b["optimal_water_path_mm"][0].get<double>(),
              b["optimal_water_path_mm"][1].get<double>());
  }
}

TEST(ProbeRoutes, PictureIsAPngWithCachingAndConditionalGet) {
  ProbeApi api;
  const std::string target =
      "/api/v1/probes/beam.png?frequency_mhz=2.25&element_diameter_mm=12.7"
      "&medium=water&palette=paper&width=600";
  Response r = api.Get(target);
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.content_type, "image/png");
  EXPECT_EQ(r.Header("Cache-Control"), "public, max-age=86400");
  const std::string etag(r.Header("ETag"));
  ASSERT_FALSE(etag.empty());
  EXPECT_EQ(etag.front(), '"');
  EXPECT_EQ(etag.back(), '"');

  std::vector<uchar> bytes(r.body.begin(), r.body.end());
  cv::Mat img = imaging::DecodePng(bytes);
  ASSERT_FALSE(img.empty());
  // 600 px of data (z spans the longer side) plus axes and colour bar.
  EXPECT_GT(img.cols, 600);
  EXPECT_LT(img.cols, 900);
  EXPECT_GT(img.rows, 120);
  // A colour map, not a blank page: many distinct colours.
  cv::Mat flat = img.reshape(1, img.rows * img.cols);
  int coloured = 0;
  for (int i = 0; i < flat.rows; i += 7) {
    const uchar* p = flat.ptr<uchar>(i);
    if (!(p[0] == p[1] && p[1] == p[2])) ++coloured;
  }
  EXPECT_GT(coloured, flat.rows / 7 / 4);

  // Same query → same tag; a matching If-None-Match gets 304 with no body.
  Response again = api.Get(target);
  EXPECT_EQ(again.Header("ETag"), etag);
  EXPECT_EQ(again.body, r.body);
  Response cached = api.Get(target, etag);
  EXPECT_EQ(cached.status, 304);
  EXPECT_TRUE(cached.body.empty());
  EXPECT_EQ(cached.Header("ETag"), etag);
  EXPECT_EQ(cached.Header("Cache-Control"), "public, max-age=86400");
  EXPECT_EQ(api.Get(target, "\"other\", " + etag).status, 304);
  EXPECT_EQ(api.Get(target, "W/" + etag).status, 304);
  EXPECT_EQ(api.Get(target, "*").status, 304);
  EXPECT_EQ(api.Get(target, "\"other\"").status, 200);

  // Any change to what the picture shows changes the tag.
  for (const char* other :
       {"/api/v1/probes/beam.png?frequency_mhz=2.25&element_diameter_mm=12.7"
        "&medium=water&palette=grey&width=600",
        "/api/v1/probes/beam.png?frequency_mhz=5&element_diameter_mm=12.7"
        "&medium=water&palette=paper&width=600",
        "/api/v1/probes/beam.png?frequency_mhz=2.25&element_diameter_mm=12.7"
        "&medium=pmma&palette=paper&width=600",
        "/api/v1/probes/beam.png?frequency_mhz=2.25&element_diameter_mm=12.7"
        "&medium=water&palette=paper&width=700"}) {
    Response o = api.Get(other, etag);
    EXPECT_EQ(o.status, 200) << other;
    EXPECT_NE(o.Header("ETag"), etag) << other;
  }
}

TEST(ProbeRoutes, PictureParametersAreValidated) {
  ProbeApi api;
  const std::string base =
      "/api/v1/probes/beam.png?frequency_mhz=2.25&element_diameter_mm=12.7";
  const BadQuery cases[] = {
      {"&palette=rainbow", "/query/palette"},
      {"&width=10", "/query/width"},
      {"&width=100000", "/query/width"},
      {"&width=640.5", "/query/width"},
      {"&z_min_mm=-1", "/query/z_min_mm"},
      {"&z_min_mm=200&z_max_mm=100", "/query/z_min_mm"},
      {"&half_width_mm=0", "/query/half_width_mm"},
  };
  for (const auto& c : cases) {
    Response r = api.Get(base + c.query);
    ASSERT_EQ(r.status, 422) << c.query << " " << r.body;
    EXPECT_EQ(Body(r)["errors"][0]["pointer"], c.pointer) << c.query;
  }
  Response viridis = api.Get(base +
                             "&palette=viridis&z_min_mm=0&z_max_mm=80"
                             "&half_width_mm=40&width=300");
  EXPECT_EQ(viridis.status, 200) << viridis.body;
  std::vector<uchar> bytes(viridis.body.begin(), viridis.body.end());
  EXPECT_FALSE(imaging::DecodePng(bytes).empty());
}

TEST(ProbeRoutes, IfNoneMatchParsing) {
  EXPECT_TRUE(IfNoneMatchMatches("\"a\"", "\"a\""));
  EXPECT_TRUE(IfNoneMatchMatches(" \"b\" ,\t\"a\"", "\"a\""));
  EXPECT_TRUE(IfNoneMatchMatches("W/\"a\"", "\"a\""));
  EXPECT_TRUE(IfNoneMatchMatches("*", "\"a\""));
  EXPECT_FALSE(IfNoneMatchMatches("", "\"a\""));
  EXPECT_FALSE(IfNoneMatchMatches("\"ab\"", "\"a\""));
  EXPECT_FALSE(IfNoneMatchMatches("a", "\"a\""));
}

TEST(ProbeRoutes, RoutesAreDocumented) {
  ProbeApi api;
  ASSERT_EQ(api.router.routes().size(), 2u);
  for (const Route& route : api.router.routes()) {
    EXPECT_FALSE(route.doc.summary.empty());
    EXPECT_FALSE(route.doc.responses.empty());
    bool frequency = false;
    for (const auto& q : route.doc.query) {
      frequency = frequency || (q.name == "frequency_mhz" && q.required);
    }
    EXPECT_TRUE(frequency) << route.pattern;
  }
  EXPECT_TRUE(UndocumentedRoutes(api.router).empty())
      << ::testing::PrintToString(UndocumentedRoutes(api.router));
  nlohmann::json doc = BuildOpenApi(api.router);
  EXPECT_TRUE(doc["paths"].contains("/api/v1/probes/beam"));
  EXPECT_TRUE(doc["paths"].contains("/api/v1/probes/beam.png"));
}

}  // namespace
}  // namespace utcell::api
