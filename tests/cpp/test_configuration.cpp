// The configuration manifold: integrate and difference are inverse to each other, keep the quaternion unit, and
// reduce to q + v on Euclidean coordinates.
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
