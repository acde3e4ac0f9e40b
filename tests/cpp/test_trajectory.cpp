#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "legstiff/error.hpp"
#include "legstiff/sample_models.hpp"
#include "legstiff/trajectory.hpp"

using namespace legstiff;
using namespace legstiff_test;

TEST(Trajectory, ProfilesMeetTheirBoundaryConditions) {
  double s, ds, dds;
  for (TrajectoryKind k : {TrajectoryKind::Quartic, TrajectoryKind::Quintic}) {
    PolynomialTrajectory::profile(k, 0.0, s, ds, dds);
    EXPECT_EQ(s, 0.0);
    EXPECT_EQ(ds, 0.0);
    PolynomialTrajectory::profile(k, 1.0 - 1e-12, s, ds, dds);
    EXPECT_NEAR(s, 1.0, 1e-12);
    EXPECT_NEAR(ds, 0.0, 1e-10);
    EXPECT_NEAR(dds, 0.0, 1e-9);
    // Derivatives against central differences of the profile.
    const double x = 0.37, h = 1e-6;
    double sp, sm, d1, d2, e1, e2;
    PolynomialTrajectory::profile(k, x, s, ds, dds);
    PolynomialTrajectory::profile(k, x + h, sp, d1, d2);
    PolynomialTrajectory::profile(k, x - h, sm, e1, e2);
    EXPECT_NEAR(ds, (sp - sm) / (2 * h), 1e-8);
    EXPECT_NEAR(dds, (d1 - e1) / (2 * h), 1e-6);
  }
  PolynomialTrajectory::profile(TrajectoryKind::Quartic, 0.0, s, ds, dds);
  EXPECT_EQ(dds, 0.0);  // clamped before t = 0; the quartic's own s''(0) is 12
}

TEST(Trajectory, SamplingDoesNotAllocate) {
  const Model m = paper_quadruped();
  const VectorX q0 = paper_quadruped_q0();
  VectorX qf = q0;
  qf.tail(6).array() += 0.2;
  const PolynomialTrajectory traj(m, q0, qf, 0.6);
  VectorX q(m.nq()), v(m.nv()), a(m.nv());
  traj.sample(0.1, q, v, a);
  AllocationGuard guard;
  for (double t = 0.0; t < 1.0; t += 0.01) traj.sample(t, q, v, a);
  EXPECT_EQ(guard.count(), 0u);
  EXPECT_LT((q - qf).norm(), 1e-12);
  EXPECT_THROW(PolynomialTrajectory(m, q0, qf, -1.0), Error);
}
