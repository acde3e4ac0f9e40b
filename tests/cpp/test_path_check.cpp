#include <gtest/gtest.h>

#include "legstiff/error.hpp"
#include "legstiff/path_check.hpp"
#include "legstiff/sample_models.hpp"
#include "test_support.hpp"

using namespace legstiff;
using namespace legstiff_test;

TEST(PathCheck, FlagsTheStretchThatNeedsRelaxedTracking) {
  const Model m = paper_quadruped();
  const VectorX q0 = paper_quadruped_q0();
  const Stance st = Stance::at_configuration(m, q0, {"E", "F"});
  Controller c(m, st, paper_plane(m, q0));
  VectorX qf = q0;
  qf[7] += 0.2;
  qf[8] -= 0.3;
  const PathReport slow = check_path(c, PolynomialTrajectory(m, q0, qf, 0.6), 0.0, 0.6, 31);
  EXPECT_TRUE(slow.feasible());
  const PathReport fast = check_path(c, PolynomialTrajectory(m, q0, qf, 0.05), 0.0, 0.05, 31);
  EXPECT_FALSE(fast.feasible());
  EXPECT_GT(fast.worst_slack, 0.0);
  ASSERT_FALSE(fast.relaxed_intervals.empty());
  EXPECT_LE(fast.relaxed_intervals.front().first, fast.relaxed_intervals.front().second);
  EXPECT_THROW(check_path(c, PolynomialTrajectory(m, q0, qf, 0.6), 0.0, 0.6, 1), Error);
}
