#pragma once
// Time scales and dates. A JulianDate is kept as two doubles (whole days + fraction) so that
// sub-millisecond resolution survives at JD ~ 2.46e6.
// Models (documented choices, not ephemeris quality):
//  - UTC -> TAI by the IERS leap-second table (1972 onwards); TT = TAI + 32.184 s.
//  - UT1 is taken equal to UTC (|UT1 - UTC| < 0.9 s, i.e. < 14" of Earth rotation).
//  - Greenwich mean sidereal time: IAU 1982 expression (Aoki et al. 1982), as in Vallado,
//    "Fundamentals of Astrodynamics", eq. 3-47.
//  - Moscow decree time (S0 quotes its epoch in it) = UTC + 3 h.

#include <string>

namespace orbitlab::time {

inline constexpr double kSecondsPerDay = 86400.0;
inline constexpr double kJulianDateJ2000 = 2451545.0;
inline constexpr double kDaysPerJulianCentury = 36525.0;
inline constexpr double kTTMinusTAI_s = 32.184;
inline constexpr double kMoscowDecreeOffset_s = 3.0 * 3600.0;

struct JulianDate {
  double day = 0;       // whole or half days; the epoch part
  double fraction = 0;  // days, |fraction| < 1 after normalisation
  double total() const { return day + fraction; }
  // Days since J2000.0 (2000-01-01 12:00 in the same scale), without losing the fraction.
  double days_since_j2000() const { return (day - kJulianDateJ2000) + fraction; }
  JulianDate plus_seconds(double seconds) const;
  static JulianDate normalised(double day, double fraction);
};

struct CalendarDate {
  int year = 2000;
  int month = 1;
  int day = 1;
  int hour = 0;
  int minute = 0;
  double second = 0;
};

// Proleptic Gregorian calendar <-> Julian date (Meeus, "Astronomical Algorithms", ch. 7).
JulianDate julian_date(const CalendarDate& date);
CalendarDate calendar_date(const JulianDate& jd);
// Day of the year (1 = 1 January) of the calendar day containing jd: integer arithmetic only
// (days to civil date, H. Hinnant's algorithm), cheap enough for a force model's derivative.
int day_of_year(const JulianDate& jd);

// TAI - UTC in seconds at a UTC instant; throws std::out_of_range before 1972-01-01.
double tai_minus_utc_s(const JulianDate& utc);
JulianDate utc_to_tt(const JulianDate& utc);
JulianDate tt_to_utc(const JulianDate& tt);

// Moscow decree time (UTC+3) to UTC.
JulianDate moscow_decree_to_utc(const CalendarDate& moscow_time);

// Julian centuries of TT since J2000.0.
double julian_centuries_tt(const JulianDate& tt);

// Greenwich mean sidereal angle in [0, 2 pi) at a UT1 instant (IAU 1982).
double greenwich_mean_sidereal_angle_rad(const JulianDate& ut1);

// Parses "YYYY-MM-DDTHH:MM:SS[.fff][Z]" (UTC); throws std::invalid_argument otherwise.
CalendarDate parse_iso8601(const std::string& text);
std::string format_iso8601(const CalendarDate& date, int decimals = 3);
// A Julian date as "YYYY-MM-DDTHH:MM:SS.fff", rounded to `decimals` first so that 59.9996 s
// never prints as "60.000".
std::string format_iso8601(const JulianDate& jd, int decimals = 3);

}  // namespace orbitlab::time
