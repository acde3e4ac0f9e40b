#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "legstiff/finite.hpp"

using legstiff::all_finite;
using VectorX = Eigen::VectorXd;

// Against Eigen's allFinite, on vectors with one entry of each kind at each place, and on a block.
TEST(Finite, AgreesWithEigensAllFinite) {
  const double kinds[] = {0.0, -1.5, std::numeric_limits<double>::max(), std::numeric_limits<double>::denorm_min(),
                          std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
                          std::numeric_limits<double>::quiet_NaN()};
  std::mt19937 rng(4);
  std::normal_distribution<double> normal;
  int not_finite = 0;
  for (int n : {0, 1, 5, 9, 31}) {
    VectorX x(n);
    for (int i = 0; i < n; ++i) x[i] = normal(rng);
    EXPECT_TRUE(all_finite(x));
    for (int i = 0; i < n; ++i) {
      for (double k : kinds) {
        VectorX y = x;
        y[i] = k;
        EXPECT_EQ(all_finite(y), y.allFinite()) << n << " " << i << " " << k;
        EXPECT_EQ(all_finite(y.head(i + 1)), y.head(i + 1).allFinite());
        not_finite += !all_finite(y);
      }
    }
  }
  EXPECT_EQ(not_finite, 3 * (1 + 5 + 9 + 31));  // the cases reached: inf, -inf and NaN at every place
  Eigen::MatrixXd M = Eigen::MatrixXd::Constant(4, 7, 0.5);
  EXPECT_TRUE(all_finite(M));
  M(3, 6) = std::numeric_limits<double>::quiet_NaN();  // the last entry of a matrix, read by one index
  EXPECT_FALSE(all_finite(M));
}
