// The configuration manifold: integrate and difference are inverse to each other, keep the quaternion unit, and
// reduce to q + v on Euclidean coordinates; a continuous joint's (cos, sin) turns by its velocity.
#include <gtest/gtest.h>

#include "legstiff/configuration.hpp"
#include "legstiff/error.hpp"
#include "legstiff/urdf.hpp"
#include "test_support.hpp"

using namespace legstiff;
using namespace legstiff_test;

TEST(Configuration, IntegrateAndDifferenceAreInverse) {
  const Model b1 = model_from_urdf(b1_z1_urdf(), FloatingBase::Spatial);
  const PaperScene paper;
  std::mt19937 rng(5);
  for (const Model* m : {&b1, &paper.model}) {
    const VectorX q_ref = m == &b1 ? b1_stand_q(b1) : paper.q0;
    for (int trial = 0; trial < 20; ++trial) {
      VectorX q, v;
      random_state(*m, rng, q_ref, q, v, 1.0);
      VectorX q1(m->nq()), back(m->nv());
      integrate(*m, q, v, q1);
      difference(*m, q, q1, back);
      EXPECT_LT((back - v).cwiseAbs().maxCoeff(), 1e-10) << m->name();
      if (m->floating_base() == FloatingBase::Spatial) EXPECT_NEAR(q1.segment<4>(3).norm(), 1.0, 1e-12);
      // The joints are Euclidean: their coordinates simply add.
      EXPECT_LT((q1.tail(m->na()) - q.tail(m->na()) - v.tail(m->na())).cwiseAbs().maxCoeff(), 1e-12);
    }
  }
}

TEST(Configuration, RejectsNonUnitQuaternionsAndWrongSizes) {
  const Model b1 = model_from_urdf(b1_z1_urdf(), FloatingBase::Spatial);
  VectorX q = b1_stand_q(b1);
  q[6] = 2.0;
  EXPECT_THROW(check_configuration(b1, q), Error);
  EXPECT_THROW(check_configuration(b1, VectorX::Zero(3)), Error);
  EXPECT_THROW(check_velocity(b1, VectorX::Zero(b1.nv() + 1)), Error);
}

TEST(Configuration, AContinuousJointTurnsItsCosSinPairTheShortestWay) {
  const PaperScene paper;
  const Model revolute = rebuilt_with(paper.model, {"shoulder", "elbow"}, JointType::Revolute);
  const Model continuous = rebuilt_with(paper.model, {"shoulder", "elbow"}, JointType::Continuous);
  ASSERT_EQ(continuous.nq(), revolute.nq() + 2);
  ASSERT_EQ(continuous.nv(), revolute.nv());
  EXPECT_EQ(continuous_q(revolute, continuous, revolute.neutral()), continuous.neutral());
  std::mt19937 rng(11);
  int wrapped = 0;
  for (int trial = 0; trial < 40; ++trial) {
    VectorX q, v;
    random_state(revolute, rng, paper.q0, q, v, 2.0);
    v *= 2.0;  // up to 4 rad a step: some turns go past pi
    VectorX q1(revolute.nq()), c1(continuous.nq()), back(continuous.nv());
    const VectorX c = continuous_q(revolute, continuous, q);
    check_configuration(continuous, c);
    integrate(revolute, q, v, q1);
    integrate(continuous, c, v, c1);
    // The closed form: the angles add, and (cos, sin) of the sum is where the pair lands.
    EXPECT_LT((c1 - continuous_q(revolute, continuous, q1)).cwiseAbs().maxCoeff(), 1e-12);
    difference(continuous, c, c1, back);
    for (int k = 0; k < continuous.nv(); ++k) {
      const Body* body = nullptr;
      for (const Body& b : continuous.bodies())
        if (b.nv == 1 && b.idx_v == k) body = &b;
      const bool turns = body && body->joint_type == JointType::Continuous;
      // A continuous joint's difference is the shortest angle, v wrapped into (-pi, pi].
      const double expected = turns ? std::remainder(v[k], 2.0 * M_PI) : v[k];
      wrapped += turns && std::abs(v[k]) > M_PI;
      EXPECT_NEAR(back[k], expected, 1e-10) << continuous.joint_names()[k];
    }
  }
  EXPECT_GT(wrapped, 0);  // the wrap was reached
}

TEST(Configuration, ACosSinPairOffTheCircleIsNamedAndNormalizeFixesIt) {
  const PaperScene paper;
  const Model m = rebuilt_with(paper.model, {"elbow"}, JointType::Continuous);
  VectorX q = continuous_q(rebuilt_with(paper.model, {"elbow"}, JointType::Revolute), m, paper.q0);
  const int k = m.bodies().back().idx_q;
  ASSERT_EQ(m.bodies().back().joint_name, "elbow");
  q.segment<2>(k) *= 3.0;
  try {
    check_configuration(m, q);
    FAIL() << "accepted a (cos, sin) of norm 3";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("continuous joint 'elbow'"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(is_valid_state(m, q, VectorX::Zero(m.nv())));
  normalize(m, q);
  EXPECT_NEAR(q.segment<2>(k).norm(), 1.0, 1e-15);
  EXPECT_NO_THROW(check_configuration(m, q));
  q.segment<2>(k).setZero();
  EXPECT_THROW(normalize(m, q), Error);
}

TEST(Configuration, IntegrateJointsIsIntegrateWithTheBaseStillAndChecksItsSizes) {
  const Model revolute = model_from_urdf(b1_z1_urdf(), FloatingBase::Spatial);
  const Model continuous = rebuilt_with(revolute, b1_arm_joints(), JointType::Continuous);
  const PaperScene paper;
  std::mt19937 rng(11);
  for (const Model* m : {&revolute, &continuous, &paper.model}) {
    for (int trial = 0; trial < 10; ++trial) {
      VectorX q, v;
      random_state(*m, rng, m->neutral(), q, v, 2.0);
      VectorX full = VectorX::Zero(m->nv());
      full.tail(m->na()) = v.tail(m->na());
      VectorX expected(m->nq()), got(m->nq());
      integrate(*m, q, full, expected);
      integrate_joints(*m, q, v.tail(m->na()), got);
      EXPECT_LT((got - expected).cwiseAbs().maxCoeff(), 1e-12) << m->name();
      EXPECT_EQ(got.head(m->root_nq()), q.head(m->root_nq())) << "the base is copied exactly";
      integrate_joints(*m, q, v.tail(m->na()), q);  // in place
      EXPECT_LT((q - expected).cwiseAbs().maxCoeff(), 1e-12) << m->name();
    }
  }
  VectorX q = revolute.neutral(), out(revolute.nq());
  try {
    integrate_joints(revolute, q, VectorX::Zero(revolute.nv()), out);
    ADD_FAILURE() << "a step of size nv was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("dq_joints"), std::string::npos) << e.what();
  }
}
