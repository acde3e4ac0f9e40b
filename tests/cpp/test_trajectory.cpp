#include <gtest/gtest.h>

#include <cmath>
#include <string>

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

// A reference handed to a running loop starts at the loop's time of the handoff: the shifted trajectory at t is the
// trajectory at t - start_time, it holds the start before it, and a shift of a shift adds up. Its model is the
// wrapped reference's, so a controller of another model still rejects it.
TEST(Trajectory, ATimeShiftedReferenceIsTheReferenceStartedLater) {
  const Model m = paper_quadruped();
  const VectorX q0 = paper_quadruped_q0();
  VectorX qf = q0;
  qf.tail(6).array() += 0.2;
  const auto traj = std::make_shared<PolynomialTrajectory>(m, q0, qf, 0.6);
  const auto shifted = std::make_shared<TimeShiftedReference>(traj, 4.25);
  const TimeShiftedReference twice(shifted, 0.5);
  EXPECT_EQ(shifted->start_time(), 4.25);
  EXPECT_EQ(shifted->reference(), traj);
  EXPECT_EQ(shifted->model_tag(), traj->model_tag());
  EXPECT_EQ(shifted->nq(), m.nq());
  EXPECT_EQ(shifted->nv(), m.nv());
  VectorX q(m.nq()), v(m.nv()), a(m.nv()), qr(m.nq()), vr(m.nv()), ar(m.nv());
  int moving = 0;
  for (double t = 3.0; t < 6.0; t += 0.05) {
    shifted->sample(t, q, v, a);
    traj->sample(t - 4.25, qr, vr, ar);
    EXPECT_EQ(q, qr);
    EXPECT_EQ(v, vr);
    EXPECT_EQ(a, ar);
    if (t < 4.25) EXPECT_EQ(q, q0) << t;  // held at the start before it
    moving += vr.norm() > 1e-3;
    twice.sample(t + 0.5, qr, vr, ar);
    EXPECT_EQ(q, qr);
  }
  EXPECT_GT(moving, 5);  // the samples crossed the motion, not only its held ends
  AllocationGuard guard;
  shifted->sample(4.5, q, v, a);
  EXPECT_EQ(guard.count(), 0u);

  std::string msg;
  try {
    TimeShiftedReference(nullptr, 1.0);
  } catch (const Error& e) {
    msg = e.what();
  }
  EXPECT_NE(msg.find("null"), std::string::npos) << msg;
  msg.clear();
  try {
    TimeShiftedReference(traj, std::nan(""));
  } catch (const Error& e) {
    msg = e.what();
  }
  EXPECT_NE(msg.find("start_time"), std::string::npos) << msg;
}
