#include "engine/environment/nrlmsise00.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "engine/core/frames.h"
#include "engine/core/time.h"

namespace orbitlab::environment {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

std::vector<std::vector<std::string>> csv(const std::string& path) {
  std::ifstream file(path);
  EXPECT_TRUE(file.good()) << path;
  std::vector<std::vector<std::string>> rows;
  std::string line;
  bool header = true;
  while (std::getline(file, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (header) {
      header = false;
      continue;
    }
    std::vector<std::string> fields;
    std::stringstream in(line);
    std::string field;
    while (std::getline(in, field, ',')) fields.push_back(field);
    rows.push_back(fields);
  }
  return rows;
}

std::string printed(double value, int digits) {
  char text[32];
  std::snprintf(text, sizeof text, "%.*E", digits, value);
  return text;
}

Nrlmsise00Inputs inputs(double doy, double sec, double alt_km, double lat_deg, double lon_deg, double lst_h,
                        double f107a, double f107, double ap) {
  Nrlmsise00Inputs in;
  in.day_of_year = static_cast<int>(doy);
  in.ut_s = sec;
  in.altitude_m = alt_km * 1000.0;
  in.latitude_rad = lat_deg * kDeg;
  in.longitude_rad = lon_deg * kDeg;
  in.local_solar_time_s = lst_h * 3600.0;
  in.f107a_sfu = f107a;
  in.f107_sfu = f107;
  in.ap = ap;
  return in;
}

// The 17 test cases of NRL's distribution (NRLMSISE-00 DOCUMENTATION, "Testing Output"), every
// printed output - 8 number densities, the total mass density (without anomalous O), T_exo and
// T(z) - to all its 7 printed digits: the printed string of our value must be NRL's string.
// Units of the printout: cm^-3, g/cm^3, K.
TEST(Nrlmsise00, ReproducesTheOfficialTestCasesToThePrintedDigits) {
  const auto rows = csv(ORBITLAB_TEST_DATA_DIR "/nrlmsise00_official_test_cases.csv");
  ASSERT_EQ(rows.size(), 17u);
  const Nrlmsise00 model;
  const char* names[] = {"He", "O", "N2", "O2", "Ar", "rho", "H", "N", "anomalous O", "T_exo", "T_alt"};
  for (const auto& r : rows) {
    SCOPED_TRACE("case " + r[0]);
    Nrlmsise00Inputs in = inputs(std::stod(r[1]), std::stod(r[2]), std::stod(r[3]), std::stod(r[4]),
                                 std::stod(r[5]), std::stod(r[6]), std::stod(r[7]), std::stod(r[8]), std::stod(r[9]));
    if (r[10] != "none") in.ap_history = std::array<double, 7>{100, 100, 100, 100, 100, 100, 100};
    const Nrlmsise00Outputs out = model.evaluate(in);
    const double cm3 = 1.0e-6;  // m^-3 -> cm^-3
    const double ours[] = {out.he * cm3, out.o * cm3, out.n2 * cm3, out.o2 * cm3, out.ar * cm3,
                           out.mass_density_kg_m3 / 1000.0, out.h * cm3, out.n * cm3, out.anomalous_o * cm3,
                           out.exospheric_temperature_k, out.temperature_k};
    for (int k = 0; k < 11; ++k) {
      EXPECT_EQ(printed(ours[k], 6), r[11 + k]) << names[k];
    }
  }
}

// A second check on the drag density (with anomalous oxygen, GTD7D) and on the inputs the
// official cases leave fixed: the reference grid computed with NRL's C release (doy 80, equator,
// Greenwich, LST = UT, 100-1000 km x F10.7 70/150/250 x Ap 4/15 x LST 4/14 h), printed to 5
// significant digits; ours must print the same.
TEST(Nrlmsise00, ReproducesTheDragDensityGrid) {
  std::ifstream file(ORBITLAB_TEST_DATA_DIR "/nrlmsise00_reference_grid.csv");
  std::string header;
  while (std::getline(file, header) && header[0] == '#') {
  }
  std::vector<std::string> columns;
  {
    std::stringstream in(header);
    std::string c;
    while (std::getline(in, c, ',')) columns.push_back(c);
  }
  ASSERT_EQ(columns.size(), 13u);
  const auto rows = csv(ORBITLAB_TEST_DATA_DIR "/nrlmsise00_reference_grid.csv");
  ASSERT_EQ(rows.size(), 46u);
  const Nrlmsise00 model;
  int compared = 0;
  for (const auto& r : rows) {
    const double alt = std::stod(r[0]);
    for (std::size_t k = 1; k < columns.size(); ++k) {
      double f = 0, ap = 0, lst = 0;
      ASSERT_EQ(std::sscanf(columns[k].c_str(), "F%lf_Ap%lf_LST%lf", &f, &ap, &lst), 3);
      const Nrlmsise00Outputs out = model.evaluate(inputs(80, lst * 3600, alt, 0, 0, lst, f, f, ap));
      char ours[32];
      std::snprintf(ours, sizeof ours, "%.4e", out.drag_density_kg_m3);
      EXPECT_EQ(ours, r[k]) << columns[k] << " at " << alt << " km";
      ++compared;
    }
  }
  EXPECT_EQ(compared, 46 * 12);
}

TEST(Nrlmsise00, AnomalousOxygenOnlyAddsToTheDragDensity) {
  const Nrlmsise00 model;
  const Nrlmsise00Outputs out = model.evaluate(inputs(172, 29000, 800, 60, -70, 16, 150, 150, 4));
  const double amu_kg = 1.66e-27;
  EXPECT_NEAR(out.drag_density_kg_m3 - out.mass_density_kg_m3, 16 * amu_kg * out.anomalous_o,
              1e-12 * out.drag_density_kg_m3);
  EXPECT_GT(out.anomalous_o, 0);
}

TEST(Nrlmsise00, RefusesHeightsBelowTheGround) {
  const Nrlmsise00 model;
  EXPECT_THROW(model.evaluate(inputs(172, 0, -0.001, 0, 0, 12, 150, 150, 4)), std::domain_error);
  EXPECT_THROW(model.evaluate(inputs(0, 0, 400, 0, 0, 12, 150, 150, 4)), std::domain_error);
}

// The drag model's mapping: time of day, day number, geodetic position, local solar time from
// the Sun's Earth-fixed direction, and the space weather.
TEST(Nrlmsise00Atmosphere, MapsTheQueryOntoTheModelsInputs) {
  SpaceWeather weather;
  weather.f10_7 = 180;
  weather.f81 = 140;
  weather.ap = 27;
  const Nrlmsise00Atmosphere atmosphere(weather);
  const time::JulianDate utc = time::julian_date({2007, 9, 21, 9, 10, 34.0});
  const frames::Geodetic place{51.5 * kDeg, 30 * kDeg, 420e3};
  AtmosphereQuery q;
  q.r_ecef_m = frames::ecef_from_geodetic(place);
  q.geodetic_height_m = 420e3;
  q.utc = utc;
  // The Sun 45 deg west of the place's meridian: 3 h after local noon.
  q.sun_ecef_m = 1.5e11 * Eigen::Vector3d(std::cos(-15 * kDeg), std::sin(-15 * kDeg), 0.1);
  const Nrlmsise00Inputs in = atmosphere.inputs(q);
  EXPECT_EQ(in.day_of_year, 264);
  EXPECT_NEAR(in.ut_s, 9 * 3600 + 10 * 60 + 34.0, 1e-4);
  EXPECT_NEAR(in.latitude_rad, place.latitude_rad, 1e-12);
  EXPECT_NEAR(in.longitude_rad, place.longitude_rad, 1e-12);
  EXPECT_NEAR(in.altitude_m, 420e3, 1e-6);
  EXPECT_NEAR(in.local_solar_time_s, 15 * 3600.0, 1e-6);
  EXPECT_EQ(in.f107_sfu, 180);
  EXPECT_EQ(in.f107a_sfu, 140);
  EXPECT_EQ(in.ap, 27);
  EXPECT_FALSE(in.ap_history);
  EXPECT_DOUBLE_EQ(atmosphere.density(q), Nrlmsise00().evaluate(in).drag_density_kg_m3);

  weather.ap_history = std::array<double, 7>{15, 20, 30, 40, 12, 10, 8};
  EXPECT_TRUE(Nrlmsise00Atmosphere(weather).inputs(q).ap_history);
  EXPECT_NE(Nrlmsise00Atmosphere(weather).density(q), atmosphere.density(q));
}

// The local time wraps: the Sun on the far side of the Earth is midnight, not -12 h.
TEST(Nrlmsise00Atmosphere, LocalSolarTimeStaysWithinTheDay) {
  const Nrlmsise00Atmosphere atmosphere(SpaceWeather{});
  AtmosphereQuery q;
  q.r_ecef_m = frames::ecef_from_geodetic({0, 0, 400e3});
  q.geodetic_height_m = 400e3;
  q.utc = time::julian_date({2020, 1, 1, 0, 0, 0.0});
  q.sun_ecef_m = Eigen::Vector3d(-1.5e11, -1e3, 0);
  const double lst = atmosphere.inputs(q).local_solar_time_s;
  EXPECT_GE(lst, 0);
  EXPECT_LT(lst, 86400);
  EXPECT_NEAR(std::min(lst, 86400 - lst), 0, 1);
  EXPECT_EQ(atmosphere.inputs(q).day_of_year, 1);
  EXPECT_NEAR(atmosphere.inputs(q).ut_s, 0, 1e-4);
}

}  // namespace
}  // namespace orbitlab::environment
