// Benchmarks of the engine's hot paths (not tests: run by hand, report ratios in issue notes).
//   build/tests/orbit_bench --benchmark_min_time=0.5
#include <benchmark/benchmark.h>

#include <cmath>
#include <span>

#include "engine/attitude/full_model.h"
#include "engine/attitude/linear_analysis.h"
#include "engine/environment/atmosphere.h"
#include "engine/environment/gravity.h"
#include "engine/integrate/rk4.h"
#include "engine/environment/spherical_harmonics.h"
#include "engine/core/constants.h"
#include "engine/scenario/orbit_scenario.h"

namespace {

using namespace orbitlab;

void BM_GravityAcceleration(benchmark::State& state) {
  const auto kind = state.range(0) ? environment::GravityKind::kJ2 : environment::GravityKind::kPointMass;
  const auto g = environment::make_gravity(environment::earth_gravity_settings(kind));
  Eigen::Vector3d r(6.0e6, 2.0e6, 2.5e6);
  for (auto _ : state) {
    benchmark::DoNotOptimize(g->acceleration(r));
    r.x() += 1e-3;
  }
}
BENCHMARK(BM_GravityAcceleration)->Arg(0)->Arg(1);

// Target of the engine-foundation issue: 16x16 acceleration <= 1 us per call on this machine.
void BM_SphericalHarmonicAcceleration(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const environment::SphericalHarmonicGravity g(environment::egm96_coefficients(n), n, n);
  Eigen::Vector3d r(6.0e6, 2.0e6, 2.5e6);
  for (auto _ : state) {
    benchmark::DoNotOptimize(g.acceleration(r));
    r.x() += 1e-3;
  }
}
BENCHMARK(BM_SphericalHarmonicAcceleration)->Arg(2)->Arg(8)->Arg(16)->Arg(70);

void BM_SphericalHarmonicGradient(benchmark::State& state) {
  const environment::SphericalHarmonicGravity g(environment::egm96_coefficients(16), 16, 16);
  Eigen::Vector3d r(6.0e6, 2.0e6, 2.5e6);
  for (auto _ : state) {
    benchmark::DoNotOptimize(g.acceleration_gradient(r));
    r.x() += 1e-3;
  }
}
BENCHMARK(BM_SphericalHarmonicGradient);

// One density evaluation, as the force model asks for it (Arg: 0 GOST, 1 NRLMSISE-00, 2 exponential).
void BM_AtmosphereDensity(benchmark::State& state) {
  environment::AtmosphereSettings settings;
  settings.kind = state.range(0) == 0   ? environment::AtmosphereKind::kGost2004
                  : state.range(0) == 1 ? environment::AtmosphereKind::kNrlmsise00
                                        : environment::AtmosphereKind::kExponential;
  const auto atmosphere = environment::make_atmosphere(settings);
  environment::AtmosphereQuery q;
  q.r_ecef_m = Eigen::Vector3d(4.0e6, 3.0e6, 4.2e6).normalized() * 6.79e6;  // ~420 km, seed 000's heights
  q.geodetic_height_m = q.r_ecef_m.norm() - 6.371e6;
  q.utc = time::julian_date({2007, 9, 21, 9, 10, 34.0});
  q.sun_ecef_m = Eigen::Vector3d(1.2e11, -0.9e11, 0.1e11);
  for (auto _ : state) {
    benchmark::DoNotOptimize(atmosphere->density(q));
    q.r_ecef_m.x() += 1.0;
  }
}
BENCHMARK(BM_AtmosphereDensity)->Arg(0)->Arg(1)->Arg(2);

struct NullSink final : scenario::SampleSink {
  void on_columns(const std::vector<scenario::ColumnInfo>&) override {}
  void on_sample(double, std::span<const double> v) override { benchmark::DoNotOptimize(v.data()); }
};
struct NoStop final : scenario::RunControl {
  bool stop_requested() const override { return false; }
  void on_progress(double) override {}
};

// One simulated day of the seed-000 orbit with J2, RK4 at 10 s, samples every 60 s.
void BM_OrbitScenarioOneDay(benchmark::State& state) {
  scenario::OrbitScenarioInput in;
  in.perigee_altitude_km = 400;
  in.apogee_altitude_km = 450;
  in.inclination_deg = 63;
  in.raan_deg = 164;
  in.arg_perigee_deg = 53.5;
  NullSink sink;
  NoStop control;
  for (auto _ : state) {
    benchmark::DoNotOptimize(scenario::run_orbit_scenario(in, {86400, 60}, sink, control));
  }
  state.counters["rk4_steps_per_s"] =
      benchmark::Counter(8640.0 * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_OrbitScenarioOneDay)->Unit(benchmark::kMillisecond);

// Target of the engine-foundation issue: one simulated day of the seed-000 orbit with the 16x16
// field and GOST drag at 1 m accuracy in <= 0.1 s on one core. Accuracy: final position against
// a run with 1 s steps (RK4 converges as h^4, so that reference is ~1e4 times closer).
struct LastState final : scenario::SampleSink {
  std::vector<double> last;
  void on_columns(const std::vector<scenario::ColumnInfo>&) override {}
  void on_sample(double, std::span<const double> v) override { last.assign(v.begin(), v.end()); }
};

scenario::OrbitScenarioInput seed000_full(double step_s) {
  scenario::OrbitScenarioInput in;
  in.perigee_altitude_km = 400;
  in.apogee_altitude_km = 450;
  in.inclination_deg = 63;
  in.raan_deg = 164;
  in.arg_perigee_deg = 53.5;
  in.epoch_utc = "2007-09-21T09:10:34Z";
  in.gravity = scenario::OrbitGravity::kSphericalHarmonics;
  in.gravity_degree = 16;
  scenario::DragInput drag;
  drag.cd_area_over_mass_m2_kg = 1.81e-3;
  in.drag = drag;
  in.step_s = step_s;
  return in;
}

void BM_Seed000FullModelOneDay(benchmark::State& state) {
  const double step = static_cast<double>(state.range(0));
  NoStop control;
  LastState reference, run;
  scenario::run_orbit_scenario(seed000_full(1.0), {86400, 3600}, reference, control);
  for (auto _ : state) {
    scenario::run_orbit_scenario(seed000_full(step), {86400, 3600}, run, control);
  }
  double error_m = 0;
  for (int k = 0; k < 3; ++k) error_m += std::pow(1e3 * (run.last[k] - reference.last[k]), 2);
  state.counters["position_error_m"] = std::sqrt(error_m);
}
BENCHMARK(BM_Seed000FullModelOneDay)->Arg(5)->Arg(10)->Arg(20)->Unit(benchmark::kMillisecond);

// Issue #4 target: the 140-day law-17 run in <= 20 s. One simulated day of it here (RK4, 2 s
// steps, full model); the 140-day time is 140 x this.
void BM_Seed000Law17AttitudeOneDay(benchmark::State& state) {
  environment::AtmosphereSettings gost;
  gost.kind = environment::AtmosphereKind::kGost2004;  // S0's weather: the SpaceWeather defaults
  const orbit::ForceModel forces(orbit::ForceModelSettings{
      orbit::ForceModelSettings::Gravity::kSphericalHarmonics, 16, 16,
      time::julian_date({2007, 9, 21, 9, 10, 34}), orbit::DragSettings{gost, 1.81e-3}, false, false});
  attitude::FullModelSettings settings;
  settings.orbit_rate_rad_s = 1.1251361e-3;
  const auto pitch = attitude::law17_triple_root_gains(attitude::seed000_gyrostat());
  settings.gains.k_h = Eigen::Vector3d(3e-4, pitch.k_h2, 3e-4);
  settings.gains.k_omega = Eigen::Vector3d(78, pitch.k_omega2, 26.16);
  const attitude::FullModel model(forces, settings, attitude::ControlLaw::kLaw17);
  scenario::OrbitScenarioInput orbit_in = seed000_full(10);
  const auto s0 = kepler::state_from_elements(scenario::initial_elements(orbit_in), forces.mu());
  const double e = 0.01 * constants::kDegToRad;
  for (auto _ : state) {
    attitude::Vector18 x = model.initial_state({s0.r_m, s0.v_m_s}, attitude::Angles{0, 0, 0},
                                               Eigen::Vector3d(e, settings.orbit_rate_rad_s + e, e),
                                               Eigen::Vector3d::Zero());
    const auto f = [&](double t, const attitude::Vector18& y) { return model.derivative(t, y); };
    for (double t = 0; t < 86400; t += 2) {
      x = integrate::rk4_step(f, t, x, 2.0);
      attitude::FullModel::orthonormalise(x);
    }
    benchmark::DoNotOptimize(x);
  }
}
BENCHMARK(BM_Seed000Law17AttitudeOneDay)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
