// Benchmark of issues 4 and 17: the preset s0-law17-140day (full model, law (17), 140 days) on
// one core, run exactly as the server does (JobSpec -> run_spec). Reports, from one run:
//  - wall time and peak memory (getrusage) of the preset as it is (multi-rate: the orbit on
//    RKF7(8), the attitude on RK4), and of S0's single coupled RK4 at the same step (the
//    former default) -- the before/after ratio;
//  - the attitude's error against a reference (multi-rate, orbit at rel. tolerance 1e-13,
//    attitude at half the step), for the preset and for the coupled RK4, next to the coupled
//    run's step-halving differences (the accuracy reported before, which it must stay within);
//  - the orbit: the multi-rate track at the preset's tolerance and the RK4 orbit against a tight
//    RKF7(8) reference of the same force model (rel. tolerance 1e-14), worst position error per day.
//   build/tests/s0_law17_140day_bench [--days D] [--step S] [--rel-tolerance T] [--profile] [--orbit-only]
// (--profile: the preset's run alone, for perf; --orbit-only: the orbit comparison alone.)
// Not a test: run by hand and report the figures in the issue note.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "engine/orbit/greenwich_track.h"
#include "engine/scenario/orbit_scenario.h"
#include "server/jobs/kinds/orbit_kind.h"
#include "server/jobs/scenario_runner.h"
#include "server/presets.h"
#include "tests/bench/bench_support.h"

namespace {

using namespace orbitlab;

using bench::KeepingSink;  // the reference run keeps every sample
using bench::NoControl;

// Keeps nothing (timing and memory of the run alone).
class NullSink final : public scenario::SampleSink {
 public:
  void on_columns(const std::vector<scenario::ColumnInfo>&) override {}
  void on_sample(double, std::span<const double>) override { ++count; }
  std::size_t count = 0;
};

// Compares each sample with the reference as it arrives; holds no history of its own.
class ComparingSink final : public scenario::SampleSink {
 public:
  explicit ComparingSink(const KeepingSink& reference) : reference_(reference) {}
  void on_columns(const std::vector<scenario::ColumnInfo>& c) override {
    max_difference.assign(c.size(), 0.0);
    max_value.assign(c.size(), 0.0);
  }
  void on_sample(double, std::span<const double> values) override {
    const std::vector<double>& ref = reference_.rows.at(count_++);
    for (std::size_t i = 0; i < values.size(); ++i) {
      max_difference[i] = std::max(max_difference[i], std::abs(values[i] - ref[i]));
      max_value[i] = std::max(max_value[i], std::abs(values[i]));
    }
  }
  std::vector<double> max_difference, max_value;

 private:
  const KeepingSink& reference_;
  std::size_t count_ = 0;
};

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

long peak_rss_kib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss;
}


struct Timed {
  double seconds;
  scenario::RunOutcome outcome;
};

Timed run_timed(const v1::JobSpec& spec, scenario::SampleSink& sink) {
  NoControl control;
  const auto start = std::chrono::steady_clock::now();
  scenario::RunOutcome outcome = server::run_spec(spec, sink, control);
  return {seconds_since(start), std::move(outcome)};
}

// Worst position difference per day between the multi-rate track (at `tolerance`) or the RK4
// orbit and a tight RKF7(8) track, sampled every 60 s.
void report_orbit(const v1::OrbitScenario& orbit_spec, double days, double rk4_step, double tolerance) {
  const scenario::OrbitScenarioInput in = server::kinds::orbit_input(orbit_spec);
  const orbit::ForceModel forces(scenario::force_model_settings(in));
  const kepler::CartesianState eci = kepler::state_from_elements(scenario::initial_elements(in), forces.mu());
  const Eigen::Matrix3d m = forces.eci_to_ecef(0);
  const Eigen::Vector3d earth_rate(0, 0, frames::kEarthRotationRate_rad_s);
  orbit::Vector6 greenwich;
  greenwich << m * eci.r_m, m * eci.v_m_s - earth_rate.cross(m * eci.r_m);
  integrate::EmbeddedRk78Settings settings;
  settings.abs_tolerance = 1e-9;
  settings.rel_tolerance = tolerance;
  settings.initial_step = orbit_spec.has_step_s() ? orbit_spec.step_s() : 10.0;
  orbit::GreenwichTrack track(forces, greenwich, settings);
  settings.rel_tolerance = 1e-14;
  settings.abs_tolerance = 1e-12;
  orbit::GreenwichTrack reference(forces, greenwich, settings);
  orbit::IntegratorSettings rk4;
  rk4.step_s = rk4_step;
  orbit::CenterOfMassPropagator coupled(forces, orbit::Formulation::kGreenwich, {eci.r_m, eci.v_m_s}, rk4);
  double worst_track = 0, worst_rk4 = 0;
  const auto start = std::chrono::steady_clock::now();
  const double end_s = days * 86400;
  for (double t = 60; t <= end_s + 1e-6; t += 60) {
    while (coupled.time() < t) coupled.step(t);
    Eigen::Vector3d r, v, r_ref, v_ref;
    track.at(t, r, v);
    reference.at(t, r_ref, v_ref);
    const Eigen::Vector3d r_ref_eci = forces.eci_to_ecef(t).transpose() * r_ref;
    worst_track = std::max(worst_track, (r - r_ref).norm());
    worst_rk4 = std::max(worst_rk4, (coupled.state_at(t).r - r_ref_eci).norm());
  }
  std::printf("orbit against RKF7(8) at rel. tolerance 1e-14 (%zu steps, %.2f s for the three orbits):\n",
              reference.steps(), seconds_since(start));
  std::printf("  multi-rate track, rel. tolerance %.0e: %zu steps (%zu rejected), mean %.1f s, worst |dr| %.3g m = %.3g m per day\n",
              tolerance, track.steps(), track.rejected_steps(), end_s / track.steps(), worst_track, worst_track / days);
  std::printf("  RK4 at %.3g s (the coupled run's orbit): worst |dr| %.3g m = %.3g m per day\n", rk4_step, worst_rk4,
              worst_rk4 / days);
}

}  // namespace

int main(int argc, char** argv) {
  double days = 140;
  double step_override = 0, tolerance = 0;
  bool profile = false, orbit_only = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--profile")) profile = true;
    else if (!std::strcmp(argv[i], "--orbit-only")) orbit_only = true;
    else if (i + 1 < argc && !std::strcmp(argv[i], "--days")) days = std::atof(argv[++i]);
    else if (i + 1 < argc && !std::strcmp(argv[i], "--step")) step_override = std::atof(argv[++i]);
    else if (i + 1 < argc && !std::strcmp(argv[i], "--rel-tolerance")) tolerance = std::atof(argv[++i]);
  }
  const auto preset = server::PresetCatalog::built_in().find("s0-law17-140day");
  if (!preset) {
    std::fprintf(stderr, "preset s0-law17-140day is not built in\n");
    return 1;
  }
  v1::JobSpec spec = preset->spec();
  spec.set_duration_s(days * 86400.0);
  if (step_override > 0) spec.mutable_attitude()->set_step_s(step_override);
  if (tolerance > 0) spec.mutable_attitude()->mutable_orbit()->set_rel_tolerance(tolerance);
  const double step = spec.attitude().has_step_s() ? spec.attitude().step_s() : 2.0;
  const v1::OrbitScenario& orbit_spec = spec.attitude().orbit();
  if (orbit_spec.integrator() != v1::OrbitScenario::INTEGRATOR_RKF78) {
    std::fprintf(stderr, "the preset's orbit is not on RKF78: nothing multi-rate to measure\n");
    return 1;
  }
  const double orbit_tolerance = orbit_spec.has_rel_tolerance() ? orbit_spec.rel_tolerance() : 1e-12;
  if (const auto errors = server::validate_spec(spec, {}); !errors.empty()) {
    std::fprintf(stderr, "invalid spec: %s\n", server::describe_errors(errors).c_str());
    return 1;
  }
  v1::JobSpec coupled_spec = spec;
  coupled_spec.mutable_attitude()->mutable_orbit()->set_integrator(v1::OrbitScenario::INTEGRATOR_RK4);
  coupled_spec.mutable_attitude()->mutable_orbit()->clear_rel_tolerance();
  v1::JobSpec halved_spec = coupled_spec;
  halved_spec.mutable_attitude()->set_step_s(step / 2);
  v1::JobSpec reference_spec = spec;
  reference_spec.mutable_attitude()->set_step_s(step / 2);
  reference_spec.mutable_attitude()->mutable_orbit()->set_rel_tolerance(1e-13);

  if (orbit_only) {
    report_orbit(orbit_spec, days, step, orbit_tolerance);
    return 0;
  }
  // The preset first, keeping nothing: its time and the process's peak memory so far.
  NullSink null_sink;
  const Timed multi_rate = run_timed(spec, null_sink);
  const long multi_rate_rss_kib = peak_rss_kib();
  if (profile) {
    std::printf("multi-rate run: %.2f s, peak RSS %.1f MiB\n", multi_rate.seconds, multi_rate_rss_kib / 1024.0);
    return 0;
  }
  KeepingSink coupled;
  const Timed coupled_run = run_timed(coupled_spec, coupled);
  ComparingSink halving(coupled);
  run_timed(halved_spec, halving);
  KeepingSink reference;
  run_timed(reference_spec, reference);
  ComparingSink preset_error(reference), coupled_error(reference);
  run_timed(spec, preset_error);
  run_timed(coupled_spec, coupled_error);

  std::printf("s0-law17-140day over %.1f days, attitude RK4 step %.3g s, %zu samples\n", days, step, null_sink.count);
  std::printf("wall time: multi-rate (orbit RKF7(8) rel. tolerance %.0e) %.2f s; coupled RK4 %.2f s; ratio %.2f\n",
              orbit_tolerance, multi_rate.seconds, coupled_run.seconds, multi_rate.seconds / coupled_run.seconds);
  std::printf("simulated seconds per second: %.3g\n", days * 86400 / multi_rate.seconds);
  std::printf("peak RSS after the multi-rate run: %.1f MiB\n", multi_rate_rss_kib / 1024.0);
  std::printf("max over all samples of |x - reference| (multi-rate, orbit 1e-13, step %.3g s), and the coupled\n"
              "run's |x(h) - x(h/2)|, the accuracy reported before:\n", step / 2);
  for (std::size_t i = 0; i < coupled.columns.size(); ++i) {
    const double d = preset_error.max_difference[i], halving_d = halving.max_difference[i];
    std::printf("  %-8s %-6s max |x| %-9.4g preset %-10.3g coupled RK4 %-10.3g step halving %-10.3g %s\n",
                coupled.columns[i].name.c_str(), coupled.columns[i].unit.c_str(), halving.max_value[i], d,
                coupled_error.max_difference[i], halving_d, d <= halving_d ? "within" : "OUTSIDE");
  }
  for (const auto& m : multi_rate.outcome.summary) std::printf("  summary %s = %.6g %s\n", m.name.c_str(), m.value, m.unit.c_str());
  report_orbit(orbit_spec, days, step, orbit_tolerance);
  return 0;
}
