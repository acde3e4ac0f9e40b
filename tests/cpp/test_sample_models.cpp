// The paper's planar quadruped against its specification (docs/paper_example.md) in closed form, and the B1+Z1
// standing configuration's checks.
#include <gtest/gtest.h>

#include <cmath>

#include "legstiff/error.hpp"
#include "legstiff/kinematics.hpp"
#include "legstiff/sample_models.hpp"

using namespace legstiff;

namespace {

// Tip of a planar two-link chain from `base` at absolute angles a1 and a1 + a2, links of length l.
Vector3 tip(const Vector3& base, double a1, double a2, double l) {
  return base + l * Vector3(std::cos(a1), std::sin(a1), 0) + l * Vector3(std::cos(a1 + a2), std::sin(a1 + a2), 0);
}

}  // namespace

TEST(SampleModels, PaperQuadrupedMatchesItsSpecificationInClosedForm) {
  const Model m = paper_quadruped();
  const VectorX q0 = paper_quadruped_q0();
  const double l = 0.2;
  EXPECT_EQ(m.nq(), 9);
  EXPECT_EQ(m.na(), 6);
  EXPECT_DOUBLE_EQ(m.total_mass(), 2.0 + 6 * 1.0);
  EXPECT_EQ(m.gravity(), Vector3(0.0, -9.81, 0.0));
  for (int i = 1; i < m.nbodies(); ++i)
    EXPECT_NEAR(m.bodies()[i].inertia.rotational(2, 2), 1.0 * l * l / 12.0, 1e-15) << m.bodies()[i].name;
  // Random configurations: the feet and the arm's tip where the chain's closed form puts them.
  Data d(m);
  for (int trial = 0; trial < 20; ++trial) {
    VectorX q = q0 + 0.3 * VectorX::Random(9);
    const Vector3 body(q[0], q[1], 0.0), x_axis(std::cos(q[2]), std::sin(q[2]), 0.0);
    const Vector3 F = tip(body - l * x_axis, q[2] + q[3], q[4], l);
    const Vector3 E = tip(body + l * x_axis, q[2] + q[5], q[6], l);
    const Vector3 D = tip(body, q[2] + q[7], q[8], l);
    EXPECT_LT((frame_placement(m, d, q, m.frame_id("F")).p - F).norm(), 1e-14);
    EXPECT_LT((frame_placement(m, d, q, m.frame_id("E")).p - E).norm(), 1e-14);
    EXPECT_LT((frame_placement(m, d, q, m.frame_id("D")).p - D).norm(), 1e-14);
  }
  // At q0 the feet close their loops on E = (l, 0) and F = (-l, 0).
  EXPECT_LT((frame_placement(m, d, q0, m.frame_id("E")).p - Vector3(l, 0, 0)).norm(), 1e-12);
  EXPECT_LT((frame_placement(m, d, q0, m.frame_id("F")).p - Vector3(-l, 0, 0)).norm(), 1e-12);
}

TEST(SampleModels, TheB1StandingConfigurationNamesAModelItDoesNotFit) {
  try {
    b1_z1_standing_configuration(paper_quadruped());
    ADD_FAILURE() << "no Error thrown";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'paper_quadruped'"), std::string::npos) << e.what();
  }
}
