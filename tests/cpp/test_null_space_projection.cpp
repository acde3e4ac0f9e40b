#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/QR>

#include "alloc_counter.hpp"
#include "legstiff/constrained_dynamics.hpp"
#include "legstiff/dynamics.hpp"
#include "legstiff/mass_factorization.hpp"
#include "legstiff/null_space_projection.hpp"
#include "legstiff/urdf.hpp"
#include "test_support.hpp"

using namespace legstiff;
using namespace legstiff_test;

namespace {

struct Scene {
  Model model;
  VectorX q0;
  Stance stance;
};

std::vector<Scene> scenes() {
  std::vector<Scene> out;
  PaperScene p;
  out.push_back({p.model, p.q0, p.stance});
  Model b1 = model_from_urdf(b1_z1_urdf(), FloatingBase::Spatial);  // the suite requires example-robot-data
  const VectorX q = b1_stand_q(b1);
  out.push_back({b1, q, Stance::at_configuration(b1, q, {"FR_foot", "FL_foot", "RR_foot", "RL_foot"})});
  // Three feet: the lifted leg's dofs lie between those of feet in the stance (the dofs out of order).
  out.push_back({b1, q, Stance::at_configuration(b1, q, {"FR_foot", "FL_foot", "RR_foot"})});
  return out;
}

// The independent reference: an orthonormal basis of null(A) from Eigen's column-pivoting QR of the whole A^T.
MatrixX reference_null_space(const MatrixX& A) {
  Eigen::ColPivHouseholderQR<MatrixX> qr(A.transpose());
  const MatrixX Q = qr.householderQ();
  return Q.rightCols(A.cols() - qr.rank());
}

// Whether the dofs that move a foot (and the root's) come first: where they do not, C_K's rows scatter among the free
// dofs' in null_space_inertia.
bool constrained_dofs_first(const Model& model, const MatrixX& A) {
  bool free_seen = false;
  for (int j = 0; j < model.nv(); ++j) {
    const bool constrained = j < model.root_nv() || A.col(j).norm() > 0.0;
    if (constrained && free_seen) return false;
    free_seen = free_seen || !constrained;
  }
  return true;
}

}  // namespace

TEST(NullSpaceProjection, SpansTheNullSpaceOfTheWholeA) {
  std::mt19937 rng(11);
  int in_order = 0, out_of_order = 0;  // scenes with the feet's dofs first, and with them among the free ones
  for (const Scene& s : scenes()) {
    Data d(s.model);
    ContactData cd(s.model, s.stance);
    NullSpaceProjection p(s.model, s.stance);
    VectorX q, v;
    for (int k = 0; k < 5; ++k) {
      random_state(s.model, rng, s.q0, q, v, 0.1);
      compute_all_terms(s.model, d, q, v);
      compute_constraint_terms(s.model, d, s.stance, nullptr, cd);
      ASSERT_TRUE(p.compute_basis(cd.A));
      if (k == 0) (constrained_dofs_first(s.model, cd.A) ? in_order : out_of_order)++;
      const MatrixX& C = p.basis();
      const int nv = s.model.nv(), na = s.model.na();
      ASSERT_EQ(C.rows(), nv);
      ASSERT_EQ(C.cols(), nv - s.stance.rows());
      EXPECT_LT((cd.A * C).norm(), 1e-12);
      EXPECT_LT((C.transpose() * C - MatrixX::Identity(C.cols(), C.cols())).norm(), 1e-12);
      // The same subspace as the reference's: each projector onto it agrees.
      const MatrixX R = reference_null_space(cd.A);
      EXPECT_LT((C * C.transpose() - R * R.transpose()).norm(), 1e-10);
      EXPECT_LT((p.actuation() - C.bottomRows(na).transpose()).norm(), 0.0 + 1e-15);
      // rhs = C^T (M u + h_k).
      const VectorX u = VectorX::Random(nv);
      p.project(d.M, u, cd.bias_with_plane);
      EXPECT_LT((p.rhs() - C.transpose() * (d.M * u + cd.bias_with_plane)).norm(), 1e-10);
      // K = C^T M C from C's structure and M's tree factor: the dense product, and allocation-free.
      MassFactorization factor(s.model);
      ASSERT_TRUE(factor.compute(d.M));
      MatrixX K = MatrixX::Constant(C.cols(), C.cols(), std::nan(""));
      {
        AllocationGuard guard;
        p.null_space_inertia(factor, d.M, K);
        EXPECT_EQ(guard.count(), 0u);
      }
      const MatrixX K_dense = C.transpose() * d.M * C;
      EXPECT_LT((K - K_dense).norm(), 1e-12 * (1.0 + K_dense.norm())) << s.model.name();
    }
  }
  EXPECT_GE(in_order, 1);
  EXPECT_GE(out_of_order, 1);
}

TEST(NullSpaceProjection, ADofThatMovesNoFootIsItsOwnDirection) {
  // The paper's arm (its last two joints) moves neither foot: its columns of A are zero.
  PaperScene s;
  Data d(s.model);
  ContactData cd(s.model, s.stance);
  compute_all_terms(s.model, d, s.q0, VectorX::Zero(9));
  compute_constraint_terms(s.model, d, s.stance, nullptr, cd);
  int free_dofs = 0;
  NullSpaceProjection p(s.model, s.stance);
  ASSERT_TRUE(p.compute_basis(cd.A));
  for (int j = 0; j < 9; ++j) {
    if (cd.A.col(j).norm() > 0.0) continue;
    ++free_dofs;
    // Exactly one column of C is e_j, and every other column is zero at j.
    EXPECT_NEAR(p.basis().row(j).cwiseAbs().maxCoeff(), 1.0, 0.0);
    EXPECT_NEAR(p.basis().row(j).cwiseAbs().sum(), 1.0, 0.0);
  }
  EXPECT_EQ(free_dofs, 2);
}

TEST(NullSpaceProjection, LeastEffortSolutionAndItsNullSpaceMatchTheClosedForm) {
  std::mt19937 rng(12);
  for (const Scene& s : scenes()) {
    Data d(s.model);
    ContactData cd(s.model, s.stance);
    NullSpaceProjection p(s.model, s.stance);
    const int na = s.model.na();
    VectorX q, v;
    for (int k = 0; k < 5; ++k) {
      random_state(s.model, rng, s.q0, q, v, 0.1);
      compute_all_terms(s.model, d, q, v);
      compute_constraint_terms(s.model, d, s.stance, nullptr, cd);
      ASSERT_TRUE(p.compute_basis(cd.A));
      p.project(d.M, VectorX::Random(s.model.nv()), cd.bias_with_plane);
      const VectorX w_inv = (VectorX::Random(na).array() + 1.5).matrix();  // W^-1 in [0.5, 2.5]
      VectorX tau = VectorX::Zero(na);
      ASSERT_TRUE(p.min_norm(w_inv, tau));
      // tau = W^-1 B^T (B W^-1 B^T)^-1 rhs, by dense normal equations.
      const MatrixX& B = p.actuation();
      const MatrixX BW = B * w_inv.asDiagonal();
      const VectorX expected = BW.transpose() * (BW * B.transpose()).ldlt().solve(p.rhs());
      EXPECT_LT((tau - expected).norm(), 1e-9 * (1.0 + expected.norm()));
      MatrixX Z = MatrixX::Zero(na, p.free_directions());
      p.equality_null_space(w_inv, Z);
      ASSERT_EQ(p.free_directions(), na - B.rows());
      EXPECT_LT((B * Z).norm(), 1e-12);
      // Z^T W Z = I, and tau is W-orthogonal to it (the effort splits into |z|^2 and a constant).
      const MatrixX ZWZ = Z.transpose() * w_inv.cwiseInverse().asDiagonal() * Z;
      EXPECT_LT((ZWZ - MatrixX::Identity(Z.cols(), Z.cols())).norm(), 1e-12);
      EXPECT_LT((Z.transpose() * w_inv.cwiseInverse().asDiagonal() * tau).norm(), 1e-9 * (1.0 + tau.norm()));
    }
  }
}

TEST(NullSpaceProjection, RedundantContactsAreReported) {
  LargeRobot r = large_legged_manipulator(2);
  const Stance st = Stance::at_configuration(r.model, r.q0, {"fr_foot", "fr_foot_alias", "fl_foot", "rr_foot"});
  Data d(r.model);
  ContactData cd(r.model, st);
  compute_all_terms(r.model, d, r.q0, VectorX::Zero(r.model.nv()));
  compute_constraint_terms(r.model, d, st, nullptr, cd);
  NullSpaceProjection p(r.model, st);
  EXPECT_FALSE(p.compute_basis(cd.A));
}

TEST(NullSpaceProjection, MakesNoHeapAllocation) {
  const Scene s = scenes()[1];
  Data d(s.model);
  ContactData cd(s.model, s.stance);
  NullSpaceProjection p(s.model, s.stance);
  compute_all_terms(s.model, d, s.q0, VectorX::Zero(s.model.nv()));
  compute_constraint_terms(s.model, d, s.stance, nullptr, cd);
  const VectorX u = VectorX::Constant(s.model.nv(), 0.1), w_inv = VectorX::Ones(s.model.na());
  VectorX tau = VectorX::Zero(s.model.na());
  MatrixX Z = MatrixX::Zero(s.model.na(), p.free_directions());
  AllocationGuard guard;
  ASSERT_TRUE(p.compute_basis(cd.A));
  p.project(d.M, u, cd.bias_with_plane);
  ASSERT_TRUE(p.min_norm(w_inv, tau));
  p.equality_null_space(w_inv, Z);
  EXPECT_EQ(guard.count(), 0u);
}
