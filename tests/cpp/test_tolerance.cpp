#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "legstiff/tolerance.hpp"

using legstiff::within_tolerance;

TEST(Tolerance, TheTermsWidenOnlyWhatTheTightTestRefusesAndAreSummedOnlyThen) {
  int calls = 0;
  auto terms = [&calls](double t) {
    return [&calls, t] {
      ++calls;
      return t;
    };
  };
  EXPECT_TRUE(within_tolerance(0.5, 1.0, terms(0.0)));
  EXPECT_EQ(calls, 0) << "a shortfall inside the tight tolerance sums no terms";
  EXPECT_TRUE(within_tolerance(1.5, 1.0, terms(0.5)));   // at the widened bound
  EXPECT_FALSE(within_tolerance(1.6, 1.0, terms(0.5)));  // past it
  EXPECT_EQ(calls, 2);
  EXPECT_TRUE(within_tolerance(-1e300, 0.0, terms(0.0)));  // a row far inside is within
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(within_tolerance(nan, 1.0, terms(1e300)));
  EXPECT_FALSE(within_tolerance(1.5, 1.0, terms(nan)));
  EXPECT_FALSE(within_tolerance(std::numeric_limits<double>::infinity(), 1.0, terms(1e300)));
}
