// SO(3) helpers against finite differences, up to a half turn.
#include <gtest/gtest.h>

#include <random>

#include "legstiff/spatial.hpp"

namespace legstiff {
namespace {

Matrix3 exp3(const Vector3& phi) {
  const double t = phi.norm();
  return t == 0.0 ? Matrix3::Identity() : Matrix3(Eigen::AngleAxisd(t, phi / t));
}

TEST(Spatial, Log3InvertsTheExponential) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 200; ++k) {
    Vector3 phi(u(rng), u(rng), u(rng));
    phi *= (3.1 * (k + 1) / 200.0) / phi.norm();  // angles up to 3.1 rad
    EXPECT_LT((log3(exp3(phi)) - phi).norm(), 1e-12) << phi.transpose();
  }
}

TEST(Spatial, RightJacobianInverseIsTheDerivativeOfLog3) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double h = 1e-7;
  for (double angle : {1e-8, 0.3, 1.5, 3.0, M_PI - 1e-6}) {
    for (int k = 0; k < 10; ++k) {
      const Vector3 axis = Vector3(u(rng), u(rng), u(rng)).normalized();
      const Vector3 phi = angle * axis, w(u(rng), u(rng), u(rng));
      const Matrix3 R = exp3(phi);
      // d/dt log3(R exp(t w)) at t = 0, by central differences; local perturbations stay on one side of pi.
      const Vector3 fd = (log3(R * exp3(h * w)) - log3(R * exp3(-h * w))) / (2 * h);
      const Matrix3 Jinv = right_jacobian_inverse(phi);
      ASSERT_TRUE(Jinv.allFinite()) << angle;
      if (angle < M_PI - 1e-3) EXPECT_LT((Jinv * w - fd).norm(), 1e-6 * (1.0 + fd.norm())) << angle;
    }
  }
  // At a half turn itself it stays finite.
  EXPECT_TRUE(right_jacobian_inverse(Vector3(M_PI, 0.0, 0.0)).allFinite());
}

}  // namespace
}  // namespace legstiff
