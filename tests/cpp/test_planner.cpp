#include <gtest/gtest.h>

#include <algorithm>

#include "legstiff/error.hpp"
#include "legstiff/kinematics.hpp"
#include "legstiff/planner.hpp"
#include "legstiff/sample_models.hpp"
#include "test_support.hpp"

using namespace legstiff;

namespace {

struct PaperProblem : legstiff_test::PaperScene {
  PlannerTarget target;
  PlannerSettings settings;
  PaperProblem() {
    // docs/paper_example.md: 5 cm up the plane along t = (-0.5, 0.866), 0.01 m into it.
    target.position = plane.point() + 0.05 * Vector3(-0.5, std::sqrt(3.0) / 2, 0.0) - 0.01 * plane.normal();
    settings.stability_margin = 2 * 0.2 / 3;
  }
};

}  // namespace

TEST(Planner, PaperExampleBothBackends) {
  double cost[2];
  for (int b = 0; b < 2; ++b) {
    PaperProblem p;
    p.settings.backend = b == 0 ? PlannerBackend::Ipopt : PlannerBackend::NloptSlsqp;
    const PlannerResult r = plan_final_configuration(p.model, p.stance, p.plane, "D", p.target, p.q0, p.settings);
    ASSERT_EQ(r.status, PlannerStatus::Solved) << r.message;
    for (const auto& kv : r.residuals) EXPECT_LE(kv.second, 1e-8) << kv.first;
    EXPECT_LT((r.end_effector - p.target.position).norm(), 1e-6);
    EXPECT_LE(std::abs(r.center_of_mass.x()), 0.2 / 3 + 1e-9);
    EXPECT_LE(r.tau.cwiseAbs().maxCoeff(), 10.0 + 1e-9);
    cost[b] = r.cost;
  }
  EXPECT_NEAR(cost[0], cost[1], 0.01 * cost[0]);
}

TEST(Planner, RejectsBadInput) {
  PaperProblem p;
  PlannerTarget bad = p.target;
  bad.position.x() = std::nan("");
  EXPECT_THROW(plan_final_configuration(p.model, p.stance, p.plane, "D", bad, p.q0, p.settings), Error);
  bad = p.target;
  bad.orientation = Matrix3::Identity();
  EXPECT_THROW(plan_final_configuration(p.model, p.stance, p.plane, "D", bad, p.q0, p.settings), Error);
  PlannerSettings s = p.settings;
  s.q_min = VectorX::Constant(9, 1.0);
  s.q_max = VectorX::Constant(9, -1.0);
  EXPECT_THROW(plan_final_configuration(p.model, p.stance, p.plane, "D", p.target, p.q0, s), Error);
}

TEST(Planner, UnreachableTargetIsInfeasibleNotAnException) {
  PaperProblem p;
  PlannerTarget far = p.target;
  far.position.y() += 1.0;
  const PlannerResult r = plan_final_configuration(p.model, p.stance, p.plane, "D", far, p.q0, p.settings);
  EXPECT_EQ(r.status, PlannerStatus::Infeasible);
  EXPECT_FALSE(r.violated.empty());
}

// An NLopt run cut by its evaluation limit is MAX_ITERATIONS, never SOLVED, even where its residuals are small.
TEST(Planner, NloptEvaluationLimitIsNotSolved) {
  PaperProblem p;
  p.settings.backend = PlannerBackend::NloptSlsqp;
  p.settings.max_iterations = 1;
  const PlannerResult r = plan_final_configuration(p.model, p.stance, p.plane, "D", p.target, p.q0, p.settings);
  EXPECT_NE(r.status, PlannerStatus::Solved) << r.message;
  EXPECT_NE(r.message.find("result 5"), std::string::npos) << r.message;  // nlopt::MAXEVAL_REACHED
}

// The paper's robot with continuous arm joints plans the revolute twin's posture: the (cos, sin) pairs are unit
// and at the twin's angles, the cost and torques equal, with both backends.
TEST(Planner, ContinuousArmJointsPlanTheRevoluteTwinsPosture) {
  for (int b = 0; b < 2; ++b) {
    PaperProblem p;
    p.settings.backend = b == 0 ? PlannerBackend::Ipopt : PlannerBackend::NloptSlsqp;
    const Model rev = legstiff_test::rebuilt_with(p.model, {"shoulder", "elbow"}, JointType::Revolute);
    const Model con = legstiff_test::rebuilt_with(p.model, {"shoulder", "elbow"}, JointType::Continuous);
    const VectorX q0c = legstiff_test::continuous_q(rev, con, p.q0);
    auto plan = [&](const Model& m, const VectorX& q0) {
      const Stance st = Stance::at_configuration(m, q0, {"E", "F"});
      const CompliantPlane pl(m, "D", p.plane.point(), p.plane.normal(), p.plane.stiffness());
      return plan_final_configuration(m, st, pl, "D", p.target, q0, p.settings);
    };
    const PlannerResult r = plan(rev, p.q0), c = plan(con, q0c);
    ASSERT_EQ(r.status, PlannerStatus::Solved) << r.message;
    ASSERT_EQ(c.status, PlannerStatus::Solved) << c.message;
    for (const auto& kv : c.residuals) EXPECT_LE(kv.second, 1e-8) << kv.first;
    EXPECT_TRUE(std::any_of(c.residuals.begin(), c.residuals.end(),
                            [](const auto& kv) { return kv.first == "continuous_joint_norm"; }));
    EXPECT_LT((c.q - legstiff_test::continuous_q(rev, con, r.q)).cwiseAbs().maxCoeff(), 1e-5);
    EXPECT_NEAR(c.cost, r.cost, 1e-6 * r.cost);
    EXPECT_LT((c.tau - r.tau).cwiseAbs().maxCoeff(), 1e-4);
  }
}
