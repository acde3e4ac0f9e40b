#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include "alloc_counter.hpp"
#include "legstiff/center_of_mass.hpp"
#include "legstiff/dynamics.hpp"
#include "legstiff/error.hpp"
#include "legstiff/sample_models.hpp"
#include "legstiff/urdf.hpp"
#include "test_support.hpp"

using namespace legstiff;
using namespace legstiff_test;

namespace {

struct Robot {
  Model model;
  VectorX q_ref;
};

std::vector<Robot> robots() {
  std::vector<Robot> out{{paper_quadruped(), paper_quadruped_q0()}};
  {  // B1+Z1 is always part of the suite (the test build requires example-robot-data)
    Model m = model_from_urdf(b1_z1_urdf(), FloatingBase::Spatial);
    out.push_back({m, m.neutral()});
    // And with its arm on continuous joints, (cos, sin) each: nq = nv + 7.
    Model c = rebuilt_with(m, b1_arm_joints(), JointType::Continuous);
    out.push_back({c, c.neutral()});
  }
  return out;
}

}  // namespace

TEST(Dynamics, MassMatrixSymmetricPositiveDefinite) {
  std::mt19937 rng(1);
  for (const Robot& r : robots()) {
    Data d(r.model);
    VectorX q, v;
    for (int i = 0; i < 20; ++i) {
      random_state(r.model, rng, r.q_ref, q, v);
      const MatrixX M = crba(r.model, d, q);
      EXPECT_EQ((M - M.transpose()).norm(), 0.0);
      EXPECT_EQ(Eigen::LLT<MatrixX>(M).info(), Eigen::Success);
    }
  }
}

TEST(Dynamics, RneaInvertsForwardDynamics) {
  std::mt19937 rng(2);
  std::normal_distribution<double> n(0.0, 1.0);
  for (const Robot& r : robots()) {
    Data d(r.model);
    VectorX q, v;
    for (int i = 0; i < 20; ++i) {
      random_state(r.model, rng, r.q_ref, q, v);
      VectorX tau(r.model.nv());
      for (int k = 0; k < tau.size(); ++k) tau[k] = n(rng);
      const MatrixX M = crba(r.model, d, q);
      const VectorX h = nonlinear_effects(r.model, d, q, v);
      const VectorX a = M.llt().solve(tau - h);
      EXPECT_LT((rnea(r.model, d, q, v, a) - tau).norm(), 1e-10 * std::max(1.0, tau.norm()));
    }
  }
}

TEST(Dynamics, ComputeAllTermsMatchesSeparateCalls) {
  std::mt19937 rng(3);
  for (const Robot& r : robots()) {
    Data d(r.model), e(r.model);
    VectorX q, v;
    random_state(r.model, rng, r.q_ref, q, v);
    compute_all_terms(r.model, d, q, v);
    EXPECT_LT((d.M - crba(r.model, e, q)).norm(), 1e-12);
    EXPECT_LT((d.nle - nonlinear_effects(r.model, e, q, v)).norm(), 1e-12);
    EXPECT_LT((d.com - center_of_mass(r.model, e, q)).norm(), 1e-12);
    EXPECT_LT((d.Jcom - com_jacobian(r.model, e, q)).norm(), 1e-12);
  }
}

TEST(Kinematics, JacobianMatchesFiniteDifferences) {
  std::mt19937 rng(4);
  for (const Robot& r : robots()) {
    Data d(r.model);
    VectorX q, v;
    random_state(r.model, rng, r.q_ref, q, v);
    for (int f = 0; f < static_cast<int>(r.model.frames().size()); ++f) {
      const MatrixX J = frame_jacobian(r.model, d, q, f).topRows<3>();
      const MatrixX J_fd = finite_difference(
          r.model, [&](const VectorX& x) { return VectorX(frame_placement(r.model, d, x, f).p); }, q);
      EXPECT_LT((J - J_fd).cwiseAbs().maxCoeff(), 1e-7) << r.model.frames()[f].name;
    }
  }
}

TEST(Kinematics, BiasAccelerationMatchesFiniteDifferences) {
  std::mt19937 rng(5);
  for (const Robot& r : robots()) {
    Data d(r.model);
    VectorX q, v, qp(r.model.nq()), qm(r.model.nq());
    random_state(r.model, rng, r.q_ref, q, v);
    const double eps = 1e-6;
    integrate(r.model, q, eps * v, qp);
    integrate(r.model, q, -eps * v, qm);
    for (int f = 0; f < static_cast<int>(r.model.frames().size()); ++f) {
      const VectorX Jv_p = frame_jacobian(r.model, d, qp, f) * v;
      const VectorX Jv_m = frame_jacobian(r.model, d, qm, f) * v;
      const Vector6 dJv = frame_bias_acceleration(r.model, d, q, v, f);
      EXPECT_LT((dJv - (Jv_p - Jv_m) / (2 * eps)).cwiseAbs().maxCoeff(), 1e-6) << r.model.frames()[f].name;
    }
  }
}

TEST(Dynamics, PerLoopSetMakesNoHeapAllocation) {
  std::mt19937 rng(6);
  for (const Robot& r : robots()) {
    Data d(r.model);
    VectorX q, v;
    random_state(r.model, rng, r.q_ref, q, v);
    std::vector<int> frames;
    for (int f = 0; f < static_cast<int>(r.model.frames().size()); ++f) frames.push_back(f);
    auto loop = [&] {
      compute_all_terms(r.model, d, q, v);
      for (int f : frames) {
        get_frame_jacobian(r.model, d, f);
        get_frame_jacobian(r.model, d, f, ReferenceFrame::Local);
        get_frame_bias_acceleration(r.model, d, f);
      }
    };
    loop();
    AllocationGuard guard;
    loop();
    EXPECT_EQ(guard.count(), 0u) << r.model.name();
  }
}

TEST(Dynamics, RejectsBadInput) {
  const Model m = paper_quadruped();
  Data d(m);
  EXPECT_THROW(crba(m, d, VectorX::Zero(8)), Error);
  VectorX q = paper_quadruped_q0();
  q[3] = std::nan("");
  EXPECT_THROW(gravity_torques(m, d, q), Error);
  EXPECT_THROW(m.frame_id("nope"), Error);
  EXPECT_THROW(model_from_urdf("/no/such/file.urdf", FloatingBase::Fixed), Error);
}

TEST(AllocationGuard, SeesEigenAllocations) {
  AllocationGuard guard;
  VectorX x = VectorX::Random(64);
  EXPECT_GE(guard.count(), 1u);
  EXPECT_TRUE(x.allFinite());
}

TEST(Dynamics, ContinuousJointsHaveTheDynamicsOfRevoluteOnesAtTheirAngle) {
  const Model b1 = model_from_urdf(b1_z1_urdf(), FloatingBase::Spatial);
  const Model revolute = rebuilt_with(b1, b1_arm_joints(), JointType::Revolute);
  const Model continuous = rebuilt_with(b1, b1_arm_joints(), JointType::Continuous);
  ASSERT_EQ(continuous.nq(), b1.nq() + 6);
  Data dr(revolute), dc(continuous);
  std::mt19937 rng(21);
  for (int trial = 0; trial < 10; ++trial) {
    VectorX q, v;
    random_state(revolute, rng, b1_stand_q(b1), q, v, 3.0);  // arm angles up to 3 rad, past the URDF's limits
    const VectorX c = continuous_q(revolute, continuous, q);
    compute_all_terms(revolute, dr, q, v);
    compute_all_terms(continuous, dc, c, v);
    EXPECT_LT((dr.M - dc.M).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((dr.nle - dc.nle).cwiseAbs().maxCoeff(), 1e-11);
    for (int f = 0; f < static_cast<int>(b1.frames().size()); ++f) {
      EXPECT_LT((get_frame_placement(revolute, dr, f).p - get_frame_placement(continuous, dc, f).p).norm(), 1e-13);
      EXPECT_LT((get_frame_jacobian(revolute, dr, f) - get_frame_jacobian(continuous, dc, f)).cwiseAbs().maxCoeff(),
                1e-12);
    }
  }
}
