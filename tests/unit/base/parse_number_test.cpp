// The one strict number parser: whole-text decimal numbers, finite, in the rule's range; every
// refusal names what was read and what was expected.
#include "slamadapt/base/parse_number.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace {

using slamadapt::format_number;
using slamadapt::NumberRule;
using slamadapt::parse_integer;
using slamadapt::parse_number;
using slamadapt::to_number;

std::string refusal(const std::string& text, const std::string& what, const NumberRule& rule) {
  try {
    (void)parse_number(text, what, rule);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "accepted";
}

TEST(ParseNumber, ReadsDecimalNumbers) {
  EXPECT_EQ(to_number("0.1"), 0.1);
  EXPECT_EQ(to_number("-5"), -5.0);
  EXPECT_EQ(to_number("+2.5"), 2.5);
  EXPECT_EQ(to_number("1e-3"), 1e-3);
  EXPECT_EQ(to_number(".5"), 0.5);
  EXPECT_EQ(to_number("5."), 5.0);
  EXPECT_EQ(to_number("3E2"), 300.0);
}

TEST(ParseNumber, RefusesTrailingTextSpacesAndNonFiniteValues) {
  for (const char* bad : {"0.1abc", "2x", " 3", "3 ", "", "-", ".", "e5", "1e", "1e+", "nan", "NaN",
                          "inf", "-inf", "infinity", "0x10", "1,5", "1e400", "--1", "+-1"}) {
    EXPECT_FALSE(to_number(bad).has_value()) << "'" << bad << "'";
  }
}

TEST(ParseNumber, RefusalNamesTheOptionTheTextAndTheRange) {
  EXPECT_EQ(refusal("-1", "--kappa", NumberRule{0.0, 1.0, true}),
            "--kappa '-1': expected a number in (0, 1]");
  EXPECT_EQ(refusal("0.1abc", "--tau-i", NumberRule::non_negative()),
            "--tau-i '0.1abc': expected a number >= 0");
  EXPECT_EQ(refusal("nan", "--r-step-deg", NumberRule::positive()),
            "--r-step-deg 'nan': expected a number > 0");
  EXPECT_EQ(refusal("0", "--speed", NumberRule::positive()), "--speed '0': expected a number > 0");
  EXPECT_EQ(refusal("2.5", "--x", NumberRule::integer_from(1)),
            "--x '2.5': expected an integer >= 1");
  EXPECT_EQ(refusal("7", "--y", NumberRule{-std::numeric_limits<double>::infinity(), 5.0, false, true}),
            "--y '7': expected a number < 5");
}

TEST(ParseNumber, RangeEndsOpenAndClosed) {
  const NumberRule half_open{0.0, 1.0, true, false};
  EXPECT_THROW((void)parse_number("0", "f", half_open), std::invalid_argument);
  EXPECT_EQ(parse_number("1", "f", half_open), 1.0);
  EXPECT_EQ(parse_number("1e-9", "f", half_open), 1e-9);
  EXPECT_THROW((void)parse_number("1.0000001", "f", half_open), std::invalid_argument);
  EXPECT_EQ(parse_number("0", "f", NumberRule::in(0.0, 1.0)), 0.0);
}

TEST(ParseInteger, RefusesFractionsSignsOutOfRangeAndOverflow) {
  const NumberRule at_least_one = NumberRule::integer_from(1);
  EXPECT_EQ(parse_integer("4", "--slam-queue", at_least_one), 4);
  EXPECT_EQ(parse_integer("+4", "--slam-queue", at_least_one), 4);
  for (const char* bad : {"0", "-1", "1.5", "1e2", "4x", "", "99999999999999999999"}) {
    EXPECT_THROW((void)parse_integer(bad, "--slam-queue", at_least_one), std::invalid_argument)
        << "'" << bad << "'";
  }
  try {
    (void)parse_integer("-5", "--max-frames", NumberRule::integer_from(0));
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "--max-frames '-5': expected an integer >= 0");
  }
}

TEST(FormatNumber, IsShortAndReadsBack) {
  EXPECT_EQ(format_number(0.5), "0.5");
  EXPECT_EQ(format_number(30.0), "30");
  EXPECT_EQ(format_number(0.1), "0.1");
  for (const double v : {0.1 + 0.2, 1.0 / 3.0, 5000.0, 1e-12, -2.75, 0.0261799}) {
    EXPECT_EQ(parse_number(format_number(v), "v"), v) << format_number(v);
  }
}

TEST(ParseDuration, SecondsMinutesHours) {
  EXPECT_DOUBLE_EQ(slamadapt::parse_duration_s("90", "d"), 90.0);
  EXPECT_DOUBLE_EQ(slamadapt::parse_duration_s("90s", "d"), 90.0);
  EXPECT_DOUBLE_EQ(slamadapt::parse_duration_s("30m", "d"), 1800.0);
  EXPECT_DOUBLE_EQ(slamadapt::parse_duration_s("1.5h", "d"), 5400.0);
  EXPECT_DOUBLE_EQ(slamadapt::parse_duration_s("0", "d"), 0.0);
  for (const char* bad : {"", "s", "-1m", "3x", "1e400h", "nan", "inf", " 3m", "3 m", "3mm"}) {
    EXPECT_THROW((void)slamadapt::parse_duration_s(bad, "--time-budget"), std::invalid_argument) << bad;
  }
  try {
    (void)slamadapt::parse_duration_s("3x", "--time-budget");
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--time-budget '3x'"), std::string::npos) << e.what();
  }
}

}  // namespace
