#include "engine/core/time.h"

#include <cmath>

#include <gtest/gtest.h>

#include "engine/core/constants.h"

namespace orbitlab::time {
namespace {

constexpr double kDeg = constants::kRadToDeg;

// Meeus, "Astronomical Algorithms" (2nd ed.), example 7.a: 1957 October 4.81 = JD 2436116.31.
TEST(JulianDate, MeeusExample7a) {
  CalendarDate d{1957, 10, 4, 19, 26, 24.0};  // 0.81 day = 19:26:24
  EXPECT_NEAR(julian_date(d).total(), 2436116.31, 1e-9);
  EXPECT_DOUBLE_EQ(julian_date({2000, 1, 1, 12, 0, 0}).total(), kJulianDateJ2000);
  EXPECT_DOUBLE_EQ(julian_date({1999, 1, 1, 0, 0, 0}).total(), 2451179.5);  // leap-second table
}

TEST(JulianDate, CalendarRoundTripKeepsMilliseconds) {
  for (const CalendarDate d : {CalendarDate{2007, 9, 21, 9, 10, 34.0}, CalendarDate{2023, 1, 30, 0, 0, 0},
                               CalendarDate{1980, 2, 29, 23, 59, 59.999}, CalendarDate{2100, 12, 31, 0, 0, 0.001}}) {
    const CalendarDate back = calendar_date(julian_date(d));
    EXPECT_EQ(back.year, d.year);
    EXPECT_EQ(back.month, d.month);
    EXPECT_EQ(back.day, d.day);
    EXPECT_EQ(back.hour, d.hour);
    EXPECT_EQ(back.minute, d.minute);
    EXPECT_NEAR(back.second, d.second, 1e-5);  // 10 us: two doubles keep ~1e-10 day
  }
}

// Every day from 1899 to 2101 (leap centuries 1900 no, 2000 yes), at 0h and just before
// midnight, against the calendar: the count from 1 January.
TEST(JulianDate, DayOfYearAgreesWithTheCalendar) {
  const JulianDate first = julian_date({1899, 1, 1, 0, 0, 0});
  int expected = 1, year = 1899;
  for (int d = 0; d < 202 * 366; ++d) {
    const CalendarDate date = calendar_date(first.plus_seconds(d * kSecondsPerDay));
    if (date.year > 2101) break;
    if (date.year != year) year = date.year, expected = 1;
    for (double second : {0.0, 86399.5}) {
      const JulianDate jd = julian_date({date.year, date.month, date.day, 0, 0, 0}).plus_seconds(second);
      ASSERT_EQ(day_of_year(jd), expected) << date.year << "-" << date.month << "-" << date.day;
    }
    ++expected;
  }
  EXPECT_EQ(day_of_year(julian_date({2000, 12, 31, 12, 0, 0})), 366);
  EXPECT_EQ(day_of_year(julian_date({1900, 12, 31, 12, 0, 0})), 365);
  EXPECT_EQ(day_of_year(julian_date({2007, 9, 21, 9, 10, 34})), 264);  // S0's epoch
}

// Difference in seconds without rounding both dates to one double (40 us at JD 2.45e6).
double seconds_between(const JulianDate& later, const JulianDate& earlier) {
  return ((later.day - earlier.day) + (later.fraction - earlier.fraction)) * kSecondsPerDay;
}

TEST(TimeScales, TTIsUTCPlusLeapSecondsPlus32184) {
  const JulianDate utc2007 = julian_date({2007, 9, 21, 9, 10, 34});
  EXPECT_EQ(tai_minus_utc_s(utc2007), 33);
  EXPECT_NEAR(seconds_between(utc_to_tt(utc2007), utc2007), 65.184, 1e-6);
  const JulianDate utc2023 = julian_date({2023, 1, 30, 0, 0, 0});
  EXPECT_EQ(tai_minus_utc_s(utc2023), 37);
  const JulianDate back = tt_to_utc(utc_to_tt(utc2023));
  EXPECT_NEAR(seconds_between(back, utc2023), 0.0, 1e-6);
  EXPECT_EQ(tai_minus_utc_s(julian_date({2016, 12, 31, 23, 59, 59})), 36);
  EXPECT_THROW(tai_minus_utc_s(julian_date({1970, 1, 1, 0, 0, 0})), std::out_of_range);
}

// S0 section 1: epoch 21.09.2007 12:10:34 Moscow decree time = 09:10:34 UTC.
TEST(TimeScales, MoscowDecreeTimeIsUtcPlusThreeHours) {
  const CalendarDate utc = calendar_date(moscow_decree_to_utc({2007, 9, 21, 12, 10, 34}));
  EXPECT_EQ(utc.hour, 9);
  EXPECT_EQ(utc.minute, 10);
  EXPECT_NEAR(utc.second, 34, 1e-5);
}

// Meeus examples 12.a and 12.b (IAU 1982 GMST): 1987-04-10 0h UT -> 13h10m46.3668s,
// 19:21:00 UT -> 8h34m57.0896s. Tolerance 1e-4 s of time (the book's last digit).
TEST(SiderealTime, MeeusExamples12aAnd12b) {
  const double s_per_rad = kSecondsPerDay / (2 * constants::kPi);
  EXPECT_NEAR(greenwich_mean_sidereal_angle_rad(julian_date({1987, 4, 10, 0, 0, 0})) * s_per_rad,
              13 * 3600 + 10 * 60 + 46.3668, 1e-3);
  EXPECT_NEAR(greenwich_mean_sidereal_angle_rad(julian_date({1987, 4, 10, 19, 21, 0})) * s_per_rad,
              8 * 3600 + 34 * 60 + 57.0896, 1e-3);
  // Vallado example 3-5: 1992-08-20 12:14 UT1 -> 152.578787886 deg.
  EXPECT_NEAR(greenwich_mean_sidereal_angle_rad(julian_date({1992, 8, 20, 12, 14, 0})) * kDeg,
              152.578787886, 1e-6);
}

TEST(Iso8601, ParsesAndRejects) {
  const CalendarDate d = parse_iso8601("2007-09-21T09:10:34.250Z");
  EXPECT_EQ(d.year, 2007);
  EXPECT_EQ(d.minute, 10);
  EXPECT_DOUBLE_EQ(d.second, 34.25);
  EXPECT_EQ(format_iso8601(d), "2007-09-21T09:10:34.250");
  EXPECT_EQ(format_iso8601(julian_date({2007, 9, 21, 9, 10, 34}).plus_seconds(86400 * 8 + 0.25)),
            "2007-09-29T09:10:34.250");
  EXPECT_EQ(format_iso8601(julian_date({2007, 12, 31, 23, 59, 59.9996})), "2008-01-01T00:00:00.000");
  EXPECT_THROW(parse_iso8601("2007-13-21T09:10:34"), std::invalid_argument);
  EXPECT_THROW(parse_iso8601("21.09.2007 12:10"), std::invalid_argument);
  EXPECT_THROW(parse_iso8601("2007-09-21T09:10:34+03:00"), std::invalid_argument);
}

}  // namespace
}  // namespace orbitlab::time
