#pragma once
// Upper-atmosphere density: a small interface (AtmosphereModel), its settings and a factory, with
//  - GOST R 25645.166-2004 (the model S0 uses), from the standard's Tables 1-3;
//  - a static piecewise-exponential model (Vallado Table 8-4) for quick studies.
//  - NRLMSISE-00 (nrlmsise00.h), the model the field's other tools run.
// Heights are geodetic, above the WGS-84 ellipsoid (the standard is referred to the PZ-90
// ellipsoid; the difference, < 2 m, is far below the model's accuracy).

#include <array>
#include <memory>
#include <optional>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "engine/core/time.h"

namespace orbitlab::environment {

// What a density model may look at: where (Earth-fixed and geodetic height), when, and the Sun.
struct AtmosphereQuery {
  Eigen::Vector3d r_ecef_m;
  double geodetic_height_m;
  time::JulianDate utc;
  Eigen::Vector3d sun_ecef_m;  // geocentric Sun in the same Earth-fixed frame
};

class AtmosphereModel {
 public:
  virtual ~AtmosphereModel() = default;
  // kg/m^3. Throws std::domain_error below the model's lowest height.
  virtual double density(const AtmosphereQuery& query) const = 0;
};

// Solar and geomagnetic activity held constant over a run (as S0 does: F10.7 = F81 = 150, Ap = 12).
struct SpaceWeather {
  double f10_7 = 150;  // daily solar flux, sfu
  double f81 = 150;    // 81-day weighted mean, sfu
  double kp = 2.6667;  // daily-mean Kp (Ap 12 = Kp 3-): what GOST reads
  bool kp_is_three_hourly = false;
  double ap = 12;      // daily Ap, nT: what NRLMSISE-00 reads
  // NRLMSISE-00 only: the 3-hour ap history instead of the daily Ap (Nrlmsise00Inputs::ap_history).
  std::optional<std::array<double, 7>> ap_history;
};

// Table A.1: Ap (nT) to Kp, linear between the tabulated thirds; throws outside 0..400.
double kp_from_ap(double ap);

class GostAtmosphere final : public AtmosphereModel {
 public:
  static constexpr std::array<double, 7> kLevels = {75, 100, 125, 150, 175, 200, 250};
  static constexpr double kMinHeight_km = 120.0;
  static constexpr double kMaxHeight_km = 1500.0;

  // The standard's tables as compiled in (engine/environment/data).
  explicit GostAtmosphere(const SpaceWeather& weather);

  // The height polynomials of the standard at one F0 level (what control Tables 4-9 list).
  struct HeightFactors {
    double rho_night;  // rho_n, kg/m^3
    double k0p, k1p, k2p, k3p, k4p;
    double bulge_exponent;  // N of [cos(phi/2)]^N
    double bulge_lag_rad;   // phi1
  };
  HeightFactors factors(double height_km, int level_index) const;
  // Nearest of the seven levels to F81 (ties to the higher one).
  static int level_index(double f81);

  // The standard's density formula with the bulge angle given as cos(phi).
  double density_at(double height_km, double day_of_year, double cos_phi) const;
  double density(const AtmosphereQuery& query) const override;

  // cos(phi), phi = angle between the position and the diurnal bulge apex: the standard's
  // cos(phi) = [z sin(delta) + cos(delta) (x cos(beta) + y sin(beta))]/r,
  // beta = alpha - S - w_E t + phi1 (S + w_E t is the Greenwich sidereal angle), i.e. the Sun's
  // Earth-fixed direction turned east by phi1 about the pole.
  static double cos_bulge_angle(const Eigen::Vector3d& r_ecef, const Eigen::Vector3d& sun_ecef,
                                double bulge_lag_rad);

 private:
  struct Level {
    // [0] = Table 2 (low), [1] = Table 3 (high) coefficients per group; switch heights per group.
    std::array<std::array<double, 7>, 2> a;
    std::array<std::array<double, 5>, 2> b, c, d, e_poly, l;
    std::array<std::array<double, 4>, 2> e_daily, e_three_hour;  // e5..e8, et5..et8
    std::array<double, 3> n;
    double phi1 = 0;
    double switch_a = 0, switch_b = 0, switch_c = 0, switch_d = 0, switch_e = 0, switch_l = 0;
  };
  SpaceWeather weather_;
  std::array<Level, 7> levels_{};
  std::array<double, 9> semiannual_{};  // A0..A8
  double lag_cos_ = 1, lag_sin_ = 0;     // of phi1 at the level of F81
};

class ExponentialAtmosphere final : public AtmosphereModel {
 public:
  ExponentialAtmosphere();
  double density_at(double height_km) const;
  double density(const AtmosphereQuery& query) const override;

 private:
  struct Band {
    double base_km, base_density, scale_height_km;
  };
  std::vector<Band> bands_;
};

enum class AtmosphereKind { kNone, kExponential, kGost2004, kNrlmsise00 };

struct AtmosphereSettings {
  AtmosphereKind kind = AtmosphereKind::kNone;
  SpaceWeather weather;
};

std::unique_ptr<AtmosphereModel> make_atmosphere(const AtmosphereSettings& settings);

}  // namespace orbitlab::environment
