// Frame kinematics against central finite differences of the frame placements (an independent reference): the
// translational Jacobian, and dJ/dt v as the second difference of the frame position along a path.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "legstiff/configuration.hpp"
#include "legstiff/data.hpp"
#include "legstiff/dynamics.hpp"
#include "legstiff/kinematics.hpp"
#include "legstiff/urdf.hpp"
#include "test_support.hpp"

using namespace legstiff;
using namespace legstiff_test;

namespace {

Vector3 position(const Model& m, const VectorX& q, int frame) {
  Data d(m);
  return frame_placement(m, d, q, frame).p;
}

void check_model(const Model& m, const VectorX& q_ref, const std::vector<std::string>& frames) {
  std::mt19937 rng(11);
  Data data(m);
  for (int trial = 0; trial < 4; ++trial) {
    VectorX q, v;
    random_state(m, rng, q_ref, q, v, 0.5);
    compute_all_terms(m, data, q, v);
    for (const auto& name : frames) {
      const int f = m.frame_id(name);
      const MatrixX J = get_frame_jacobian_translation(m, data, f);
      const MatrixX J_fd = finite_difference(m, [&](const VectorX& x) { return VectorX(position(m, x, f)); }, q);
      EXPECT_LT((J - J_fd).cwiseAbs().maxCoeff(), 1e-6) << m.name() << " " << name;
      // d2/dt2 r(q (+) t v) at t = 0 is J a + dJ v with a = 0: the bias acceleration's linear part.
      const double h = 1e-4;
      VectorX qp(m.nq()), qm(m.nq());
      integrate(m, q, h * v, qp);
      integrate(m, q, -h * v, qm);
      const Vector3 second = (position(m, qp, f) - 2.0 * position(m, q, f) + position(m, qm, f)) / (h * h);
      const Vector3 bias = get_frame_bias_acceleration(m, data, f).head<3>();
      EXPECT_LT((bias - second).norm(), 1e-4 * (1.0 + second.norm())) << m.name() << " " << name;
    }
  }
}

}  // namespace

TEST(Kinematics, JacobianAndBiasAccelerationMatchFiniteDifferencesOnThePaperRobot) {
  const PaperScene s;
  check_model(s.model, s.q0, {"D", "E", "F"});
}

TEST(Kinematics, JacobianAndBiasAccelerationMatchFiniteDifferencesOnB1Z1) {
  const Model b1 = model_from_urdf(b1_z1_urdf(), FloatingBase::Spatial);
  check_model(b1, b1_stand_q(b1), {"FR_foot", "RL_foot", "gripperMover"});
}

// A revolute and a continuous joint about each of +-x, +-y, +-z (the fast path) and about an oblique axis (the
// general one), under a rotated placement: the child's orientation is placement R times Eigen's AngleAxis.
TEST(Kinematics, JointRotationsMatchAngleAxisAboutEveryAxis) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> angle(-3.0, 3.0);
  const Inertia link(1.0, Vector3(0.1, 0.0, 0.0), Matrix3::Identity() * 0.01);
  std::vector<Vector3> axes;
  for (int k = 0; k < 3; ++k) axes.insert(axes.end(), {Vector3::Unit(k), -Vector3::Unit(k)});
  axes.push_back(Vector3(0.0, -2.5, 0.0));  // not unit: the model normalises it to -e_y
  axes.push_back(Vector3(0.3, -0.5, 0.8).normalized());
  int fast = 0, general = 0;  // joints on each path: both must be reached
  for (const Vector3& given : axes) {
    const Vector3 axis = given.normalized();
    const SE3 placement(Eigen::AngleAxisd(angle(rng), Vector3(1.0, 2.0, -0.5).normalized()).toRotationMatrix(),
                        Vector3(0.1, 0.2, 0.3));
    ModelBuilder b("one_joint", FloatingBase::Fixed, "base", link);
    const int rev = b.add_joint("rev", JointType::Revolute, "base", placement, axis, "a", link);
    const int cont = b.add_joint("cont", JointType::Continuous, "base", placement, axis, "b", link);
    const Model m = b.build();
    // The model marks a coordinate axis once, for the fast turn; an oblique one takes Rodrigues.
    const bool coordinate = (axis.array().abs() == 1.0).any();
    for (int body : {rev, cont}) {
      const int k = m.bodies()[body].axis_coordinate;
      EXPECT_EQ(k >= 0, coordinate) << axis.transpose();
      if (k >= 0) EXPECT_EQ(std::abs(axis[k]), 1.0) << axis.transpose();
      (k >= 0 ? fast : general) += 1;
    }
    Data d(m);
    for (int trial = 0; trial < 5; ++trial) {
      const double qr = angle(rng), qc = angle(rng);
      VectorX q(3);
      q << qr, std::cos(qc), std::sin(qc);
      forward_kinematics(m, d, q);
      const Matrix3 want_rev = placement.R * Eigen::AngleAxisd(qr, axis).toRotationMatrix();
      const Matrix3 want_cont = placement.R * Eigen::AngleAxisd(qc, axis).toRotationMatrix();
      EXPECT_LT((d.oMi[rev].R - want_rev).cwiseAbs().maxCoeff(), 1e-14) << axis.transpose();
      EXPECT_LT((d.oMi[cont].R - want_cont).cwiseAbs().maxCoeff(), 1e-14) << axis.transpose();
      EXPECT_LT((d.oMi[rev].p - placement.p).norm(), 1e-15);
    }
  }
  EXPECT_EQ(fast, 14);
  EXPECT_EQ(general, 2);
}
