#pragma once
// NRLMSISE-00 (Picone, Hedin, Drob, Aikin 2002, JGR 107(A12) 1468): temperature and composition
// of the neutral atmosphere from the ground to the exosphere. Written from the model's published
// description - Hedin 1987 (JGR 92, 4649) for the thermosphere: the Bates-Walker temperature
// profile, diffusive and mixed densities joined at the turbopause, and the expansion G(L) in
// spherical harmonics, local time, season, UT and solar/geomagnetic activity; Hedin 1991
// (JGR 96, 1159) for the spline temperature profiles below 120 km; Picone et al. 2002 for
// what NRLMSISE-00 adds (anomalous oxygen, O2 departure from diffusive equilibrium) - with NRL's
// coefficient tables compiled in (engine/environment/data/nrlmsise00, provenance in its README).
//
// Inside, the model works in its own units (km, degrees, hours, CGS densities) and its own
// rounded constants (pi/180 = 1.74533e-2 ...), so that it reproduces NRL's printed outputs; the
// interface is SI.

#include <array>
#include <memory>
#include <optional>

#include "engine/environment/atmosphere.h"

namespace orbitlab::environment {

struct Nrlmsise00Inputs {
  int day_of_year = 1;  // 1..366
  double ut_s = 0;      // seconds of the UT day
  double altitude_m = 0;  // geodetic
  double latitude_rad = 0;  // geodetic
  double longitude_rad = 0;  // east
  double local_solar_time_s = 0;  // local apparent solar time, seconds of the solar day
  double f107_sfu = 150;   // daily F10.7 of the previous day
  double f107a_sfu = 150;  // 81-day mean of the daily F10.7, centred on this day
  double ap = 4;           // daily Ap
  // Instead of the daily Ap, the 3-hour history (the model's switch 9 = -1):
  // [0] daily Ap, [1] the 3-hour ap of this interval, [2], [3], [4] those 3, 6, 9 h before,
  // [5] the mean of the eight 3-hour values 12-33 h before, [6] of those 36-57 h before.
  std::optional<std::array<double, 7>> ap_history;
};

struct Nrlmsise00Outputs {
  // Number densities, m^-3.
  double he = 0, o = 0, n2 = 0, o2 = 0, ar = 0, h = 0, n = 0;
  double anomalous_o = 0;  // hot oxygen, a few % of the mass above ~600 km (Picone et al. 2002)
  // kg/m^3: the model's total mass density (He..N, without anomalous oxygen, NRL's GTD7) and
  // the one to use for drag, with anomalous oxygen (GTD7D).
  double mass_density_kg_m3 = 0;
  double drag_density_kg_m3 = 0;
  double exospheric_temperature_k = 0;
  double temperature_k = 0;  // at the altitude
};

class Nrlmsise00 {
 public:
  // Parses the compiled-in tables; throws std::logic_error if one has the wrong shape.
  Nrlmsise00();
  // Throws std::domain_error below the ground or for an input outside the model's domain.
  Nrlmsise00Outputs evaluate(const Nrlmsise00Inputs& in) const;

  struct Tables;

 private:
  std::shared_ptr<const Tables> tables_;
};

// NRLMSISE-00 as a drag model. The space weather maps onto the model's inputs as: F10.7 -> the
// previous day's daily flux, F81 -> the 81-day centred mean, Ap -> the daily Ap, or the 7-element
// 3-hour history when given; all held constant over the run. The time of day enters twice, as UT
// and as local apparent solar time from the Sun's Earth-fixed direction.
class Nrlmsise00Atmosphere final : public AtmosphereModel {
 public:
  explicit Nrlmsise00Atmosphere(const SpaceWeather& weather);
  Nrlmsise00Inputs inputs(const AtmosphereQuery& query) const;
  double density(const AtmosphereQuery& query) const override;

 private:
  Nrlmsise00 model_;
  SpaceWeather weather_;
};

}  // namespace orbitlab::environment
