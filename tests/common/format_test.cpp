// The number rules of common/format.hpp, against hand-worked examples.
#include "common/format.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace uicfit {
namespace {

const std::string S(num::kGroupSeparator), PM(num::kPlusMinus);

TEST(Format, ValueAndUncertaintyToTheUncertaintysTwoDigits) {
  // The example: 240 130 +- 100 N/m (uncertainty 98.7 rounds to 99, then the value to 1).
  EXPECT_EQ(num::pm(240130.4, 98.7, "N/m"), "240" + S + "130 " + PM + " 99 N/m");
  EXPECT_EQ(num::pm(240130.4, 99.7, "N/m"), "240" + S + "130 " + PM + " 100 N/m");
  EXPECT_EQ(num::pm(1550012.0, 177.0, "N/m"), "1" + S + "550" + S + "010 " + PM + " 180 N/m");
  EXPECT_EQ(num::pm(2050.64, 0.887, "N"), "2050.64 " + PM + " 0.89 N");
  EXPECT_EQ(num::pm(847.631, 4.96, "N s/m"), "847.6 " + PM + " 5.0 N s/m");
  EXPECT_EQ(num::pm(0.00132298, 6.47e-7, "m"), "0.00132298 " + PM + " 0.00000065 m");
  EXPECT_EQ(num::pm(-3.14159, 0.012, ""), "-3.142 " + PM + " 0.012");
  EXPECT_EQ(num::pm(2.5e10, 1.2e8, "Pa"), "(2.500 " + PM + " 0.012)e+10 Pa");
  // No uncertainty: the value alone.
  EXPECT_EQ(num::pm(2050.64, NAN, "N"), "2050.6 N");
  EXPECT_EQ(num::pm(2050.0, 10.0, "N"), "2050 " + PM + " 10 N");  // the uncertainty's zeros stay
  EXPECT_EQ(num::pm(2050.64, 0.0, "N"), "2050.6 N");
}

TEST(Format, RatiosKeepTwoDecimals) {
  EXPECT_EQ(num::ratio(1.0028), "1.00");
  EXPECT_EQ(num::ratio(1.41), "1.41");
  EXPECT_EQ(num::signed_percent(0.04), "+4.0 %");
  EXPECT_EQ(num::signed_percent(-0.0333), "-3.3 %");
}

TEST(Format, IntervalEndsToTheirEstimatesPrecision) {
  EXPECT_EQ(num::rounded_like(207795.37, 76.6), "207" + S + "795");
  EXPECT_EQ(num::rounded_like(2048.9012, 0.887), "2048.90");
  EXPECT_EQ(num::rounded_like(2048.9012, NAN), "2048.9");
}

TEST(Format, PlainValuesKeepTheirIntegerDigitsAndGroupThem) {
  EXPECT_EQ(num::plain(4100.0), "4100");  // four digits: not grouped
  EXPECT_EQ(num::plain(207946.3), "207" + S + "946");
  EXPECT_EQ(num::plain(2050.64), "2050.6");
  EXPECT_EQ(num::plain(0.035551), "0.035551");
  EXPECT_EQ(num::plain(1.0), "1");
  EXPECT_EQ(num::plain(1.23456789), "1.2346");
  EXPECT_EQ(num::plain(2.5, 3), "2.5");
  EXPECT_EQ(num::plain(0.0), "0");
  EXPECT_EQ(num::plain(-0.0000001), "-1e-07");
  EXPECT_EQ(num::plain(3.2e12, 3), "3.2e+12");
  EXPECT_EQ(num::plain(NAN), "NaN");
}

TEST(Format, LengthsInMillimetresForcesInKilonewtons) {
  EXPECT_EQ(num::shown(0.00088466, "m"), "0.88466 mm");
  EXPECT_EQ(num::shown(3758.0, "N"), "3.758 kN");
  EXPECT_EQ(num::shown(207946.0, "N/m"), "207" + S + "946 N/m");  // stiffness unchanged
  EXPECT_EQ(num::shown_pm(0.035551, 1.2e-5, "m"), "35.551 " + PM + " 0.012 mm");
  EXPECT_EQ(num::shown_value(0.0475, "m"), "47.5");
  EXPECT_EQ(num::display_unit("m").unit, "mm");
  EXPECT_DOUBLE_EQ(num::display_unit("N").factor, 1e-3);
}

}  // namespace
}  // namespace uicfit
