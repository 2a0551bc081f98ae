#include "server/jobs/weld_inspection_pipeline.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

#include "api/validate.h"
#include "storage/artifact_repository.h"
#include "storage/job_repository.h"
#include "storage/migrations.h"
#include "storage/scan_repository.h"

namespace utcell::jobs {
namespace {

nlohmann::json Request() {
  return {{"mode", "pulse_echo_weld"},
          {"weld",
           {{"type", "pipe_circumferential_weld"},
            {"radius_mm", 150},
            {"z_mm", 0}}},
          {"motion",
           {{"type", "meander"},
            {"sweep_spacing_mm", 4},
            {"sweep_length_mm", 24},
            {"sweep_offset_mm", 11},
            {"resolution_mm", 1},
            {"speed_mm_per_s", 50}}},
          {"inspection",
           {{"wall_mm", 12},
            {"defects",
             {{{"id", "fbh"},
               {"type", "flat_bottom_hole"},
               {"s_mm", 300},
               {"y_mm", 2},
               {"d_mm", 6},
               {"diameter_mm", 2},
               {"tilt_deg", 60}}}}}}};
}

class WeldInspectionPipelineTest : public ::testing::Test {
 protected:
  JobContext Claim(
      const nlohmann::json& request,
      std::function<bool()> stop = [] { return false; }) {
    storage::JobRepository jobs(db_);
    jobs.Insert({.mode = "pulse_echo_weld", .request_json = request.dump()});
    return JobContext(*jobs.ClaimNext(), request, db_, std::move(stop),
                      [](const storage::JobRecord&) {});
  }
  nlohmann::json Artifact(const std::string& id, const std::string& name) {
    auto a = storage::ArtifactRepository(db_).Get(id, name);
    if (!a) return nullptr;
    return nlohmann::json::parse(std::string_view(
        reinterpret_cast<const char*>(a->data.data()), a->data.size()));
  }
  storage::Database db_ = storage::OpenAndMigrate(":memory:");
};

TEST_F(WeldInspectionPipelineTest, AdmitsAndEstimates) {
  api::ApiContext context;
  const api::JobMode mode = api::WeldInspectionJobMode();
  const nlohmann::json request = Request();
  api::Validator v(request);
  const api::JobAdmission a = mode.admit(v, request, context);
  ASSERT_TRUE(v.ok()) << v.errors()[0].pointer;
  // 2π · 150 / 4 = 235.6 → 236 sweeps of 25 points.
  EXPECT_EQ(a.estimate["points"].get<int>() % 25, 0);
  EXPECT_NEAR(a.estimate["points"].get<int>() / 25, 236, 1);
  EXPECT_GT(a.estimate["memory"]["peak_bytes"].get<double>(), 0.0);
  context.limits.max_job_memory_bytes = 1000;
  api::Validator w(request);
  mode.admit(w, request, context);
  ASSERT_FALSE(w.ok());
  EXPECT_EQ(w.errors()[0].pointer, "/motion");
}

TEST_F(WeldInspectionPipelineTest, StoresTheResults) {
  JobContext context = Claim(Request());
  WeldInspectionPipeline().Run(context);
  const std::string& id = context.job().id;
  for (const char* name : api::kWeldResults) {
    EXPECT_TRUE(
        storage::ArtifactRepository(db_).Stat(id, std::string("weld_") + name))
        << name;
  }
  const nlohmann::json ind = Artifact(id, "weld_indications.json");
  ASSERT_EQ(ind["indications"].size(), 1u) << ind.dump();
  const auto& i = ind["indications"][0];
  EXPECT_NEAR(i["s_mm"].get<double>(), 300.0, 2.0);  // sweeps 4 mm apart
  EXPECT_NEAR(i["y_mm"].get<double>(), 2.0, 1.0);
  EXPECT_NEAR(i["d_mm"].get<double>(), 6.0, 1.0);
  const nlohmann::json recs = Artifact(id, "weld_records.json");
  EXPECT_EQ(recs["records"].size() % 25, 0u);
  EXPECT_EQ(recs["records"][0].size(), 9u);
  // The emulated RRPR controller's run: records at the executed joints, in
  // time order along the path; the summary.
  const nlohmann::json& acq = recs["acquisition"];
  EXPECT_EQ(acq["cycle_s"].get<double>(), 0.004);
  EXPECT_EQ(acq["missed_triggers"].get<int>(), 0);
  EXPECT_GT(acq["executed_duration_s"].get<double>(), 0.0);
  EXPECT_LT(acq["max_trigger_error_mm"].get<double>(), 0.05);
  EXPECT_GE(acq["min_singularity_mm"].get<double>(), 20.0);
  // Record 1 follows record 0 along the first sweep, a step of 1 mm at no
  // more than 50 mm/s.
  EXPECT_GE(
      recs["records"][1][8].get<double>() - recs["records"][0][8].get<double>(),
      1.0 / 50.0);
  EXPECT_LE(recs["records"].back()[8].get<double>(),
            acq["executed_duration_s"].get<double>());
  const nlohmann::json dac = Artifact(id, "weld_dac.json");
  EXPECT_EQ(dac["points"].size(), 5u);

  // Every A-scan stored (the in-memory database holds the scan), tagged as
  // records.json has it.
  storage::ScanRepository scans(db_);
  const auto info = scans.Info(id);
  ASSERT_TRUE(info);
  EXPECT_EQ(info->records_stored,
            static_cast<std::int64_t>(recs["records"].size()));
  const nlohmann::json settings = nlohmann::json::parse(info->settings_json);
  EXPECT_EQ(settings["mode"], "pulse_echo_weld");
  EXPECT_NEAR(settings["weld"]["refracted_angle_deg"].get<double>(), 60.0,
              1e-6);
  // Steel's velocities (weld_part.cc): the wall's longitudinal, the beam's
  // shear.
  EXPECT_EQ(settings["wall"]["material"]["velocity_m_per_s"], 5920.0);
  EXPECT_EQ(settings["weld"]["material"]["shear_m_per_s"], 3230.0);
  EXPECT_NEAR(settings["weld"]["beam_velocity_m_per_s"].get<double>(), 3230.0,
              1e-9);
  EXPECT_EQ(settings["weld"]["raster"]["y_step_mm"], 1.0);
  for (std::int64_t k :
       {std::int64_t{0}, info->records_stored / 2, info->records_stored - 1}) {
    const auto a = scans.Get(id, k);
    ASSERT_TRUE(a) << k;
    const nlohmann::json& rec = recs["records"][k];
    EXPECT_EQ(a->record.u_mm, rec[0].get<double>());
    EXPECT_EQ(a->record.v_mm, rec[1].get<double>());
    for (int j = 0; j < 4; ++j)
      EXPECT_EQ(a->record.joints_master_rad[j], rec[2 + j].get<double>());
    EXPECT_EQ(std::max(-a->record.min_count, int{a->record.max_count}),
              rec[7].get<int>());
    EXPECT_EQ(static_cast<int>(a->samples.size()), info->samples_per_record);
  }
}

TEST_F(WeldInspectionPipelineTest, StopsAndFailsInTheirStages) {
  JobContext stopped = Claim(Request(), [] { return true; });
  EXPECT_THROW(WeldInspectionPipeline().Run(stopped), Stopped);
  nlohmann::json margin = Request();
  margin["singularity_margin_mm"] = 100000;
  JobContext failing = Claim(margin);
  try {
    WeldInspectionPipeline().Run(failing);
    FAIL();
  } catch (const StageError& e) {
    EXPECT_EQ(e.stage(), "planning");
  }
}

}  // namespace
}  // namespace utcell::jobs
