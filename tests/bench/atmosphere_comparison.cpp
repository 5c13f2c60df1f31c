// NRLMSISE-00 beside GOST R 25645.166-2004 on seed 000's orbit (#18 item 5): the numbers of
// docs/atmosphere-nrlmsise00.md, printed as its Markdown tables.
//  1. Density at fixed heights on the equator, night side (LST 4 h) and day side (LST 14 h),
//     S0's space weather (F10.7 = F81 = 150, Ap = 12), S0's epoch.
//  2. The presets orbit-s0-full-8day (GOST) and orbit-s0-nrlmsise00-8day run as the server runs
//     them (JobSpec -> run_spec): wall time, decay, and both densities along the GOST run's track.
//   build/tests/atmosphere_comparison [--days D]
// Not a test: run by hand; the figures go into the doc and the issue note.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <string>
#include <vector>

#include "engine/core/frames.h"
#include "engine/environment/atmosphere.h"
#include "engine/environment/nrlmsise00.h"
#include "engine/orbit/force_model.h"
#include "engine/scenario/orbit_scenario.h"
#include "server/jobs/kinds/orbit_kind.h"
#include "server/jobs/scenario_runner.h"
#include "server/presets.h"
#include "tests/bench/bench_support.h"

namespace {

using namespace orbitlab;
constexpr double kDeg = std::numbers::pi / 180.0;

environment::AtmosphereQuery equator_query(double height_km, double lst_h, const time::JulianDate& utc) {
  // The Sun on the Greenwich meridian in the equator plane; the place at the longitude of LST.
  environment::AtmosphereQuery q;
  const double longitude = (lst_h - 12.0) * 15.0 * kDeg;
  q.r_ecef_m = frames::ecef_from_geodetic({0, longitude, height_km * 1000.0});
  q.geodetic_height_m = height_km * 1000.0;
  q.utc = utc;
  q.sun_ecef_m = Eigen::Vector3d(1.496e11, 0, 0);
  return q;
}

void fixed_heights() {
  environment::SpaceWeather weather;  // S0's: F10.7 = F81 = 150, Ap = 12 (Kp 3-)
  const environment::GostAtmosphere gost(weather);
  const environment::Nrlmsise00Atmosphere msis(weather);
  const time::JulianDate utc = time::julian_date({2007, 9, 21, 12, 0, 0.0});
  std::printf("| height, km | GOST LST 4 h | NRLMSISE-00 LST 4 h | ratio | GOST LST 14 h | NRLMSISE-00 LST 14 h | ratio |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (double h : {150.0, 200.0, 250.0, 300.0, 350.0, 400.0, 450.0, 500.0, 600.0, 800.0, 1000.0}) {
    const auto night = equator_query(h, 4, utc), day = equator_query(h, 14, utc);
    const double gn = gost.density(night), mn = msis.density(night);
    const double gd = gost.density(day), md = msis.density(day);
    std::printf("| %.0f | %.3e | %.3e | %.2f | %.3e | %.3e | %.2f |\n", h, gn, mn, mn / gn, gd, md, md / gd);
  }
}

struct Run {
  bench::KeepingSink sink;
  scenario::RunOutcome outcome;
  double wall_s = 0;
};

double metric(const scenario::RunOutcome& o, const char* name) {
  for (const auto& m : o.summary) {
    if (m.name == name) return m.value;
  }
  return NAN;
}

int column(const bench::KeepingSink& s, const char* name) {
  for (std::size_t i = 0; i < s.columns.size(); ++i) {
    if (s.columns[i].name == name) return static_cast<int>(i);
  }
  std::fprintf(stderr, "no column %s\n", name);
  std::exit(1);
}

void presets(double days) {
  const auto& catalog = server::PresetCatalog::built_in();
  const char* names[] = {"orbit-s0-full-8day", "orbit-s0-nrlmsise00-8day"};
  Run runs[2];
  v1::JobSpec specs[2];
  for (int k = 0; k < 2; ++k) {
    const auto preset = catalog.find(names[k]);
    if (!preset) {
      std::fprintf(stderr, "preset %s is not built in\n", names[k]);
      std::exit(1);
    }
    specs[k] = preset->spec();
    if (days > 0) specs[k].set_duration_s(days * 86400.0);
    bench::NoControl control;
    const auto start = std::chrono::steady_clock::now();
    runs[k].outcome = server::run_spec(specs[k], runs[k].sink, control);
    runs[k].wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }

  std::printf("\n| preset | atmosphere | wall time, s | mean da/dt, km/day | final a, km | final altitude, km |\n");
  std::printf("|---|---|---|---|---|---|\n");
  const char* models[] = {"GOST R 25645.166-2004", "NRLMSISE-00"};
  for (int k = 0; k < 2; ++k) {
    const auto& o = runs[k].outcome;
    std::printf("| %s | %s | %.2f | %.4f | %.3f | %.3f |\n", names[k], models[k], runs[k].wall_s,
                metric(o, "mean_semi_major_axis_rate"), metric(o, "final_semi_major_axis"),
                metric(o, "final_altitude"));
  }
  const double rate_ratio = metric(runs[1].outcome, "mean_semi_major_axis_rate") /
                            metric(runs[0].outcome, "mean_semi_major_axis_rate");

  // Both densities along the GOST run's track (ECI positions every sample).
  const scenario::OrbitScenarioInput in = server::kinds::orbit_input(specs[0].orbit());
  orbit::ForceModelSettings settings = scenario::force_model_settings(in);
  const orbit::ForceModel gost(settings);
  settings.drag->atmosphere.kind = environment::AtmosphereKind::kNrlmsise00;
  const orbit::ForceModel msis(settings);
  const bench::KeepingSink& track = runs[0].sink;
  const int x = column(track, "x"), y = column(track, "y"), z = column(track, "z");
  double sum_g = 0, sum_m = 0, min_ratio = 1e300, max_ratio = 0;
  for (std::size_t i = 0; i < track.rows.size(); ++i) {
    const auto& row = track.rows[i];
    const Eigen::Vector3d r(row[x] * 1000.0, row[y] * 1000.0, row[z] * 1000.0);
    const double g = gost.density(track.abscissa[i], r), m = msis.density(track.abscissa[i], r);
    sum_g += g;
    sum_m += m;
    min_ratio = std::min(min_ratio, m / g);
    max_ratio = std::max(max_ratio, m / g);
  }
  const double n = static_cast<double>(track.rows.size());
  std::printf("\nAlong the GOST run's track (%zu samples): mean density GOST %.3e kg/m^3, NRLMSISE-00 %.3e kg/m^3 "
              "(ratio of means %.3f; sample ratios %.2f..%.2f); ratio of the decay rates %.3f.\n",
              track.rows.size(), sum_g / n, sum_m / n, sum_m / sum_g, min_ratio, max_ratio, rate_ratio);
}

}  // namespace

int main(int argc, char** argv) {
  double days = 0;  // the presets' own 8 days
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--days") && i + 1 < argc) days = std::atof(argv[++i]);
  }
  fixed_heights();
  presets(days);
  return 0;
}
