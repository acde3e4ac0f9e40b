#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "alloc_counter.hpp"
#include "legstiff/center_of_mass.hpp"
#include "legstiff/dynamics.hpp"
#include "legstiff/planar_dynamics.hpp"
#include "legstiff/sample_models.hpp"
#include "legstiff/urdf.hpp"
#include "test_support.hpp"

using namespace legstiff;
using namespace legstiff_test;

namespace {

SE3 turned_about_z(double angle, double x, double y) {
  return SE3(Eigen::AngleAxisd(angle, Vector3::UnitZ()).toRotationMatrix(), Vector3(x, y, 0.0));
}

// A body whose inertia reaches out of the plane: a centre of mass off z = 0 and products of inertia about x and y,
// which the 2-D passes must leave out without changing what the plane sees.
Inertia off_plane_inertia(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Matrix3 A;
  for (int k = 0; k < 9; ++k) A(k / 3, k % 3) = u(rng);
  const Matrix3 I = 0.05 * (A * A.transpose() + Matrix3::Identity());
  return Inertia(1.0 + u(rng) * 0.5, Vector3(u(rng), u(rng), u(rng)) * 0.2, I);
}

// A random tree in the plane: a planar or welded root, 3 to 8 revolute joints about +z or -z, each below a random
// earlier body, at placements turned about z; gravity with a component along z, which does no work in the plane.
Model random_planar_tree(std::mt19937& rng, FloatingBase base, int n_joints) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  ModelBuilder b("planar_tree", base, "b0", off_plane_inertia(rng));
  for (int j = 1; j <= n_joints; ++j) {
    const std::string parent = "b" + std::to_string(std::uniform_int_distribution<int>(0, j - 1)(rng));
    const Vector3 axis(0.0, 0.0, u(rng) < 0.0 ? -1.0 : 1.0);
    b.add_joint("j" + std::to_string(j), JointType::Revolute, parent, turned_about_z(3.0 * u(rng), u(rng), u(rng)),
                axis, "b" + std::to_string(j), off_plane_inertia(rng));
  }
  b.add_frame("tip", "b" + std::to_string(n_joints), SE3(Matrix3::Identity(), Vector3(0.3, -0.1, 0.05)));
  b.set_gravity(Vector3(0.3, -9.81, 0.7));
  return b.build();
}

double rel_err(const MatrixX& a, const MatrixX& b) { return (a - b).norm() / std::max(b.norm(), 1.0); }

}  // namespace

TEST(PlanarDynamics, DetectsTreesThatStayInThePlaneOnly) {
  EXPECT_TRUE(paper_quadruped().xy_planar());
  EXPECT_FALSE(model_from_urdf(b1_z1_urdf(), FloatingBase::Spatial).xy_planar());
  const Inertia link(1.0, Vector3(0.1, 0.0, 0.0), Matrix3::Identity() * 0.01);
  auto one_joint = [&](const SE3& placement, const Vector3& axis, FloatingBase base) {
    ModelBuilder b("one", base, "body", link);
    b.add_joint("j", JointType::Revolute, "body", placement, axis, "link", link);
    return b.build().xy_planar();
  };
  EXPECT_TRUE(one_joint(turned_about_z(0.4, 0.1, 0.2), -Vector3::UnitZ(), FloatingBase::Planar));
  EXPECT_TRUE(one_joint(turned_about_z(0.4, 0.1, 0.2), Vector3::UnitZ(), FloatingBase::Fixed));
  EXPECT_FALSE(one_joint(turned_about_z(0.4, 0.1, 0.2), Vector3::UnitY(), FloatingBase::Planar));
  EXPECT_FALSE(one_joint(SE3(Matrix3::Identity(), Vector3(0.1, 0.0, 1e-9)), Vector3::UnitZ(), FloatingBase::Planar));
  const Matrix3 tilted = Eigen::AngleAxisd(1e-6, Vector3::UnitX()).toRotationMatrix();
  EXPECT_FALSE(one_joint(SE3(tilted, Vector3::Zero()), Vector3::UnitZ(), FloatingBase::Planar));
  EXPECT_FALSE(one_joint(SE3::Identity(), Vector3::UnitZ(), FloatingBase::Spatial));
  ModelBuilder p("prismatic", FloatingBase::Planar, "body", link);
  p.add_joint("slide", JointType::Prismatic, "body", SE3::Identity(), Vector3::UnitX(), "link", link);
  EXPECT_FALSE(p.build().xy_planar());
}

// compute_all_terms on a planar tree (the 2-D passes) against the 3-D passes, which crba, nonlinear_effects,
// forward_kinematics, compute_joint_jacobians and com_jacobian run on any model and which the Python tests check
// against Pinocchio.
TEST(PlanarDynamics, AllTermsMatchTheSpatialPasses) {
  std::mt19937 rng(11);
  std::vector<std::pair<Model, VectorX>> cases{{paper_quadruped(), paper_quadruped_q0()}};
  for (int t = 0; t < 12; ++t) {
    const FloatingBase base = t % 3 == 2 ? FloatingBase::Fixed : FloatingBase::Planar;
    Model m = random_planar_tree(rng, base, 3 + t % 6);
    VectorX q_ref = m.neutral();
    cases.emplace_back(std::move(m), std::move(q_ref));
  }
  int states = 0;
  for (const auto& [m, q_ref] : cases) {
    ASSERT_TRUE(m.xy_planar()) << m.name();
    Data planar(m), spatial(m);
    VectorX q, v;
    for (int i = 0; i < 10; ++i, ++states) {
      random_state(m, rng, q_ref, q, v);
      compute_all_terms(m, planar, q, v);
      EXPECT_LT(rel_err(planar.M, crba(m, spatial, q)), 1e-12);
      EXPECT_LT(rel_err(planar.J, spatial.J), 1e-12);
      EXPECT_LT(rel_err(planar.Jcom, com_jacobian(m, spatial, q)), 1e-12);
      EXPECT_LT(rel_err(planar.com, center_of_mass(m, spatial, q)), 1e-12);
      EXPECT_LT(rel_err(planar.nle, nonlinear_effects(m, spatial, q, v)), 1e-12);
      for (int b = 0; b < m.nbodies(); ++b) {
        EXPECT_LT(rel_err(planar.liMi[b].R, spatial.liMi[b].R), 1e-12);
        EXPECT_LT(rel_err(planar.liMi[b].p, spatial.liMi[b].p), 1e-12);
        EXPECT_LT(rel_err(planar.oMi[b].R, spatial.oMi[b].R), 1e-12);
        EXPECT_LT(rel_err(planar.oMi[b].p, spatial.oMi[b].p), 1e-12);
        EXPECT_LT(rel_err(planar.v[b], spatial.v[b]), 1e-12);
        EXPECT_LT(rel_err(planar.a[b], spatial.a[b]), 1e-12);
      }
      // The frame terms read from what the 2-D passes left.
      const int tip = m.has_frame("tip") ? m.frame_id("tip") : m.frame_id("D");
      const Matrix6X J_planar = get_frame_jacobian(m, planar, tip, ReferenceFrame::LocalWorldAligned);
      compute_joint_jacobians(m, spatial, q);
      const Matrix6X J_spatial = get_frame_jacobian(m, spatial, tip, ReferenceFrame::LocalWorldAligned);
      EXPECT_LT(rel_err(J_planar, J_spatial), 1e-12);
      // The contact rows' own 2-D path, over a buffer that held NaN: every entry is written.
      for (int rows : {2, 3}) {
        MatrixX translation = MatrixX::Constant(rows, m.nv(), std::numeric_limits<double>::quiet_NaN());
        detail::frame_translation_rows(m, planar, tip, translation);
        EXPECT_LT(rel_err(translation, J_spatial.topRows(rows)), 1e-12) << rows << " rows";
      }
      const Vector6 bias_planar = get_frame_bias_acceleration(m, planar, tip, ReferenceFrame::LocalWorldAligned);
      forward_kinematics(m, spatial, q, v);
      EXPECT_LT(rel_err(bias_planar, get_frame_bias_acceleration(m, spatial, tip, ReferenceFrame::LocalWorldAligned)),
                1e-12);
    }
  }
  EXPECT_EQ(states, 130);
}

TEST(PlanarDynamics, AllTermsDoNotAllocate) {
  const Model m = paper_quadruped();
  ASSERT_TRUE(m.xy_planar());
  Data d(m);
  std::mt19937 rng(3);
  VectorX q, v;
  random_state(m, rng, paper_quadruped_q0(), q, v);
  compute_all_terms(m, d, q, v);
  AllocationGuard guard;
  compute_all_terms(m, d, q, v);
  EXPECT_EQ(guard.count(), 0u);
}
