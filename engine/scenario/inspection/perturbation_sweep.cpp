// Figs 2.12, 2.13: per altitude of a circular target, each disturbance alone — J2 for each
// nominal size, the Moon and differential drag for the reference start — as the revolution mean
// of the differential acceleration and as the t* it gives (capped at duration_s).
#include <algorithm>
#include <cmath>
#include <functional>

#include "engine/environment/atmosphere.h"
#include "engine/relative/perturbations.h"
#include "engine/scenario/inspection/modes.h"
#include "engine/scenario/validation.h"

namespace orbitlab::scenario::inspection {

namespace {

using Eigen::Vector3d;

constexpr Interval kEllipseSize_m{0, 1e6, true, false};
constexpr Interval kBallisticDifference_m2_kg{0, 1, true, false};
constexpr Interval kDensity_kg_m3{0, 1e-6};

std::string ellipse_label(double x0) { return "_a" + number(2 * x0 / 1000) + "km"; }  // HCW: a = 2 x0
std::string dsigma_label(double d) { return "_dsigma" + number(d); }

In with_j2(const In& in, bool j2) {
  In out = in;
  out.flight.j2 = j2;
  return out;
}

// A unit is one altitude: row (density, J2 accelerations by size, the Moon's, drag's by Δσ, then
// the t* of each in the same order).
class PerturbationSweepPlan final : public UnitPlan {
 public:
  PerturbationSweepPlan(const In& in, const JobTiming& timing)
      : in_(in),
        sweep_(std::get<In::PerturbationSweep>(in.mode)),
        cap_s_(timing.duration_s),
        j2_field_(forces_of(with_j2(in, true), false)),
        moon_field_(forces_of(with_j2(in, false), true)),
        theta0_(initial_arg_latitude_deg(in)),
        reference_(initial_position(in)),
        settings_(flight_settings(in)),
        sizes_(sweep_.x0_m.size()),
        drags_(sweep_.ballistic_differences_m2_kg.size()) {
    // The J2 size whose t* the drag's is compared with: the one nearest the reference start.
    for (std::size_t k = 1; k < sizes_; ++k) {
      if (std::abs(sweep_.x0_m[k] - reference_.norm()) < std::abs(sweep_.x0_m[nearest_] - reference_.norm())) nearest_ = k;
    }
  }
  int unit_count() const override { return static_cast<int>(sweep_.altitudes_km.size()); }
  void begin(SampleSink& sink) const override {
    sink.on_abscissa({"altitude", "km"});
    std::vector<ColumnInfo> columns = {{"density", "kg/m^3"}};
    for (double x0 : sweep_.x0_m) columns.push_back({"accel_j2" + ellipse_label(x0), "m/s^2"});
    columns.push_back({"accel_moon", "m/s^2"});
    for (double d : sweep_.ballistic_differences_m2_kg) columns.push_back({"accel_drag" + dsigma_label(d), "m/s^2"});
    for (double x0 : sweep_.x0_m) columns.push_back({"t_star_j2" + ellipse_label(x0), "days"});
    columns.push_back({"t_star_moon", "days"});
    for (double d : sweep_.ballistic_differences_m2_kg) columns.push_back({"t_star_drag" + dsigma_label(d), "days"});
    sink.on_columns(columns);
  }
  UnitOutput run_unit(int unit, const std::function<bool()>& stop) const override {
    const double mu = j2_field_.mu();
    const double h_km = sweep_.altitudes_km[static_cast<std::size_t>(unit)];
    In at = in_;
    at.target.perigee_altitude_km = h_km;
    at.target.eccentricity = 0;
    const relative::TargetOrbit target = target_of(at, theta0_);
    const relative::TargetPolar polar = relative::target_polar(target, mu);
    const auto start_at = [&](const Vector3d& rho) {
      return relative::RelativeState{rho, relative::energy_matched_velocity(polar, rho, in_.start.z_velocity_m_s, mu)};
    };
    const double density = sweep_.drag_density_kg_m3.empty() ? environment::ExponentialAtmosphere().density_at(h_km)
                                                           : sweep_.drag_density_kg_m3[static_cast<std::size_t>(unit)];
    const auto t_star_days = [&](const orbit::ForceModel& field, const relative::RelativeState& start) {
      const relative::PassiveFlightResult r = relative::run_passive_flight(
          field, target, start, settings_, cap_s_, cap_s_, true, [&](const relative::PassiveSample&) { return !stop(); });
      return (r.t_star_s ? *r.t_star_s : r.duration_s) / kDay_s;
    };
    std::vector<double> accel_j2(sizes_), t_j2(sizes_), t_drag(drags_), accel_drag(drags_);
    for (std::size_t k = 0; k < sizes_ && !stop(); ++k) {
      const relative::RelativeState start = start_at(Vector3d(sweep_.x0_m[k], 0, 0));
      accel_j2[k] = relative::mean_differential_accelerations(j2_field_, moon_field_, target, start, 10.0).j2_m_s2;
      t_j2[k] = t_star_days(j2_field_, start);
    }
    const relative::RelativeState moon_start = start_at(reference_);
    const double accel_moon =
        relative::mean_differential_accelerations(j2_field_, moon_field_, target, moon_start, 10.0).moon_m_s2;
    const double t_moon = t_star_days(moon_field_, moon_start);
    const relative::RelativeState planar_start = start_at(Vector3d(reference_.x(), reference_.y(), 0));
    const Eigen::Vector4d planar(planar_start.rho_m.x(), planar_start.rho_m.y(), planar_start.rho_dot_m_s.x(),
                                 planar_start.rho_dot_m_s.y());
    for (std::size_t d = 0; d < drags_; ++d) {
      accel_drag[d] = relative::differential_drag_m_s2(density, sweep_.ballistic_differences_m2_kg[d], polar.r_m, mu);
      const relative::PlanarDragFlightResult r = relative::run_planar_drag_flight(
          polar.r_m, mu, planar, accel_drag[d], settings_.threshold, settings_.step_s, cap_s_);
      t_drag[d] = (r.t_star_s ? *r.t_star_s : r.duration_s) / kDay_s;
      accel_drag[d] = std::abs(accel_drag[d]);
    }
    std::vector<double> row = {density};
    row.insert(row.end(), accel_j2.begin(), accel_j2.end());
    row.push_back(accel_moon);
    row.insert(row.end(), accel_drag.begin(), accel_drag.end());
    row.insert(row.end(), t_j2.begin(), t_j2.end());
    row.push_back(t_moon);
    row.insert(row.end(), t_drag.begin(), t_drag.end());
    UnitOutput out;
    out.rows.push_back({h_km, std::move(row)});
    return out;
  }
  RunOutcome merge(const std::vector<UnitOutput>& outputs, SampleSink&) const override {
    RunOutcome out;
    out.summary.push_back({"theta0", theta0_, "deg"});
    out.summary.push_back({"reference_distance", reference_.norm(), "m"});
    out.summary.push_back({"t_star_cap", cap_s_ / kDay_s, "days"});
    if (sizes_ == 0) return out;
    // Where the dominant disturbance changes: the altitude at which drag's t* meets J2's (for the
    // J2 size nearest the reference start), interpolated in log t* between sweep points.
    const std::size_t t_j2_at = 1 + sizes_ + 1 + drags_, t_drag_at = t_j2_at + sizes_ + 1;
    for (std::size_t d = 0; d < drags_; ++d) {
      std::vector<double> g;  // log10 t*_drag - log10 t*_J2
      for (const UnitOutput& o : outputs) {
        const std::vector<double>& row = o.rows.front().values;
        g.push_back(std::log10(row[t_drag_at + d]) - std::log10(row[t_j2_at + nearest_]));
      }
      for (std::size_t a = 1; a < g.size(); ++a) {
        if ((g[a - 1] < 0) != (g[a] < 0)) {
          const double h0 = sweep_.altitudes_km[a - 1], h1 = sweep_.altitudes_km[a];
          out.summary.push_back({"drag_j2_crossover" + dsigma_label(sweep_.ballistic_differences_m2_kg[d]),
                                 h0 + (0 - g[a - 1]) / (g[a] - g[a - 1]) * (h1 - h0), "km"});
          break;
        }
      }
    }
    return out;
  }

 private:
  In in_;
  In::PerturbationSweep sweep_;
  double cap_s_;
  orbit::ForceModel j2_field_, moon_field_;
  double theta0_;
  Vector3d reference_;
  relative::PassiveFlightSettings settings_;
  std::size_t sizes_, drags_, nearest_ = 0;
};

}  // namespace

void validate_perturbation_sweep(const In& in, const JobTiming& timing, const JobLimits& limits, Errors& errors) {
  const auto& sweep = std::get<In::PerturbationSweep>(in.mode);
  const auto finite = [](double v) { return std::isfinite(v); };
  const double step = flight_cost_step_s(in);
  validate_capped_sweep(timing, limits, "the cap on each t*", "a perturbation sweep samples altitudes", errors);
  const auto& h = sweep.altitudes_km;
  if (h.empty() || h.size() > 1000) errors.push_back({"inspection.perturbation_sweep.altitudes_km", "list 1 to 1000 altitudes"});
  require_each_in(errors, "inspection.perturbation_sweep.altitudes_km", h, kCircularTargetAltitude_km, "km");
  require(errors, "inspection.perturbation_sweep.altitudes_km", std::is_sorted(h.begin(), h.end(), std::less_equal<>()),
          "altitudes must increase");
  if (sweep.x0_m.size() > 100) errors.push_back({"inspection.perturbation_sweep.x0_m", "at most 100 sizes"});
  require_each_in(errors, "inspection.perturbation_sweep.x0_m", sweep.x0_m, kEllipseSize_m, "m");
  if (sweep.ballistic_differences_m2_kg.size() > 100) {
    errors.push_back({"inspection.perturbation_sweep.ballistic_differences_m2_kg", "at most 100 values"});
  }
  require_each_in(errors, "inspection.perturbation_sweep.ballistic_differences_m2_kg", sweep.ballistic_differences_m2_kg,
                  kBallisticDifference_m2_kg, "m^2/kg");
  require(errors, "inspection.perturbation_sweep.drag_density_kg_m3",
          sweep.drag_density_kg_m3.empty() || sweep.drag_density_kg_m3.size() == h.size(),
          "give one density per altitude, or none for the exponential model");
  require_each_in(errors, "inspection.perturbation_sweep.drag_density_kg_m3", sweep.drag_density_kg_m3, kDensity_kg_m3, "kg/m^3");
  if (finite(timing.duration_s) && timing.duration_s > 0 &&
      static_cast<double>(h.size()) * static_cast<double>(sweep.x0_m.size() + 2) * timing.duration_s / step >
          limits.max_integration_steps) {
    errors.push_back({"inspection.flight.step_s", "the sweep needs more integration steps than the server allows"});
  }
}

std::unique_ptr<UnitPlan> plan_perturbation_sweep(const In& in, const JobTiming& timing) {
  return std::make_unique<PerturbationSweepPlan>(in, timing);
}

}  // namespace orbitlab::scenario::inspection
