// Benchmark and tolerance study of issue 17, item 2: a seed-001 preset of passive flights (passive,
// theta scan, Monte Carlo, error or perturbation sweep, impulse maintenance) run exactly as the server runs it (JobSpec
// -> run_spec, every unit in turn on one core), once with the seeds' RK4 at 10 s and once with
// inspection.flight.integrator = INTEGRATOR_ADAMS8 (default) or RKF78. Reports from one run: both wall times and
// their ratio, the largest difference of every sample column and of every summary metric (with
// the RK4 value beside it), and how many rows change a 0/1 column (a verdict such as
// t_star_reached).
//   build/tests/s1_campaign_bench --preset s1-mc-circular-a10km [--runs N] [--days D] [--run-to-cap]
//       [--integrator adams8|rkf78|rk4] [--step S] [--rel-tolerance T] [--monitor S] [--dense-only]
//       [--as-is]  (the preset alone, any mode, timed: e.g. the continuous-control tables)
//       [--fixed-riccati]  (a control preset whose SDRE cases set riccati_rel_tolerance, against
//                           the same with S1's RK4 Riccati on the step grid)
//       [--control-flight T]  (a control preset with its flight and nominal by RKF7(8) at relative
//                              tolerance T -- 0: the preset's own -- against RK4 at step_s)
// (--integrator rk4 --step 5: RK4 at half the step on the "dense" side, the scale of what any
// change of integration does to a campaign whose decisions branch on thresholds)
// (The preset as it is, whatever its own integrator, is the comparison's other side only when it
// names none: the RK4 side always runs RK4 at the preset's step_s or 10 s.)
// Not a test: run by hand and report the figures in the issue note.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "server/jobs/scenario_runner.h"
#include "server/presets.h"
#include "tests/bench/bench_support.h"

namespace {

using namespace orbitlab;

using bench::KeepingSink;
using bench::NoControl;

struct Run {
  double seconds = 0;
  KeepingSink samples;
  scenario::RunOutcome outcome;
};

Run run(const v1::JobSpec& spec) {
  Run r;
  NoControl control;
  const auto start = std::chrono::steady_clock::now();
  r.outcome = server::run_spec(spec, r.samples, control);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

bool is_flag_column(const KeepingSink& s, std::size_t column) {
  return std::all_of(s.rows.begin(), s.rows.end(), [&](const auto& row) { return row[column] == 0 || row[column] == 1; });
}

// `rk4` is the reference side (the seeds' method), `dense` the other; the labels name them.
void compare(const Run& rk4, const Run& dense, const char* reference = "RK4", const char* other = "dense") {
  if (rk4.samples.rows.size() != dense.samples.rows.size()) {
    std::printf("rows differ in number: %zu (%s) against %zu (%s); sample columns not compared\n",
                rk4.samples.rows.size(), reference, dense.samples.rows.size(), other);
  } else {
    const std::string largest = std::string("max |") + reference + "|";
    std::printf("%-28s %14s %14s %10s\n", "column", "max |diff|", largest.c_str(), "flags");
    for (std::size_t c = 0; c < rk4.samples.columns.size(); ++c) {
      double worst = 0, scale = 0;
      int flipped = 0;
      const bool flag = is_flag_column(rk4.samples, c);
      for (std::size_t i = 0; i < rk4.samples.rows.size(); ++i) {
        const double a = rk4.samples.rows[i][c], b = dense.samples.rows[i][c];
        worst = std::max(worst, std::abs(a - b));
        scale = std::max(scale, std::abs(a));
        if (flag && a != b) ++flipped;
      }
      const std::string name = rk4.samples.columns[c].name + " [" + rk4.samples.columns[c].unit + "]";
      if (flag) {
        std::printf("%-28s %14.4g %14.4g %7d of %zu changed\n", name.c_str(), worst, scale, flipped, rk4.samples.rows.size());
      } else {
        std::printf("%-28s %14.4g %14.4g\n", name.c_str(), worst, scale);
      }
    }
  }
  std::map<std::string, double> by_name;
  for (const auto& m : dense.outcome.summary) by_name[m.name] = m.value;
  std::printf("\n%-36s %16s %16s %12s\n", "summary metric", reference, other, "rel. diff");
  for (const auto& m : rk4.outcome.summary) {
    const auto it = by_name.find(m.name);
    if (it == by_name.end()) continue;
    const double rel = m.value != 0 ? std::abs(it->second - m.value) / std::abs(m.value) : std::abs(it->second);
    if (rel == 0) continue;  // unchanged metrics are not listed
    std::printf("%-36s %16.8g %16.8g %12.3g  %s\n", m.name.c_str(), m.value, it->second, rel, m.unit.c_str());
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string preset = "s1-mc-circular-a10km";
  int runs = 0;
  double days = 0, tolerance = 0, monitor = 0, step = 0;
  bool run_to_cap = false, dense_only = false, as_is = false, fixed_riccati = false;
  double control_flight = -1;
  std::string integrator = "adams8";
  for (int i = 1; i < argc; ++i) {
    const auto value = [&] {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", argv[i]);
        std::exit(2);
      }
      return argv[++i];
    };
    if (!std::strcmp(argv[i], "--preset")) preset = value();
    else if (!std::strcmp(argv[i], "--runs")) runs = std::atoi(value());
    else if (!std::strcmp(argv[i], "--days")) days = std::atof(value());
    else if (!std::strcmp(argv[i], "--rel-tolerance")) tolerance = std::atof(value());
    else if (!std::strcmp(argv[i], "--monitor")) monitor = std::atof(value());
    else if (!std::strcmp(argv[i], "--step")) step = std::atof(value());
    else if (!std::strcmp(argv[i], "--integrator")) integrator = value();
    else if (!std::strcmp(argv[i], "--run-to-cap")) run_to_cap = true;
    else if (!std::strcmp(argv[i], "--dense-only")) dense_only = true;
    else if (!std::strcmp(argv[i], "--as-is")) as_is = true;
    else if (!std::strcmp(argv[i], "--fixed-riccati")) fixed_riccati = true;
    else if (!std::strcmp(argv[i], "--control-flight")) control_flight = std::atof(value());
    else {
      std::fprintf(stderr, "usage: %s [--preset NAME] [--runs N] [--days D] [--run-to-cap] [--rel-tolerance T] "
                           "[--monitor S] [--integrator adams8|rkf78|rk4] [--step S] [--dense-only] [--as-is] [--fixed-riccati] "
                           "[--control-flight T]\n", argv[0]);
      return 2;
    }
  }
  const auto found = server::PresetCatalog::built_in().find(preset);
  if (!found) {
    std::fprintf(stderr, "no preset %s\n", preset.c_str());
    return 2;
  }
  v1::JobSpec spec = found->spec();
  if (days > 0) spec.set_duration_s(days * 86400);
  auto* inspection = spec.mutable_inspection();
  if (inspection->has_monte_carlo()) {
    if (runs > 0) inspection->mutable_monte_carlo()->set_runs(runs);
    if (run_to_cap) inspection->mutable_monte_carlo()->set_run_to_cap(true);
  }
  if (inspection->has_impulse_maintenance() && runs > 0) {  // the missions with errors of every case
    auto* maintenance = inspection->mutable_impulse_maintenance();
    maintenance->mutable_maintenance()->set_runs(runs);
    for (auto& c : *maintenance->mutable_cases()) {
      if (c.has_maintenance() && c.maintenance().has_runs()) c.mutable_maintenance()->set_runs(runs);
    }
  }
  if (inspection->has_continuous_control() && runs > 0) {  // the navigation runs of every case
    auto* control = inspection->mutable_continuous_control();
    if (control->control().has_navigation_runs()) control->mutable_control()->set_navigation_runs(runs);
    for (auto& c : *control->mutable_cases()) {
      if (c.has_control() && c.control().has_navigation_runs()) c.mutable_control()->set_navigation_runs(runs);
    }
  }
  if (as_is) {  // the preset as the server runs it (any mode), timed once
    const Run once = run(spec);
    std::printf("%s%s: %.3f s\n", preset.c_str(), runs > 0 ? (" runs " + std::to_string(runs)).c_str() : "", once.seconds);
    return 0;
  }
  if (control_flight >= 0) {  // the control flights by RKF7(8) between re-solves against RK4 at step_s
    auto* control = inspection->mutable_continuous_control();
    if (control_flight > 0) {
      for (auto& c : *control->mutable_cases()) c.mutable_control()->clear_flight_rel_tolerance();
      control->mutable_control()->set_flight_rel_tolerance(control_flight);
    }
    const Run dense = run(spec);
    control->mutable_control()->clear_flight_rel_tolerance();
    for (auto& c : *control->mutable_cases()) c.mutable_control()->clear_flight_rel_tolerance();
    const Run rk4 = run(spec);
    std::printf("%s%s: flight by RKF7(8) %.3f s, by RK4 at step_s %.3f s (%.2fx)\n\n", preset.c_str(),
                runs > 0 ? (" runs " + std::to_string(runs)).c_str() : "", dense.seconds, rk4.seconds,
                rk4.seconds / dense.seconds);
    compare(rk4, dense, "RK4 flight", "RKF78 flight");
    return 0;
  }
  if (fixed_riccati) {  // SDRE cases as the preset has them against S1's RK4 Riccati on the grid
    const Run adaptive = run(spec);
    auto* control = inspection->mutable_continuous_control();
    control->mutable_control()->clear_riccati_rel_tolerance();
    for (auto& c : *control->mutable_cases()) c.mutable_control()->clear_riccati_rel_tolerance();
    const Run fixed = run(spec);
    std::printf("%s%s: adaptive Riccati %.3f s, S1's RK4 on the grid %.3f s (%.2fx)\n\n", preset.c_str(),
                runs > 0 ? (" runs " + std::to_string(runs)).c_str() : "", adaptive.seconds, fixed.seconds,
                fixed.seconds / adaptive.seconds);
    compare(fixed, adaptive, "RK4 grid", "adaptive");
    return 0;
  }
  std::printf("%s%s%s, %.1f days\n", preset.c_str(), runs > 0 ? (" runs " + std::to_string(runs)).c_str() : "",
              run_to_cap ? " run to cap" : "", spec.duration_s() / 86400);

  v1::JobSpec dense_spec = spec;
  auto* flight = dense_spec.mutable_inspection()->mutable_flight();
  const bool rkf78 = integrator == "rkf78", other_rk4 = integrator == "rk4";
  flight->set_integrator(rkf78 ? v1::InspectionScenario::Flight::INTEGRATOR_RKF78
                         : other_rk4 ? v1::InspectionScenario::Flight::INTEGRATOR_RK4
                               : v1::InspectionScenario::Flight::INTEGRATOR_ADAMS8);
  flight->clear_step_s();
  if (step > 0) flight->set_step_s(step);
  if (tolerance > 0) flight->set_rel_tolerance(tolerance);
  if (monitor > 0) flight->set_monitor_interval_s(monitor);
  const Run dense = run(dense_spec);
  if (rkf78) {
    std::printf("RKF78 (rel. tolerance %g, monitor %g s): %.3f s\n", tolerance > 0 ? tolerance : 1e-12,
                monitor > 0 ? monitor : 60.0, dense.seconds);
  } else if (other_rk4) {  // the reference of what a step change alone does: RK4 at --step against 10 s
    std::printf("RK4 (step %g s): %.3f s\n", step > 0 ? step : 10.0, dense.seconds);
  } else {
    std::printf("ADAMS8 (step %g s, monitor %g s): %.3f s\n", step > 0 ? step : 40.0, monitor > 0 ? monitor : 60.0,
                dense.seconds);
  }
  if (dense_only) return 0;
  spec.mutable_inspection()->mutable_flight()->clear_integrator();  // RK4
  const Run rk4 = run(spec);
  std::printf("RK4 (step %g s): %.3f s; the other run %.2fx faster\n\n",
              spec.inspection().flight().has_step_s() ? spec.inspection().flight().step_s() : 10.0, rk4.seconds,
              rk4.seconds / dense.seconds);
  compare(rk4, dense);
  return 0;
}
