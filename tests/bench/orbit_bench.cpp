// Benchmarks of the engine's hot paths (not tests: run by hand, report ratios in issue notes).
//   build/tests/orbit_bench --benchmark_min_time=0.5
#include <benchmark/benchmark.h>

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

}  // namespace

BENCHMARK_MAIN();
