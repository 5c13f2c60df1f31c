#include "server/api/result_export.h"

#include <gtest/gtest.h>

#include <sstream>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "engine/core/frames.h"
#include "engine/core/kepler.h"
#include "engine/core/time.h"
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

int column(const v1::Result& result, const std::string& name) {
  for (int k = 0; k < result.columns_size(); ++k) {
    if (result.columns(k).name() == name) return k;
  }
  ADD_FAILURE() << "no column " << name;
  return 0;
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
  EXPECT_EQ(lines[0], "CCSDS_AEM_VERS = 2.0");
  const auto has = [&](const std::string& line) {
    return std::find(lines.begin(), lines.end(), line) != lines.end();
  };
  EXPECT_TRUE(has("REF_FRAME_A = EME2000"));
  EXPECT_TRUE(has("REF_FRAME_B = SC_BODY_1"));
  EXPECT_FALSE(has("ATTITUDE_DIR = A2B"));  // ADM 2: A to B always, scalar last always
  EXPECT_FALSE(has("QUATERNION_TYPE = LAST"));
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
  const int q1 = column(result, "q1");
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
  EXPECT_EQ(lines.front(), "CCSDS_AEM_VERS = 2.0");
}

// The quaternions of the data lines, epoch dropped.
std::vector<Eigen::Quaterniond> aem_quaternions(const std::string& aem) {
  std::vector<Eigen::Quaterniond> out;
  const std::vector<std::string> lines = lines_of(aem);
  auto it = std::find(lines.begin(), lines.end(), "DATA_START");
  for (++it; it != lines.end() && *it != "DATA_STOP"; ++it) {
    std::istringstream row(*it);
    std::string epoch;
    double x, y, z, w;
    row >> epoch >> x >> y >> z >> w;
    out.emplace_back(w, x, y, z);
  }
  return out;
}

// MOD is the engine's own quaternion; EME2000 and GCRF rotate it by the precession (and bias) to
// the job's epoch: R(q_EME2000) = P^T R(q_MOD), a 2007 epoch being ~0.1 deg from J2000.
TEST(AemExport, FramesRotateTheEngineQuaternion) {
  v1::Result result;
  const v1::Job job = attitude_job(result);
  const auto mod = aem_quaternions(result_aem(job, result, "2026-12-13T00:00:00", ExportFrame::kMod));
  const auto eme = aem_quaternions(result_aem(job, result, "2026-12-13T00:00:00", ExportFrame::kEme2000));
  const auto gcrf = aem_quaternions(result_aem(job, result, "2026-12-13T00:00:00", ExportFrame::kGcrf));
  ASSERT_EQ(mod.size(), static_cast<std::size_t>(result.samples_size()));
  const int q1 = column(result, "q1");
  const Eigen::Matrix3d to_eme2000 = engine_frame_to(ExportFrame::kEme2000, job.spec().attitude().orbit().epoch_utc());
  const Eigen::Matrix3d to_gcrf = engine_frame_to(ExportFrame::kGcrf, job.spec().attitude().orbit().epoch_utc());
  EXPECT_NEAR(Eigen::AngleAxisd(to_eme2000).angle() * 180 / 3.14159265358979323846, 0.1, 0.01);  // 7.7 years of 50.3"
  for (std::size_t k = 0; k < mod.size(); ++k) {
    const auto& v = result.samples(static_cast<int>(k)).values();
    const Eigen::Quaterniond engine(v[q1 + 3], v[q1], v[q1 + 1], v[q1 + 2]);
    EXPECT_NEAR(mod[k].coeffs().dot(engine.coeffs()), 1, 1e-11) << k;
    EXPECT_NEAR((eme[k].toRotationMatrix() - to_eme2000 * engine.toRotationMatrix()).cwiseAbs().maxCoeff(), 0, 1e-11) << k;
    EXPECT_NEAR((gcrf[k].toRotationMatrix() - to_gcrf * engine.toRotationMatrix()).cwiseAbs().maxCoeff(), 0, 1e-11) << k;
    if (k > 0) {
      EXPECT_GT(eme[k].coeffs().dot(eme[k - 1].coeffs()), 0.99) << k;  // the sign stays continuous
    }
  }
}

v1::Job orbit_job(v1::Result& result) {
  v1::Job job;
  job.set_id("j-oem");
  job.set_kind("orbit");
  *job.mutable_spec() = PresetCatalog::built_in().find("orbit-leo-j2-1day")->spec();
  job.mutable_spec()->set_duration_s(3600);
  job.mutable_spec()->set_sample_interval_s(600);
  CollectingSink sink(result);
  NoStop control;
  run_spec(job.spec(), sink, control);
  return job;
}

// OEM 3.0: the keywords in the standard's order, comments only after the version line, after
// META_START and before the data; each data line the engine's state turned into REF_FRAME.
TEST(OemExport, KeywordOrderAndStatesInTheChosenFrame) {
  v1::Result result;
  v1::Job job = orbit_job(result);
  job.mutable_spec()->set_object_id("1998-067A");
  for (const ExportFrame frame : {ExportFrame::kEme2000, ExportFrame::kGcrf, ExportFrame::kMod}) {
    const std::vector<std::string> lines = lines_of(result_oem(job, result, "2026-12-13T00:00:00", frame));
    std::vector<std::string> keys;
    std::vector<std::string> data;
    for (const std::string& line : lines) {
      if (line.empty()) continue;
      const std::size_t eq = line.find(" = ");
      if (line.rfind("COMMENT", 0) == 0) {
        keys.push_back("COMMENT");
      } else if (eq != std::string::npos) {
        keys.push_back(line.substr(0, eq));
      } else if (line == "META_START" || line == "META_STOP") {
        keys.push_back(line);
      } else {
        data.push_back(line);
      }
    }
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());  // runs of comments as one
    std::vector<std::string> expected = {"CCSDS_OEM_VERS", "COMMENT",   "CREATION_DATE", "ORIGINATOR", "META_START",
                                         "COMMENT",        "OBJECT_NAME", "OBJECT_ID",   "CENTER_NAME", "REF_FRAME"};
    if (frame == ExportFrame::kMod) expected.push_back("REF_FRAME_EPOCH");
    for (const char* k : {"TIME_SYSTEM", "START_TIME", "STOP_TIME", "INTERPOLATION", "INTERPOLATION_DEGREE", "META_STOP", "COMMENT"}) {
      expected.push_back(k);
    }
    EXPECT_EQ(keys, expected) << export_frame_name(frame);
    EXPECT_EQ(lines[0], "CCSDS_OEM_VERS = 3.0");
    EXPECT_NE(std::find(lines.begin(), lines.end(), std::string("REF_FRAME = ") + export_frame_name(frame)), lines.end());
    EXPECT_NE(std::find(lines.begin(), lines.end(), "OBJECT_ID = 1998-067A"), lines.end());
    EXPECT_NE(std::find(lines.begin(), lines.end(), "OBJECT_NAME = orbit-leo-j2-1day"), lines.end());
    EXPECT_NE(lines[1].find("RK4 at 10 s, J2"), std::string::npos) << lines[1];
    ASSERT_EQ(data.size(), static_cast<std::size_t>(result.samples_size()));
    const Eigen::Matrix3d back = engine_frame_to(frame, job.spec().orbit().epoch_utc()).transpose();
    for (std::size_t k = 0; k < data.size(); ++k) {
      std::istringstream row(data[k]);
      std::string epoch;
      Eigen::Vector3d r, v;
      row >> epoch >> r[0] >> r[1] >> r[2] >> v[0] >> v[1] >> v[2];
      ASSERT_FALSE(row.fail()) << data[k];
      const auto& values = result.samples(static_cast<int>(k)).values();
      // km and km/s, printed to 1e-9 km and 1e-12 km/s
      EXPECT_NEAR((back * r - Eigen::Vector3d(values[0], values[1], values[2])).norm(), 0, 1e-8) << data[k];
      EXPECT_NEAR((back * v - Eigen::Vector3d(values[3], values[4], values[5])).norm(), 0, 1e-11) << data[k];
      if (frame != ExportFrame::kMod) {
        EXPECT_GT((back * r - r).norm(), 1.0);  // ~0.1 deg at 7000 km
      }
    }
  }
}

TEST(OemExport, ObjectIdDefaultsToTheJobId) {
  v1::Result result;
  const v1::Job job = orbit_job(result);
  const std::vector<std::string> lines = lines_of(result_oem(job, result, "2026-12-13T00:00:00"));
  EXPECT_NE(std::find(lines.begin(), lines.end(), "OBJECT_ID = j-oem"), lines.end());
  EXPECT_NE(std::find(lines.begin(), lines.end(), "REF_FRAME = EME2000"), lines.end());
}

// CZML: a document packet whose clock spans the samples, then the spacecraft with positions in
// "INERTIAL" = GCRF (metres, seconds from the epoch) that turn back into the engine's frame, and
// for an attitude job the orientation against the Earth-fixed axes (the engine's GMST rotation).
TEST(CzmlExport, PositionsInGcrfAndOrientationAgainstTheEarthFixedAxes) {
  for (const bool attitude : {false, true}) {
    v1::Result result;
    const v1::Job job = attitude ? attitude_job(result) : orbit_job(result);
    const nlohmann::json czml = nlohmann::json::parse(result_czml(job, result));
    ASSERT_TRUE(czml.is_array());
    ASSERT_EQ(czml.size(), 2u);
    EXPECT_EQ(czml[0]["id"], "document");
    EXPECT_EQ(czml[0]["version"], "1.0");
    EXPECT_EQ(czml[0]["clock"]["interval"], attitude ? "2007-09-21T09:10:34.000Z/2007-09-21T11:10:34.000Z"
                                                      : "2007-09-21T09:10:34.000Z/2007-09-21T10:10:34.000Z");
    const nlohmann::json& craft = czml[1];
    EXPECT_EQ(craft["id"], job.id());
    EXPECT_EQ(craft["position"]["referenceFrame"], "INERTIAL");
    const std::string epoch = job.spec().has_attitude() ? job.spec().attitude().orbit().epoch_utc() : job.spec().orbit().epoch_utc();
    const Eigen::Matrix3d back = engine_frame_to(ExportFrame::kGcrf, epoch).transpose();
    const auto& cartesian = craft["position"]["cartesian"];
    ASSERT_EQ(cartesian.size(), 4u * result.samples_size());
    const int x = column(result, "x");
    for (int k = 0; k < result.samples_size(); ++k) {
      const auto& v = result.samples(k).values();
      EXPECT_DOUBLE_EQ(cartesian[4 * k].get<double>(), result.samples(k).t_s());
      const Eigen::Vector3d r(cartesian[4 * k + 1].get<double>(), cartesian[4 * k + 2].get<double>(), cartesian[4 * k + 3].get<double>());
      EXPECT_NEAR((back * r / 1e3 - Eigen::Vector3d(v[x], v[x + 1], v[x + 2])).norm(), 0, 1e-9) << k;
    }
    EXPECT_EQ(craft.contains("orientation"), attitude);
    if (!attitude) continue;
    // The position columns of the full model: its altitude column is |r| - R_e.
    const auto& first = result.samples(0).values();
    EXPECT_NEAR(Eigen::Vector3d(first[x], first[x + 1], first[x + 2]).norm() - 6378.137, first[column(result, "altitude")], 1e-6);
    const auto& q = craft["orientation"]["unitQuaternion"];
    ASSERT_EQ(q.size(), 5u * result.samples_size());
    const int q1 = column(result, "q1");
    const double theta0 = time::greenwich_mean_sidereal_angle_rad(time::julian_date(time::parse_iso8601(epoch)));
    for (int k = 0; k < result.samples_size(); ++k) {
      const auto& v = result.samples(k).values();
      const Eigen::Quaterniond fixed(q[5 * k + 4].get<double>(), q[5 * k + 1].get<double>(), q[5 * k + 2].get<double>(),
                                     q[5 * k + 3].get<double>());
      const Eigen::Quaterniond engine(v[q1 + 3], v[q1], v[q1 + 1], v[q1 + 2]);
      const double theta = theta0 + frames::kEarthRotationRate_rad_s * result.samples(k).t_s();
      Eigen::Matrix3d to_fixed;
      to_fixed << std::cos(theta), std::sin(theta), 0, -std::sin(theta), std::cos(theta), 0, 0, 0, 1;
      EXPECT_NEAR((fixed.toRotationMatrix() - to_fixed * engine.toRotationMatrix()).cwiseAbs().maxCoeff(), 0, 1e-12) << k;
    }
  }
}

TEST(CzmlExport, RefusedForJobsWithoutAnInertialOrbit) {
  v1::Result result;
  const v1::Job simplified = attitude_job(result, v1::AttitudeScenario::MODEL_SIMPLIFIED);
  EXPECT_THROW(result_czml(simplified, result), JobError);
}

// The summary as CSV: every metric a row with its structure, fields quoted as RFC 4180 wants.
TEST(SummaryCsv, OneRowAMetricWithItsStructure) {
  v1::Result result;
  v1::Metric* plain = result.add_summary();
  plain->set_name("delta_v_lqr_n6");
  plain->set_value(0.0625);
  plain->set_unit("m/s");
  plain->set_group("lqr_n6");
  plain->set_quantity("delta_v");
  v1::Metric* bin = result.add_summary();
  bin->set_name("t_star_histogram3");
  bin->set_value(12);
  bin->set_series("t_star_histogram");
  bin->set_index(3);
  v1::Metric* named = result.add_summary();
  named->set_name("ended_by");
  named->set_value(3);
  named->set_value_name("keep-out sphere, \"1 km\"");
  v1::Metric* flag = result.add_summary();
  flag->set_name("t_star_reached");
  flag->set_value_kind(v1::METRIC_VALUE_KIND_FLAG);
  v1::Metric* bound = result.add_summary();
  bound->set_name("t_star");
  bound->set_value(30);
  bound->set_unit("days");
  bound->set_value_kind(v1::METRIC_VALUE_KIND_LOWER_BOUND);
  v1::Metric* point = result.add_summary();
  point->set_name("t_star_cdf_0.25d");
  point->set_value(0.5);
  point->set_series("t_star_cdf");
  point->set_index(0);
  point->set_at(0.25);
  point->set_at_unit("days");
  EXPECT_EQ(result_summary_csv(result),
            "name,value,unit,group,quantity,series,index,value_name,value_kind,at,at_unit\n"
            "delta_v_lqr_n6,0.0625,m/s,lqr_n6,delta_v,,,,number,,\n"
            "t_star_histogram3,12,,,,t_star_histogram,3,,number,,\n"
            "ended_by,3,,,,,,\"keep-out sphere, \"\"1 km\"\"\",number,,\n"
            "t_star_reached,0,,,,,,,flag,,\n"
            "t_star,30,days,,,,,,lower_bound,,\n"
            "t_star_cdf_0.25d,0.5,,,,t_star_cdf,0,,number,0.25,days\n");
}

// One spelling of units in column names (README "Results").
TEST(CsvExport, UnitTokensHaveOneSpelling) {
  EXPECT_EQ(csv_unit_token("km/s"), "km_per_s");
  EXPECT_EQ(csv_unit_token("m/s^2"), "m_per_s2");
  EXPECT_EQ(csv_unit_token("kg/m^3"), "kg_per_m3");
  EXPECT_EQ(csv_unit_token("N m s"), "Nms");
  EXPECT_EQ(csv_unit_token("N m"), "Nm");
  EXPECT_EQ(csv_unit_token("deg/day"), "deg_per_day");
  EXPECT_EQ(csv_unit_token("1"), "nd");
  EXPECT_EQ(csv_unit_token(""), "nd");
}

TEST(CsvExport, AResultByAbscissaHasNoUtcColumn) {
  v1::Result result;
  result.mutable_abscissa()->set_name("theta0");
  result.mutable_abscissa()->set_unit("deg");
  v1::Column* column = result.add_columns();
  column->set_name("t_star");
  column->set_unit("days");
  v1::Sample* sample = result.add_samples();
  sample->set_t_s(45);
  sample->add_values(1.5);
  EXPECT_EQ(result_csv(result, "2023-01-30T00:00:00Z"), "theta0_deg,t_star_days\n45,1.5\n");
  // Every CSV column name is an identifier: letters, digits and underscores only.
  result.mutable_columns(0)->set_unit("N m s");
  const std::string head = result_csv(result).substr(0, result_csv(result).find('\n'));
  EXPECT_EQ(head.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_,"), std::string::npos) << head;
}

TEST(TextExport, ChoosesContentTypeAndFileName) {
  v1::Result result;
  const v1::Job job = attitude_job(result);
  EXPECT_EQ(export_result("aem", job, result).content_type, "application/ccsds-aem");
  EXPECT_EQ(export_result("aem", job, result).filename, "j-aem.aem");
  const TextExport csv = export_result("csv", job, result);
  EXPECT_EQ(csv.content_type, "text/csv");
  EXPECT_EQ(csv.content.substr(0, csv.content.find('\n')).substr(csv.content.find(",q1")),
            ",q1_nd,q2_nd,q3_nd,q4_nd,x_km,y_km,z_km,vx_km_per_s,vy_km_per_s,vz_km_per_s");
  // The full model's samples are instants after the orbit's epoch.
  EXPECT_EQ(csv.content.substr(0, 16), "t_s,utc_iso8601,");
  EXPECT_NE(csv.content.find("\n0,2007-09-21T09:10:34.000Z,"), std::string::npos);
  EXPECT_NE(csv.content.find("\n7200,2007-09-21T11:10:34.000Z,"), std::string::npos);
  // The simplified model's circular orbit has no calendar: no UTC column.
  v1::Result simplified;
  const v1::Job circular = attitude_job(simplified, v1::AttitudeScenario::MODEL_SIMPLIFIED);
  EXPECT_EQ(export_result("csv", circular, simplified).content.find("utc_iso8601"), std::string::npos);
  EXPECT_EQ(export_result("czml", job, result).content_type, "application/json");
  EXPECT_EQ(export_result("czml", job, result).filename, "j-aem.czml");
  EXPECT_EQ(export_result("summary_csv", job, result).filename, "j-aem-summary.csv");
  EXPECT_EQ(export_result("summary_csv", job, result).content_type, "text/csv");
}

}  // namespace
}  // namespace orbitlab::server
