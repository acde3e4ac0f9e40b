#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "legstiff/constrained_dynamics.hpp"
#include "legstiff/dynamics.hpp"
#include "legstiff/error.hpp"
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
