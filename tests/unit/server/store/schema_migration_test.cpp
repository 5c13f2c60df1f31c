#include "server/store/schema_migration.h"

#include <gtest/gtest.h>

#include "orbitlab/store/schema3.pb.h"
#include "orbitlab/v1/orbitlab.pb.h"
#include "server/store/job_store.h"

namespace orbitlab::server {
namespace {

using Old = store::schema3::InspectionScenario;
using New = v1::InspectionScenario;

// A job as schema 3 stored it: the v1 Job's own fields, the inspection spec in the flat layout.
std::string stored_job(const Old& inspection) {
  v1::Job job;
  job.set_id("j1");
  job.set_kind("inspection");
  job.set_state(v1::JOB_STATE_SUCCEEDED);
  job.set_tenant("blue");
  job.mutable_spec()->set_name("mc");
  job.mutable_spec()->set_duration_s(86400);
  job.mutable_spec()->set_seed(7);
  std::string bytes = job.SerializeAsString();
  store::schema3::Job old;
  *old.mutable_spec()->mutable_inspection() = inspection;
  return bytes + old.SerializeAsString();  // concatenated messages merge on parsing
}

v1::Job parsed(const std::string& bytes) {
  v1::Job job;
  EXPECT_TRUE(job.ParseFromString(bytes));
  return job;
}

TEST(SchemaMigration, FlatMonteCarloSpecMovesIntoTargetStartFlightAndItsMode) {
  Old old;
  old.set_mode(Old::MODE_MONTE_CARLO);
  old.mutable_target()->set_perigee_altitude_km(500);
  old.mutable_target()->set_critical_argument(1);
  old.add_initial_position_m(10000);
  old.add_initial_position_m(0);
  old.add_initial_position_m(0);
  old.set_step_s(20);
  old.set_j2(false);
  old.set_runs(250);
  old.set_first_run(3);
  old.add_cycles()->set_label("position");
  old.set_scan_step_deg(7);  // another mode's field, which the old server ignored
  const v1::Job job = parsed(upgrade_job_to_schema4(stored_job(old)));
  EXPECT_EQ(job.id(), "j1");
  EXPECT_EQ(job.tenant(), "blue");
  EXPECT_EQ(job.spec().seed(), 7u);
  const New& in = job.spec().inspection();
  EXPECT_EQ(in.target().perigee_altitude_km(), 500);
  EXPECT_EQ(in.target().critical_argument(), 1u);
  EXPECT_EQ(in.start().position_m_size(), 3);
  EXPECT_EQ(in.start().position_m(0), 10000);
  EXPECT_EQ(in.flight().step_s(), 20);
  EXPECT_TRUE(in.flight().has_j2());
  EXPECT_FALSE(in.flight().j2());
  ASSERT_EQ(in.mode_case(), New::kMonteCarlo);
  EXPECT_EQ(in.monte_carlo().runs(), 250u);
  EXPECT_EQ(in.monte_carlo().first_run(), 3u);
  EXPECT_EQ(in.monte_carlo().cycles(0).label(), "position");
  // Nothing of the flat layout is left as unknown fields.
  EXPECT_TRUE(in.GetReflection()->GetUnknownFields(in).empty());
}

TEST(SchemaMigration, EveryOldModeBecomesItsOneofMember) {
  const std::pair<Old::Mode, New::ModeCase> modes[] = {
      {Old::MODE_UNSPECIFIED, New::kPassive},          {Old::MODE_PASSIVE, New::kPassive},
      {Old::MODE_DESIGN, New::kDesign},                {Old::MODE_THETA_SCAN, New::kThetaScan},
      {Old::MODE_DESIGN_TABLE, New::kDesignTable},     {Old::MODE_MONTE_CARLO, New::kMonteCarlo},
      {Old::MODE_ERROR_SWEEP, New::kErrorSweep},       {Old::MODE_PERTURBATION_SWEEP, New::kPerturbationSweep},
      {Old::MODE_DESIGN_FAMILY, New::kDesignFamily},   {Old::MODE_SIZE_SCAN, New::kSizeScan},
      {Old::MODE_CONTINUOUS_CONTROL, New::kContinuousControl},
      {Old::MODE_IMPULSE_MAINTENANCE, New::kImpulseMaintenance}};
  EXPECT_EQ(std::size(modes), static_cast<std::size_t>(Old::Mode_MAX + 1));  // every old value
  for (const auto& [old_mode, member] : modes) {
    Old old;
    old.set_mode(old_mode);
    EXPECT_EQ(parsed(upgrade_job_to_schema4(stored_job(old))).spec().inspection().mode_case(), member)
        << Old::Mode_Name(old_mode);
  }
}

TEST(SchemaMigration, ScansSweepsAndCampaignsKeepTheirFields) {
  Old scan;
  scan.set_mode(Old::MODE_SIZE_SCAN);
  scan.set_scan_start_deg(10);
  scan.set_scan_end_deg(20);
  for (double v : {1000.0, 0.0, 0.0}) scan.add_positions_m(v);
  const New size = parsed(upgrade_job_to_schema4(stored_job(scan))).spec().inspection();
  EXPECT_EQ(size.size_scan().start_deg(), 10);
  EXPECT_EQ(size.size_scan().end_deg(), 20);
  EXPECT_FALSE(size.size_scan().has_step_deg());  // unset stays unset: the default applies
  EXPECT_EQ(size.size_scan().positions_m_size(), 3);

  Old sweep;
  sweep.set_mode(Old::MODE_ERROR_SWEEP);
  sweep.set_sweep_quantity(New::ErrorSweep::QUANTITY_THETA0);
  sweep.add_sweep_errors(0.5);
  const New errors = parsed(upgrade_job_to_schema4(stored_job(sweep))).spec().inspection();
  EXPECT_EQ(errors.error_sweep().quantity(), New::ErrorSweep::QUANTITY_THETA0);
  EXPECT_EQ(errors.error_sweep().errors(0), 0.5);

  Old control;
  control.set_mode(Old::MODE_CONTINUOUS_CONTROL);
  control.mutable_control()->set_law(New::ContinuousControl::LAW_SDRE);
  auto* c = control.add_control_cases();
  c->set_label("tk2");
  c->mutable_control()->set_horizon_s(10880);
  const New campaign = parsed(upgrade_job_to_schema4(stored_job(control))).spec().inspection();
  EXPECT_EQ(campaign.continuous_control().control().law(), New::ContinuousControl::LAW_SDRE);
  ASSERT_EQ(campaign.continuous_control().cases_size(), 1);
  EXPECT_EQ(campaign.continuous_control().cases(0).label(), "tk2");
  EXPECT_EQ(campaign.continuous_control().cases(0).control().horizon_s(), 10880);

  Old maintenance;
  maintenance.set_mode(Old::MODE_IMPULSE_MAINTENANCE);
  maintenance.mutable_maintenance()->set_runs(10);
  maintenance.add_maintenance_cases()->set_along_track_velocity_offset_m_s(0.001);
  const New missions = parsed(upgrade_job_to_schema4(stored_job(maintenance))).spec().inspection();
  EXPECT_EQ(missions.impulse_maintenance().maintenance().runs(), 10u);
  EXPECT_EQ(missions.impulse_maintenance().cases(0).along_track_velocity_offset_m_s(), 0.001);
}

TEST(SchemaMigration, OtherKindsAndCurrentSpecsAreLeftAsTheyAre) {
  v1::Job orbit;
  orbit.set_id("o");
  orbit.mutable_spec()->mutable_orbit()->set_step_s(30);
  EXPECT_EQ(upgrade_job_to_schema4(orbit.SerializeAsString()), orbit.SerializeAsString());
  v1::Job current;
  current.mutable_spec()->mutable_inspection()->mutable_start()->add_position_m(1);  // passive by default
  EXPECT_EQ(upgrade_job_to_schema4(current.SerializeAsString()), current.SerializeAsString());
  current.mutable_spec()->mutable_inspection()->mutable_design();
  EXPECT_EQ(upgrade_job_to_schema4(current.SerializeAsString()), current.SerializeAsString());
  EXPECT_THROW(upgrade_job_to_schema4("\xff\xff\xff"), StoreError);
}

}  // namespace
}  // namespace orbitlab::server
