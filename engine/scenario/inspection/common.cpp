#include "engine/scenario/inspection/common.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "engine/core/constants.h"
#include "engine/core/time.h"

namespace orbitlab::scenario::inspection {

using constants::kDegToRad;
using constants::kRadToDeg;
using Eigen::Vector3d;

std::string number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g", v);
  return buffer;
}

bool finite3(const std::vector<double>& v) {
  return v.size() == 3 && std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

relative::TargetOrbit target_of(const In& in, double arg_latitude_deg) {
  relative::TargetOrbit o;
  o.perigee_altitude_m = in.target.perigee_altitude_km * 1e3;
  o.eccentricity = in.target.eccentricity;
  o.inclination_rad = in.target.inclination_deg * kDegToRad;
  o.raan_rad = in.target.raan_deg * kDegToRad;
  o.arg_perigee_rad = in.target.arg_perigee_deg * kDegToRad;
  o.arg_latitude_rad = arg_latitude_deg * kDegToRad;
  return o;
}

double initial_arg_latitude_deg(const In& in) {
  if (!in.target.critical_argument) return in.target.arg_latitude_deg;
  return relative::critical_arguments_of_latitude(in.target.inclination_deg * kDegToRad).at(*in.target.critical_argument - 1) * kRadToDeg;
}

Vector3d initial_position(const In& in) {
  return in.start.position_m.empty() ? Vector3d(5000, 0, 0)
                                       : Vector3d(in.start.position_m[0], in.start.position_m[1], in.start.position_m[2]);
}

relative::RelativeState initial_state(const In& in, const relative::TargetPolar& p, double mu) {
  const Vector3d rho = initial_position(in);
  switch (in.start.velocity) {
    case In::Start::Velocity::kHill: return {rho, relative::hill_velocity(p, rho)};
    case In::Start::Velocity::kGiven:
      return {rho, Vector3d(in.start.velocity_m_s[0], in.start.velocity_m_s[1], in.start.velocity_m_s[2])};
    case In::Start::Velocity::kEnergyMatched: break;
  }
  return {rho, relative::energy_matched_velocity(p, rho, in.start.z_velocity_m_s, mu)};
}

orbit::ForceModel forces_of(const In& in, bool moon) {
  orbit::ForceModelSettings s;
  s.gravity = in.flight.j2 ? orbit::ForceModelSettings::Gravity::kJ2 : orbit::ForceModelSettings::Gravity::kPointMass;
  s.epoch_utc = time::julian_date(time::parse_iso8601(in.flight.epoch_utc.empty() ? kS1MoonEpochUtc : in.flight.epoch_utc));
  s.moon = moon;
  s.moon_ephemeris = orbit::ForceModelSettings::MoonEphemeris::kTwoBodyS1;
  return orbit::ForceModel(s);
}

double flight_step_s(const In& in) {
  return in.flight.step_s.value_or(in.flight.integrator == In::Flight::Integrator::kAdams8 ? kDefaultAdamsStep_s
                                                                                        : kDefaultInspectionStep_s);
}

double flight_cost_step_s(const In& in) {
  return in.flight.integrator == In::Flight::Integrator::kRkf78 ? kDefaultInspectionStep_s : flight_step_s(in);
}

relative::PassiveFlightSettings flight_settings(const In& in) {
  relative::PassiveFlightSettings s;
  s.step_s = flight_step_s(in);
  if (in.flight.threshold) s.threshold = *in.flight.threshold;  // the default is PassiveFlightSettings's (1.5)
  s.integrator = in.flight.integrator == In::Flight::Integrator::kRkf78    ? relative::FlightIntegrator::kRkf78
                 : in.flight.integrator == In::Flight::Integrator::kAdams8 ? relative::FlightIntegrator::kAdams8
                                                                           : relative::FlightIntegrator::kRk4;
  if (in.flight.rel_tolerance) s.rel_tolerance = *in.flight.rel_tolerance;
  if (in.flight.monitor_interval_s) s.monitor_interval_s = *in.flight.monitor_interval_s;
  s.measure = in.flight.deformation == In::Flight::Deformation::kCentreDrift      ? relative::DeformationMeasure::kCentreDrift
              : in.flight.deformation == In::Flight::Deformation::kRevolutionSize ? relative::DeformationMeasure::kRevolutionSize
                                                                   : relative::DeformationMeasure::kAuto;
  return s;
}

const std::vector<ColumnInfo> kRelativeColumns = {
    {"x", "m"}, {"y", "m"}, {"z", "m"}, {"x_dot", "m/s"}, {"y_dot", "m/s"}, {"z_dot", "m/s"}, {"distance", "m"}};

std::vector<double> relative_row(const relative::RelativeState& rel) {
  return {rel.rho_m.x(),       rel.rho_m.y(),       rel.rho_m.z(),      rel.rho_dot_m_s.x(),
          rel.rho_dot_m_s.y(), rel.rho_dot_m_s.z(), rel.rho_m.norm()};
}

void add_initial_conditions(std::vector<SummaryMetric>& m, double theta0_deg, const relative::RelativeState& rel,
                            const relative::TargetPolar& p) {
  m.push_back({"theta0", theta0_deg, "deg"});
  m.push_back({"x_dot0", rel.rho_dot_m_s.x(), "m/s"});
  m.push_back({"y_dot0", rel.rho_dot_m_s.y(), "m/s"});
  m.push_back({"z_dot0", rel.rho_dot_m_s.z(), "m/s"});
  m.push_back({"y_dot0_hill", relative::hill_velocity(p, rel.rho_m).y(), "m/s"});
}

std::vector<Vector3d> starts_of(const In& in, const std::vector<double>& positions_m) {
  if (positions_m.empty()) return {initial_position(in)};
  std::vector<Vector3d> starts;
  for (std::size_t k = 0; k + 2 < positions_m.size(); k += 3) {
    starts.emplace_back(positions_m[k], positions_m[k + 1], positions_m[k + 2]);
  }
  return starts;
}

void add_distribution_points(std::vector<SummaryMetric>& m, const std::vector<double>& days,
                             std::initializer_list<double> at_days, const std::string& stem, const std::string& suffix) {
  int point = 0;
  for (double d : at_days) {
    const auto below = std::count_if(days.begin(), days.end(), [d](double v) { return v <= d; });
    SummaryMetric f = series_element(stem + "_" + number(d) + "d" + suffix, static_cast<double>(below) / days.size(), "", stem, point++);
    f.at = d;
    f.at_unit = "days";
    m.push_back(f);
  }
}

std::string start_label(const Vector3d& rho) {
  std::string label;
  const char* axes[] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    if (rho[k] != 0) label += std::string("_") + axes[k] + number(rho[k] / 1000) + "km";
  }
  return label;
}

TrialSetup::TrialSetup(const In& in)
    : forces(forces_of(in, in.flight.moon)),
      theta0_deg(initial_arg_latitude_deg(in)),
      target(target_of(in, theta0_deg)),
      polar(relative::target_polar(target, forces.mu())),
      start(initial_state(in, polar, forces.mu())),
      settings(flight_settings(in)) {}

CaseUnits::CaseUnits(const std::vector<int>& runs_per_case, int runs_per_unit) : cases_(runs_per_case.size()) {
  for (std::size_t k = 0; k < runs_per_case.size(); ++k) {
    const UnitRanges runs{std::max(0, runs_per_case[k]), runs_per_unit};
    for (int b = 0; b < runs.units(); ++b) batches_.push_back({k, runs.first(b), runs.size(b)});
  }
}

std::vector<std::size_t> CaseUnits::batches_of(std::size_t k) const {
  std::vector<std::size_t> units;
  for (std::size_t b = 0; b < batches_.size(); ++b) {
    if (batches_[b].case_index == k) units.push_back(cases_ + b);
  }
  return units;
}

void case_table_row(const std::vector<UnitOutput>& outputs, std::size_t cases, std::size_t per_case, std::size_t j,
                    std::vector<double>& row) {
  row.resize(cases * per_case);
  for (std::size_t k = 0; k < cases; ++k) {
    const std::vector<double>& block = outputs[k].series[0];
    std::copy(block.begin() + static_cast<long>(j * per_case), block.begin() + static_cast<long>((j + 1) * per_case),
              row.begin() + static_cast<long>(k * per_case));
  }
}

bool validate_scan_range(const In::ScanRange& scan, const std::string& path, std::vector<FieldError>& errors) {
  const bool valid = std::isfinite(scan.step_deg) && scan.step_deg > 0 && std::isfinite(scan.start_deg) &&
                     std::isfinite(scan.last_deg()) && scan.last_deg() >= scan.start_deg &&
                     (scan.last_deg() - scan.start_deg) / scan.step_deg <= 3600;
  if (!valid) errors.push_back({path + ".step_deg", "needs start_deg <= end_deg, a positive step and at most 3600 points"});
  return valid;
}

void validate_capped_sweep(const JobTiming& timing, const JobLimits& limits, const std::string& cap, const std::string& samples,
                           std::vector<FieldError>& errors) {
  if (!std::isfinite(timing.duration_s) || timing.duration_s <= 0 || timing.duration_s > limits.max_duration_s) {
    errors.push_back({"duration_s", "must be a positive number of seconds within the server limit: " + cap});
  }
  if (timing.sample_interval_s != 0) errors.push_back({"sample_interval_s", samples + ", not time; leave it unset"});
}

}  // namespace orbitlab::scenario::inspection
