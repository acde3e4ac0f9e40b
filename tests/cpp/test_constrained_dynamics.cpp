#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "legstiff/constrained_dynamics.hpp"
#include "legstiff/dynamics.hpp"
#include "legstiff/error.hpp"
#include "legstiff/kinematics.hpp"
#include "legstiff/sample_models.hpp"
#include "test_support.hpp"

using namespace legstiff;
using namespace legstiff_test;

TEST(ConstrainedDynamics, MultipliersSatisfyTheConstraintAndDynamics) {
  PaperScene s;
  Data d(s.model);
  ContactData cd(s.model, s.stance);
  std::mt19937 rng(7);
  VectorX q, v;
  for (int i = 0; i < 10; ++i) {
    random_state(s.model, rng, s.q0, q, v, 0.2);
    const VectorX tau = VectorX::Random(6);
    ASSERT_TRUE(forward_dynamics(s.model, d, s.stance, &s.plane, cd, q, v, tau, Baumgarte{false, 0, 0}));
    // A qdd + dA v = 0 and M qdd + h_k = B tau + A^T lambda.
    EXPECT_LT((cd.A * cd.ddq + cd.contact_bias_acceleration).norm(), 1e-9);
    VectorX Btau = VectorX::Zero(9);
    Btau.tail(6) = tau;
    EXPECT_LT((d.M * cd.ddq + cd.bias_with_plane - Btau - cd.A.transpose() * cd.lambda).norm(), 1e-9);
    ASSERT_TRUE(compute_contact_maps(s.model, d, s.stance, cd));
    EXPECT_LT((cd.force_from_torque * tau + cd.force_bias - cd.lambda).norm(), 1e-9);
    // The reactions of one torque, without the maps, are the same.
    const VectorX lambda = cd.lambda;
    Data d2(s.model);
    ContactData cd2(s.model, s.stance);
    compute_all_terms(s.model, d2, q, v);
    compute_constraint_terms(s.model, d2, s.stance, &s.plane, cd2);
    ASSERT_TRUE(factorize_contact_constraints(d2, cd2));
    contact_reactions(s.model, s.stance, cd2, tau);
    EXPECT_LT((cd2.lambda - (cd.force_from_torque * tau + cd.force_bias)).norm(), 1e-9);
  }
}

TEST(ConstrainedDynamics, ContactRowsAndPlaneJacobianAreTheFramePositionsDerivatives) {
  // A and J_D are written straight from the joint Jacobians; central differences of the frames' positions are the
  // independent reference, and every column off a frame's branch must be exactly zero.
  std::mt19937 rng(11);
  int zero_columns = 0;
  for (const ControllerCase& c : controller_cases()) {
    const Model& m = c.model;
    Data d(m), d_fd(m);
    ContactData cd(m, c.stance);
    VectorX q, v;
    for (int trial = 0; trial < 3; ++trial) {
      random_state(m, rng, c.q0, q, v, 0.1);
      compute_all_terms(m, d, q, v);
      compute_constraint_terms(m, d, c.stance, &c.plane, cd);
      const auto position = [&](int frame) {
        return [&, frame](const VectorX& x) {
          forward_kinematics(m, d_fd, x);
          return VectorX(get_frame_placement(m, d_fd, frame).p);
        };
      };
      const int dim = c.stance.dim();
      for (int i = 0; i < c.stance.size(); ++i) {
        const int frame = c.stance.feet()[i].frame;
        const MatrixX fd = finite_difference(m, position(frame), q);
        EXPECT_LT((cd.A.middleRows(dim * i, dim) - fd.topRows(dim)).cwiseAbs().maxCoeff(), 1e-7) << m.name();
        for (int k = 0; k < m.nv(); ++k)
          if (fd.col(k).isZero(0.0)) {
            EXPECT_TRUE(cd.A.middleRows(dim * i, dim).col(k).isZero(0.0)) << m.name() << " foot " << i << " dof " << k;
            ++zero_columns;
          }
      }
      const MatrixX fd = finite_difference(m, position(c.plane.frame()), q);
      EXPECT_LT((cd.J_D - fd).cwiseAbs().maxCoeff(), 1e-7) << m.name();
    }
  }
  EXPECT_GT(zero_columns, 0);  // the off-branch columns were reached
}

TEST(ConstrainedDynamics, ForwardDynamicsMakesNoHeapAllocation) {
  PaperScene s;
  Data d(s.model);
  ContactData cd(s.model, s.stance);
  const VectorX v = VectorX::Constant(9, 0.1), tau = VectorX::Constant(6, 0.5);
  forward_dynamics(s.model, d, s.stance, &s.plane, cd, s.q0, v, tau);
  compute_contact_maps(s.model, d, s.stance, cd);
  AllocationGuard guard;
  forward_dynamics(s.model, d, s.stance, &s.plane, cd, s.q0, v, tau);
  compute_contact_maps(s.model, d, s.stance, cd);
  EXPECT_EQ(guard.count(), 0u);
}

// B1^T w and w^T B2 from the factors alone are the formed maps' (compute_contact_maps) products, on both robots at
// random states and weights, and allocate nothing.
TEST(ConstrainedDynamics, ReactionMapAdjointIsTheFormedMapsTransposeProduct) {
  std::mt19937 rng(8);
  std::normal_distribution<double> normal;
  int checked = 0;
  for (const ControllerCase& c : controller_cases()) {
    Data d(c.model);
    ContactData cd(c.model, c.stance);
    VectorX q, v, w(c.stance.rows()), B1t_w(c.model.na());
    for (int trial = 0; trial < 5; ++trial) {
      random_state(c.model, rng, c.q0, q, v, 0.1);
      for (Eigen::Index i = 0; i < w.size(); ++i) w[i] = normal(rng);
      compute_all_terms(c.model, d, q, v);
      compute_constraint_terms(c.model, d, c.stance, &c.plane, cd);
      ASSERT_TRUE(compute_contact_maps(c.model, d, c.stance, cd));
      double w_B2 = 0.0;
      {
        AllocationGuard guard;
        w_B2 = reaction_map_adjoint(c.model, cd, w, B1t_w);
        EXPECT_EQ(guard.count(), 0u);
      }
      const VectorX ref = cd.force_from_torque.transpose() * w;
      const double ref_B2 = w.dot(cd.force_bias);
      EXPECT_LT((B1t_w - ref).norm(), 1e-9 * (1.0 + ref.norm())) << c.model.name() << " " << trial;
      EXPECT_NEAR(w_B2, ref_B2, 1e-9 * (1.0 + std::abs(ref_B2))) << c.model.name() << " " << trial;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 10);
}

// A M^-1 A^T summed over the feet's shared dofs only, against the dense product with M's Cholesky factor: on the
// controller's robots, the 66-dof one, and the paper's robot standing on E, F and its arm's tip D (an arm's chain
// and a leg's, with different depths, meeting at the root).
TEST(ConstrainedDynamics, GramOfSharedBranchesIsTheDenseProduct) {
  std::vector<std::pair<Model, Stance>> cases;
  for (const ControllerCase& c : controller_cases()) cases.emplace_back(c.model, c.stance);
  const LargeRobot big = large_legged_manipulator(25);
  cases.emplace_back(big.model, big.stance);
  const Model paper = paper_quadruped();
  const VectorX q0 = paper_quadruped_q0();
  cases.emplace_back(paper, Stance::at_configuration(paper, q0, {"E", "F", "D"}));
  std::mt19937 rng(9);
  int checked = 0;
  for (const auto& [model, stance] : cases) {
    Data d(model);
    ContactData cd(model, stance);
    const VectorX q_ref = model.name() == "paper_quadruped" ? q0 : VectorX(model.neutral());
    VectorX q, v;
    for (int trial = 0; trial < 5; ++trial, ++checked) {
      random_state(model, rng, q_ref, q, v, 0.3);
      compute_all_terms(model, d, q, v);
      compute_constraint_terms(model, d, stance, nullptr, cd);
      ASSERT_TRUE(factorize_contact_constraints(d, cd)) << model.name();
      const MatrixX ref = cd.A * d.M.llt().solve(MatrixX(cd.A.transpose()));
      EXPECT_LT((cd.AMinvAt - ref).norm(), 1e-10 * ref.norm()) << model.name() << " " << trial;
    }
  }
  EXPECT_EQ(checked, 20);
}
