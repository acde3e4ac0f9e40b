// The online plane estimate against a known plane: exact recovery from noise-free samples, robustness to what a
// sensor gives out of contact, and the bounds that keep a bad estimate out of the controller.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "legstiff/error.hpp"
#include "legstiff/plane_estimator.hpp"

using namespace legstiff;

namespace {

// Samples of a frictionless plane {n^T r = d} of stiffness k pressed at random depths.
struct TruePlane {
  Vector3 n = Vector3(-0.9, 0.3, 0.2).normalized();
  double d = 0.4, k = 1500.0;
  Vector3 force(const Vector3& r) const { return n * (k * std::max(0.0, d - n.dot(r))); }
};

}  // namespace

TEST(PlaneEstimator, RecoversStiffnessNormalAndOffsetOfAKnownPlane) {
  const TruePlane truth;
  // A prior 2x too soft and 10 degrees off.
  const Vector3 axis = truth.n.cross(Vector3::UnitZ()).normalized();
  const Vector3 n0 = Eigen::AngleAxisd(10.0 * M_PI / 180.0, axis) * truth.n;
  PlaneEstimator est(truth.d * n0, n0, 0.5 * truth.k);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> depth(0.002, 0.02), along(-0.05, 0.05);
  const Vector3 t1 = truth.n.unitOrthogonal(), t2 = truth.n.cross(t1);
  int used = 0;
  for (int i = 0; i < 400; ++i) {
    const Vector3 r = (truth.d - depth(rng)) * truth.n + along(rng) * t1 + along(rng) * t2;
    used += est.update(r, truth.force(r));
  }
  EXPECT_EQ(used, 400);
  ASSERT_TRUE(est.ready());
  // Exact but for the prior's weight (covariance 1e6 against 400 samples of about 1 cm): a 1e-4 bias.
  EXPECT_NEAR(est.stiffness(), truth.k, 1e-4 * truth.k);
  EXPECT_LT((est.normal() - truth.n).norm(), 1e-6);
  EXPECT_NEAR(truth.n.dot(est.point()), truth.d, 2e-6);
}

TEST(PlaneEstimator, IgnoresNoContactAndNonFiniteSamplesAndWaitsForExcitation) {
  PlaneEstimatorSettings s;
  s.min_samples = 10;
  PlaneEstimator est(Vector3::Zero(), Vector3::UnitX(), 1000.0, s);
  EXPECT_FALSE(est.update(Vector3(-0.01, 0, 0), Vector3::Zero()));  // out of contact
  EXPECT_FALSE(est.update(Vector3(std::nan(""), 0, 0), Vector3(10, 0, 0)));
  EXPECT_FALSE(est.update(Vector3(-0.01, 0, 0), Vector3(std::numeric_limits<double>::infinity(), 0, 0)));
  EXPECT_EQ(est.samples(), 0);
  // A steady hold at one depth: used, but it cannot separate k from the offset, so the estimate is not ready.
  for (int i = 0; i < 50; ++i) est.update(Vector3(-0.01, 0, 0), Vector3(10, 0, 0));
  EXPECT_EQ(est.samples(), 50);
  EXPECT_FALSE(est.ready());
}

TEST(PlaneEstimator, StiffnessStaysWithinItsBoundOfThePrior) {
  PlaneEstimatorSettings s;
  s.max_ratio = 4.0;
  PlaneEstimator est(Vector3::Zero(), Vector3::UnitX(), 1000.0, s);
  // A plane 100x stiffer than the prior.
  for (int i = 0; i < 300; ++i) {
    const double depth = 1e-4 * (1 + i % 20);
    est.update(Vector3(-depth, 0, 0), Vector3(1e5 * depth, 0, 0));
  }
  EXPECT_DOUBLE_EQ(est.stiffness(), 4000.0);
}

TEST(PlaneEstimator, RejectsBadPriorsAndSettings) {
  EXPECT_THROW(PlaneEstimator(Vector3::Zero(), Vector3::Zero(), 1000.0), Error);
  EXPECT_THROW(PlaneEstimator(Vector3::Zero(), Vector3::UnitX(), 0.0), Error);
  PlaneEstimatorSettings s;
  s.forgetting = 1.5;
  EXPECT_THROW(PlaneEstimator(Vector3::Zero(), Vector3::UnitX(), 1000.0, s), Error);
}
