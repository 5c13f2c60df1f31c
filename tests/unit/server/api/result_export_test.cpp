#include "server/api/result_export.h"

#include <gtest/gtest.h>

#include <sstream>

#include <Eigen/Geometry>

#include "engine/core/kepler.h"
#include "engine/scenario/orbit_scenario.h"
#include "server/jobs/job_kinds.h"
#include "server/jobs/job_manager.h"
#include "server/jobs/scenario_runner.h"
#include "server/presets.h"

namespace orbitlab::server {
namespace {

class CollectingSink final : public scenario::SampleSink {
 public:
  explicit CollectingSink(v1::Result& result) : result_(result) {}
  void on_columns(const std::vector<scenario::ColumnInfo>& columns) override {
    for (const auto& c : columns) {
      v1::Column* column = result_.add_columns();
      column->set_name(c.name);
      column->set_unit(c.unit);
    }
  }
  void on_sample(double t_s, std::span<const double> values) override {
    v1::Sample* s = result_.add_samples();
    s->set_t_s(t_s);
    s->mutable_values()->Add(values.begin(), values.end());
  }

 private:
  v1::Result& result_;
};

class NoStop final : public scenario::RunControl {
 public:
  bool stop_requested() const override { return false; }
  void on_progress(double) override {}
};

// The law-17 preset (starting on the orbital frame) cut to two hours: a full-model attitude job.
v1::Job attitude_job(v1::Result& result, v1::AttitudeScenario::Model model = v1::AttitudeScenario::MODEL_FULL) {
  v1::Job job;
  job.set_id("j-aem");
  job.set_kind("attitude");
  *job.mutable_spec() = PresetCatalog::built_in().find("s0-law17-140day")->spec();
  job.mutable_spec()->set_duration_s(7200);
  job.mutable_spec()->set_sample_interval_s(60);
  job.mutable_spec()->mutable_attitude()->set_model(model);
  if (model == v1::AttitudeScenario::MODEL_SIMPLIFIED) {
    job.mutable_spec()->mutable_attitude()->clear_orbit();
    job.mutable_spec()->mutable_attitude()->set_orbit_rate_rad_s(1.125e-3);
  }
  EXPECT_TRUE(validate_spec(job.spec(), {}).empty()) << describe_errors(validate_spec(job.spec(), {}));
  CollectingSink sink(result);
  NoStop control;
  run_spec(job.spec(), sink, control);
  return job;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

TEST(AemExport, HeaderMetadataAndOneUnitQuaternionPerSample) {
  v1::Result result;
  const v1::Job job = attitude_job(result);
  const std::vector<std::string> lines = lines_of(result_aem(job, result, "2026-12-13T00:00:00"));
  ASSERT_GT(lines.size(), 20u);
  EXPECT_EQ(lines[0], "CCSDS_AEM_VERS = 1.0");
  const auto has = [&](const std::string& line) {
    return std::find(lines.begin(), lines.end(), line) != lines.end();
  };
  EXPECT_TRUE(has("REF_FRAME_A = MOD"));
  EXPECT_TRUE(has("REF_FRAME_B = SC_BODY_1"));
  EXPECT_TRUE(has("ATTITUDE_DIR = A2B"));
  EXPECT_TRUE(has("QUATERNION_TYPE = LAST"));
  EXPECT_TRUE(has("START_TIME = 2007-09-21T09:10:34.000"));
  EXPECT_TRUE(has("STOP_TIME = 2007-09-21T11:10:34.000"));

  const auto start = std::find(lines.begin(), lines.end(), "DATA_START");
  const auto stop = std::find(lines.begin(), lines.end(), "DATA_STOP");
  ASSERT_NE(start, lines.end());
  ASSERT_NE(stop, lines.end());
  ASSERT_EQ(stop - start - 1, result.samples_size());
  Eigen::Vector4d previous = Eigen::Vector4d::Zero();
  for (auto it = start + 1; it != stop; ++it) {
    std::istringstream row(*it);
    std::string epoch;
    Eigen::Vector4d q;
    row >> epoch >> q[0] >> q[1] >> q[2] >> q[3];
    ASSERT_FALSE(row.fail()) << *it;
    EXPECT_NEAR(q.norm(), 1.0, 1e-9) << *it;
    // The body turns once per orbit in inertial space; the sign is kept continuous.
    if (it != start + 1) {
      EXPECT_GT(q.dot(previous), 0.99) << *it;
    }
    previous = q;
  }
}

// At t = 0 the body sits in S0's equilibrium (7) (gamma = delta = beta = 0): the cylinder axis x1
// along the nadir, x2 along the orbit normal; R(q) carries body axes into the inertial frame.
TEST(AemExport, InitialQuaternionPutsTheBodyAxesOnTheOrbitalFrame) {
  v1::Result result;
  const v1::Job job = attitude_job(result);
  const auto& values = result.samples(0).values();
  const int q1 = result.columns_size() - 4;
  ASSERT_EQ(result.columns(q1).name(), "q1");
  const Eigen::Quaterniond q(values[q1 + 3], values[q1], values[q1 + 1], values[q1 + 2]);

  const v1::OrbitScenario& orbit = job.spec().attitude().orbit();
  scenario::OrbitScenarioInput in;
  in.perigee_altitude_km = orbit.perigee_altitude_km();
  in.apogee_altitude_km = orbit.apogee_altitude_km();
  in.inclination_deg = orbit.inclination_deg();
  in.raan_deg = orbit.raan_deg();
  in.arg_perigee_deg = orbit.arg_perigee_deg();
  in.initial_arg_latitude_deg = orbit.initial_arg_latitude_deg();
  const auto s = kepler::state_from_elements(scenario::initial_elements(in), 3.986004418e14);
  const Eigen::Matrix3d r = q.toRotationMatrix();
  EXPECT_NEAR((r * Eigen::Vector3d::UnitX()).dot(-s.r_m.normalized()), 1.0, 1e-12);
  EXPECT_NEAR((r * Eigen::Vector3d::UnitY()).dot(s.r_m.cross(s.v_m_s).normalized()), 1.0, 1e-12);
}

TEST(AemExport, RefusesJobsWithoutAnInertialAttitude) {
  v1::Result result;
  const v1::Job simplified = attitude_job(result, v1::AttitudeScenario::MODEL_SIMPLIFIED);
  try {
    result_aem(simplified, result, "2026-12-13T00:00:00");
    FAIL() << "expected a failed precondition";
  } catch (const JobError& e) {
    EXPECT_EQ(e.code(), JobError::Code::kFailedPrecondition);
    EXPECT_NE(std::string(e.what()).find("full model"), std::string::npos) << e.what();
  }
}

// An attitude spec that leaves `model` unset runs the full model, so its AEM is served (it was
// refused with 409 while the dashboard offered it: the two decisions now share one function).
TEST(AemExport, ServedForTheDefaultModel) {
  v1::Result result;
  const v1::Job unset = attitude_job(result, v1::AttitudeScenario::MODEL_UNSPECIFIED);
  EXPECT_TRUE(offers_format(unset.spec(), "aem"));
  const std::vector<std::string> lines = lines_of(result_aem(unset, result, "2026-12-13T00:00:00"));
  EXPECT_EQ(lines.front(), "CCSDS_AEM_VERS = 1.0");
}

TEST(TextExport, ChoosesContentTypeAndFileName) {
  v1::Result result;
  const v1::Job job = attitude_job(result);
  EXPECT_EQ(export_result("aem", job, result).content_type, "application/ccsds-aem");
  EXPECT_EQ(export_result("aem", job, result).filename, "j-aem.aem");
  const TextExport csv = export_result("csv", job, result);
  EXPECT_EQ(csv.content_type, "text/csv");
  EXPECT_EQ(csv.content.substr(0, csv.content.find('\n')).substr(csv.content.find(",q1")), ",q1,q2,q3,q4");
}

}  // namespace
}  // namespace orbitlab::server
