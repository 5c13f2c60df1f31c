// Benchmarks of the engine's hot paths (not tests: run by hand, report ratios in issue notes).
//   build/tests/orbit_bench --benchmark_min_time=0.5
#include <benchmark/benchmark.h>

#include <cmath>
#include <span>

#include "engine/environment/gravity.h"
#include "engine/environment/spherical_harmonics.h"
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

}  // namespace

BENCHMARK_MAIN();
