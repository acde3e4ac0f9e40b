#include <gtest/gtest.h>

#include <algorithm>

#include "legstiff/controller.hpp"
#include "legstiff/error.hpp"
#include "legstiff/path_check.hpp"
#include "legstiff/planner.hpp"
#include "legstiff/simulator.hpp"
#include "legstiff/urdf.hpp"
#include "test_support.hpp"

using namespace legstiff;
using namespace legstiff_test;

namespace {

// Runs f and returns the Error's message; fails the test when nothing is thrown.
template <typename F>
std::string error_of(F f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no Error thrown";
  return "";
}

struct B1Scene {
  Model model = model_from_urdf(b1_z1_urdf(), FloatingBase::Spatial);
  VectorX q0 = model.neutral();
  Stance stance = Stance::at_configuration(model, q0, {"FR_foot", "FL_foot", "RR_foot", "RL_foot"});
  CompliantPlane plane{model, "gripperMover", Vector3(1.0, 0.0, 0.5), Vector3(-1.0, 0.0, 0.0), 1000.0};
};

}  // namespace

TEST(Model, SignatureIdentifiesTheDescription) {
  const Model a = paper_quadruped(), b = paper_quadruped();
  EXPECT_EQ(a.signature(), b.signature());
  EXPECT_NE(a.signature(), 0u);
  PaperQuadrupedParameters p;
  p.link_mass *= 1.01;  // same names and sizes, other dynamics
  EXPECT_NE(paper_quadruped(p).signature(), a.signature());
  EXPECT_EQ(model_from_urdf(b1_z1_urdf(), FloatingBase::Spatial).signature(),
            model_from_urdf(b1_z1_urdf(), FloatingBase::Spatial).signature());
  EXPECT_NE(model_from_urdf(b1_z1_urdf(), FloatingBase::Spatial).signature(),
            model_from_urdf(b1_z1_urdf(), FloatingBase::Fixed).signature());
}

// Objects built on one robot are rejected, at construction, by everything built on another: no abort from the
// noexcept loop and no silent use of another robot's frame indices.
TEST(Model, ObjectsOfAnotherModelAreRejectedNamingBoth) {
  const PaperScene paper;
  const B1Scene b1;
  std::string msg = error_of([&] { Controller(paper.model, paper.stance, b1.plane); });
  EXPECT_NE(msg.find("compliant plane"), std::string::npos) << msg;
  EXPECT_NE(msg.find("b1"), std::string::npos) << msg;
  EXPECT_NE(msg.find("paper_quadruped"), std::string::npos) << msg;
  msg = error_of([&] { Controller(b1.model, paper.stance, b1.plane); });
  EXPECT_NE(msg.find("stance was built for model 'paper_quadruped'"), std::string::npos) << msg;
  error_of([&] { Simulator(paper.model, b1.stance, paper.plane); });
  error_of([&] { Simulator(paper.model, paper.stance, b1.plane); });
  error_of([&] { ContactData(paper.model, b1.stance); });

  Controller ctrl(paper.model, paper.stance, paper.plane);
  auto b1_ref = std::make_shared<ConstantReference>(b1.model, b1.q0);
  msg = error_of([&] { ctrl.set_reference(b1_ref); });
  EXPECT_NE(msg.find("reference"), std::string::npos) << msg;
  msg = error_of([&] { ctrl.set_reference(std::make_shared<TimeShiftedReference>(b1_ref, 2.0)); });
  EXPECT_NE(msg.find("reference"), std::string::npos) << msg;  // a shift keeps the model it was built on
  error_of([&] { check_path(ctrl, *b1_ref, 0.0, 1.0, 3); });
  PlannerTarget target;
  target.position = Vector3(0.5, 0.3, 0.0);
  error_of([&] {
    plan_final_configuration(paper.model, b1.stance, paper.plane, "D", target, paper.q0, PlannerSettings());
  });
  // A model of the same name but other parameters is another model too.
  PaperQuadrupedParameters p;
  p.body_mass += 1.0;
  const Model heavier = paper_quadruped(p);
  msg = error_of([&] { Controller(heavier, paper.stance, std::nullopt); });
  EXPECT_NE(msg.find("a different tree of the same name"), std::string::npos) << msg;
}

TEST(Model, EveryBodysInertiaIsValidatedTheRootsAndFixedBodiesIncluded) {
  const Inertia good(1.0, Vector3::Zero(), Matrix3::Identity() * 0.01);
  Inertia nan_root = good;
  nan_root.rotational(0, 0) = std::nan("");
  std::string msg = error_of([&] { ModelBuilder("m", FloatingBase::Spatial, "trunk", nan_root); });
  EXPECT_NE(msg.find("body 'trunk'"), std::string::npos) << msg;
  Inertia indefinite = good;
  indefinite.rotational(2, 2) = -0.5;
  msg = error_of([&] { ModelBuilder("m", FloatingBase::Spatial, "trunk", indefinite); });
  EXPECT_NE(msg.find("positive semi-definite"), std::string::npos) << msg;
  Inertia skewed = good;
  skewed.rotational(0, 1) = 0.005;  // not mirrored in (1, 0)
  ModelBuilder b("m", FloatingBase::Spatial, "trunk", good);
  msg = error_of([&] { b.add_fixed_body("trunk", SE3(), "bracket", skewed); });
  EXPECT_NE(msg.find("body 'bracket'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("not symmetric"), std::string::npos) << msg;
  Inertia far = good;
  far.com.x() = std::numeric_limits<double>::infinity();
  msg = error_of([&] { b.add_fixed_body("trunk", SE3(), "bracket", far); });
  EXPECT_NE(msg.find("finite"), std::string::npos) << msg;
  // A valid fixed body is merged into its host: the model is built, with the host's mass the sum.
  b.add_fixed_body("trunk", SE3(), "bracket", good);
  EXPECT_NEAR(b.build().total_mass(), 2.0, 1e-15);
}

TEST(Model, AnInertiaNoRigidBodyHasIsNotedNamingTheBody) {
  // diag(0.1, 0.1, 0.5): Izz above Ixx + Iyy, which no distribution of mass gives. A cube's (all equal) is fine.
  const Inertia cube(1.0, Vector3::Zero(), Matrix3::Identity() * 0.1);
  const Inertia impossible(1.0, Vector3::Zero(), Vector3(0.1, 0.1, 0.5).asDiagonal());
  ModelBuilder b("m", FloatingBase::Spatial, "trunk", cube);
  b.add_joint("hinge", JointType::Revolute, "trunk", SE3(), Vector3::UnitZ(), "paddle", impossible);
  const Model m = b.build();
  ASSERT_EQ(m.notes().size(), 1u);
  EXPECT_NE(m.notes()[0].find("body 'paddle'"), std::string::npos) << m.notes()[0];
  EXPECT_NE(m.notes()[0].find("triangle inequality"), std::string::npos) << m.notes()[0];
  EXPECT_EQ(m.nv(), 7);  // still built: the dynamics are defined
}

TEST(Model, UnitNormBlocksListTheQuaternionAndEachContinuousPairInTheOrderOfQ) {
  const Model revolute = model_from_urdf(b1_z1_urdf(), FloatingBase::Spatial);
  const std::vector<std::string> arm = b1_arm_joints();
  const Model m = rebuilt_with(revolute, arm, JointType::Continuous);
  const auto& blocks = m.unit_norm_blocks();
  ASSERT_EQ(blocks.size(), 1 + arm.size());
  EXPECT_EQ(blocks[0].begin, 3);  // the base quaternion
  EXPECT_EQ(blocks[0].size, 4);
  EXPECT_EQ(blocks[0].kind, UnitNormKind::Quaternion);
  EXPECT_EQ(blocks[0].body, 0);
  std::vector<std::string> seen;
  for (std::size_t k = 1; k < blocks.size(); ++k) {
    const Body& b = m.bodies()[blocks[k].body];
    EXPECT_EQ(b.joint_type, JointType::Continuous);
    EXPECT_EQ(blocks[k].begin, b.idx_q);
    EXPECT_EQ(blocks[k].size, 2);
    EXPECT_EQ(blocks[k].kind, UnitNormKind::CosSin);
    EXPECT_GT(blocks[k].begin, blocks[k - 1].begin);
    seen.push_back(b.joint_name);
  }
  std::vector<std::string> expected = arm;
  std::sort(expected.begin(), expected.end());
  std::sort(seen.begin(), seen.end());
  EXPECT_EQ(seen, expected);
  // The revolute robot has only the quaternion; the paper model (planar base, revolute joints) has none.
  EXPECT_EQ(revolute.unit_norm_blocks().size(), 1u);
  EXPECT_TRUE(paper_quadruped().unit_norm_blocks().empty());
}
