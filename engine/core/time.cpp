#include "engine/core/time.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "engine/core/constants.h"

namespace orbitlab::time {

namespace {

// (UTC Julian date at 0h of the day it takes effect, TAI - UTC from then), IERS Bulletin C.
constexpr std::array<std::pair<double, double>, 28> kLeapSeconds = {{
    {2441317.5, 10}, {2441499.5, 11}, {2441683.5, 12}, {2442048.5, 13}, {2442413.5, 14},
    {2442778.5, 15}, {2443144.5, 16}, {2443509.5, 17}, {2443874.5, 18}, {2444239.5, 19},
    {2444786.5, 20}, {2445151.5, 21}, {2445516.5, 22}, {2446247.5, 23}, {2447161.5, 24},
    {2447892.5, 25}, {2448257.5, 26}, {2448804.5, 27}, {2449169.5, 28}, {2449534.5, 29},
    {2450083.5, 30}, {2450630.5, 31}, {2451179.5, 32}, {2453736.5, 33}, {2454832.5, 34},
    {2456109.5, 35}, {2457204.5, 36}, {2457754.5, 37},
}};

}  // namespace

JulianDate JulianDate::normalised(double day, double fraction) {
  const double whole = std::floor(fraction);
  return {day + whole, fraction - whole};
}

JulianDate JulianDate::plus_seconds(double seconds) const {
  return normalised(day, fraction + seconds / kSecondsPerDay);
}

JulianDate julian_date(const CalendarDate& d) {
  int y = d.year, m = d.month;
  if (m <= 2) {
    y -= 1;
    m += 12;
  }
  const int a = static_cast<int>(std::floor(y / 100.0));
  const int b = 2 - a + static_cast<int>(std::floor(a / 4.0));
  const double day = std::floor(365.25 * (y + 4716)) + std::floor(30.6001 * (m + 1)) + d.day + b -
                     1524.5;
  const double fraction = (d.hour * 3600.0 + d.minute * 60.0 + d.second) / kSecondsPerDay;
  return JulianDate::normalised(day, fraction);
}

CalendarDate calendar_date(const JulianDate& jd) {
  // Meeus ch. 7, on the date part; the time of day comes from the fraction separately.
  double z = std::floor(jd.day + 0.5);
  double f = (jd.day + 0.5 - z) + jd.fraction;
  z += std::floor(f);
  f -= std::floor(f);
  double a = z;
  if (z >= 2299161) {
    const double alpha = std::floor((z - 1867216.25) / 36524.25);
    a = z + 1 + alpha - std::floor(alpha / 4);
  }
  const double b = a + 1524;
  const double c = std::floor((b - 122.1) / 365.25);
  const double dd = std::floor(365.25 * c);
  const double e = std::floor((b - dd) / 30.6001);
  CalendarDate out;
  out.day = static_cast<int>(b - dd - std::floor(30.6001 * e));
  out.month = static_cast<int>(e < 14 ? e - 1 : e - 13);
  out.year = static_cast<int>(out.month > 2 ? c - 4716 : c - 4715);
  double seconds = f * kSecondsPerDay;
  out.hour = static_cast<int>(seconds / 3600);
  seconds -= out.hour * 3600.0;
  out.minute = static_cast<int>(seconds / 60);
  out.second = seconds - out.minute * 60.0;
  return out;
}

int day_of_year(const JulianDate& jd) {
  // Julian day number of the civil day (its noon), combined as calendar_date does.
  const double whole = std::floor(jd.day + 0.5);
  const long long day_number =
      static_cast<long long>(whole) + static_cast<long long>(std::floor((jd.day + 0.5 - whole) + jd.fraction));
  // Days since 0000-03-01 in eras of 400 years; the year starts in March so that the leap
  // day falls last.
  const long long z = day_number - 1721120;  // JDN of 0000-03-01
  const long long era = (z >= 0 ? z : z - 146096) / 146097;
  const long long day_of_era = z - era * 146097;
  const long long year_of_era = (day_of_era - day_of_era / 1460 + day_of_era / 36524 - day_of_era / 146096) / 365;
  const long long day_of_march_year = day_of_era - (365 * year_of_era + year_of_era / 4 - year_of_era / 100);
  const long long civil_year = year_of_era + era * 400 + (day_of_march_year >= 306 ? 1 : 0);
  const bool leap = (civil_year % 4 == 0 && civil_year % 100 != 0) || civil_year % 400 == 0;
  // 1 March is day 60 (61 in a leap year); January and February close the March year.
  const long long from_january = day_of_march_year >= 306 ? day_of_march_year - 306
                                                           : day_of_march_year + 59 + (leap ? 1 : 0);
  return static_cast<int>(from_january) + 1;
}

double tai_minus_utc_s(const JulianDate& utc) {
  const double t = utc.total();
  if (t < kLeapSeconds.front().first) {
    throw std::out_of_range("UTC before 1972-01-01 has no leap-second offset in this model");
  }
  double offset = kLeapSeconds.front().second;
  for (const auto& [start, value] : kLeapSeconds) {
    if (t >= start) offset = value;
  }
  return offset;
}

JulianDate utc_to_tt(const JulianDate& utc) {
  return utc.plus_seconds(tai_minus_utc_s(utc) + kTTMinusTAI_s);
}

JulianDate tt_to_utc(const JulianDate& tt) {
  // The offset is constant except within a leap second of a step; one correction converges.
  JulianDate guess = tt.plus_seconds(-(37.0 + kTTMinusTAI_s));
  guess = tt.plus_seconds(-(tai_minus_utc_s(guess) + kTTMinusTAI_s));
  return tt.plus_seconds(-(tai_minus_utc_s(guess) + kTTMinusTAI_s));
}

JulianDate moscow_decree_to_utc(const CalendarDate& moscow_time) {
  return julian_date(moscow_time).plus_seconds(-kMoscowDecreeOffset_s);
}

double julian_centuries_tt(const JulianDate& tt) {
  return tt.days_since_j2000() / kDaysPerJulianCentury;
}

double greenwich_mean_sidereal_angle_rad(const JulianDate& ut1) {
  // Vallado eq. 3-47: theta_GMST [s] = 67310.54841 + (876600 h + 8640184.812866 s) T
  //                                    + 0.093104 T^2 - 6.2e-6 T^3, T in Julian centuries of UT1.
  // The 876600 h T term is split off exactly (whole turns) to keep precision.
  const double days = ut1.days_since_j2000();
  const double t = days / kDaysPerJulianCentury;
  const double seconds = 67310.54841 + 8640184.812866 * t + 0.093104 * t * t - 6.2e-6 * t * t * t;
  // 876600 h * T = 876600 * 3600 / 36525 s per day of UT1 = 86400 s/day: whole turns plus the
  // fraction of the current day.
  const double day_fraction = std::fmod(days, 1.0);
  const double turns = seconds / kSecondsPerDay + day_fraction;
  double angle = 2 * constants::kPi * (turns - std::floor(turns));
  if (angle < 0) angle += 2 * constants::kPi;
  return angle;
}

CalendarDate parse_iso8601(const std::string& text) {
  CalendarDate d;
  int consumed = 0;
  char zone = 0;
  const int fields = std::sscanf(text.c_str(), "%4d-%2d-%2dT%2d:%2d:%lf%n%c", &d.year, &d.month,
                                 &d.day, &d.hour, &d.minute, &d.second, &consumed, &zone);
  const bool ended = fields == 6 && static_cast<std::size_t>(consumed) == text.size();
  const bool zulu = fields == 7 && zone == 'Z' && static_cast<std::size_t>(consumed) + 1 == text.size();
  if ((!ended && !zulu) || d.month < 1 || d.month > 12 || d.day < 1 || d.day > 31 || d.hour < 0 ||
      d.hour > 23 || d.minute < 0 || d.minute > 59 || d.second < 0 || d.second >= 61) {
    throw std::invalid_argument("expected a UTC time as YYYY-MM-DDTHH:MM:SS[.fff][Z], got \"" +
                                text + "\"");
  }
  return d;
}

std::string format_iso8601(const CalendarDate& d, int decimals) {
  char buffer[64];
  const int width = decimals > 0 ? 3 + decimals : 2;
  std::snprintf(buffer, sizeof buffer, "%04d-%02d-%02dT%02d:%02d:%0*.*f", d.year, d.month, d.day,
                d.hour, d.minute, width, decimals, d.second);
  return buffer;
}

std::string format_iso8601(const JulianDate& jd, int decimals) {
  const double scale = std::pow(10.0, decimals);
  const JulianDate normal = JulianDate::normalised(jd.day, jd.fraction);
  const double ticks = std::round(normal.fraction * kSecondsPerDay * scale);
  const JulianDate rounded = JulianDate::normalised(normal.day, ticks / (kSecondsPerDay * scale));
  CalendarDate date = calendar_date(rounded);
  date.second = std::round(date.second * scale) / scale;
  return format_iso8601(date, decimals);
}

}  // namespace orbitlab::time
