// Data: workspaces sized from its model, motion subspaces set once, and tied to that model.
#include <gtest/gtest.h>

#include "legstiff/constrained_dynamics.hpp"
#include "legstiff/data.hpp"
#include "legstiff/dynamics.hpp"
#include "legstiff/error.hpp"
#include "legstiff/kinematics.hpp"
#include "legstiff/sample_models.hpp"
#include "test_support.hpp"

using namespace legstiff;

TEST(Data, WorkspacesAreSizedFromTheModelAndSubspacesMatchTheAxes) {
  // A fixed-base chain: a revolute joint about (0, 0.6, 0.8) and a prismatic one along x.
  ModelBuilder b("chain", FloatingBase::Fixed, "base", Inertia(1.0, Vector3::Zero(), Matrix3::Identity()));
  const Inertia link(1.0, Vector3(0.1, 0, 0), Matrix3::Identity() * 0.01);
  b.add_joint("hinge", JointType::Revolute, "base", SE3(), Vector3(0.0, 0.6, 0.8), "l1", link);
  b.add_joint("slide", JointType::Prismatic, "l1", SE3(), Vector3::UnitX(), "l2", link);
  const Model m = b.build();
  const Data d(m);
  EXPECT_EQ(d.M.rows(), 2);
  EXPECT_EQ(d.J.cols(), 2);
  EXPECT_EQ(static_cast<int>(d.oMi.size()), m.nbodies());
  EXPECT_EQ(d.oMf.size(), m.frames().size());
  Vector6 hinge, slide;
  hinge << 0, 0, 0, 0, 0.6, 0.8;  // angular part: the axis
  slide << 1, 0, 0, 0, 0, 0;      // linear part: the axis
  EXPECT_LT((d.S.col(0) - hinge).norm(), 1e-15);
  EXPECT_LT((d.S.col(1) - slide).norm(), 1e-15);
}

TEST(Data, ADataOfAnotherModelIsRejectedNamingBoth) {
  const Model paper = paper_quadruped();
  ModelBuilder b("chain", FloatingBase::Fixed, "base", Inertia(1.0, Vector3::Zero(), Matrix3::Identity()));
  b.add_joint("hinge", JointType::Revolute, "base", SE3(), Vector3::UnitZ(), "l1",
              Inertia(1.0, Vector3(0.1, 0, 0), Matrix3::Identity() * 0.01));
  const Model chain = b.build();
  Data wrong(chain);
  const VectorX q = paper_quadruped_q0(), v = VectorX::Zero(paper.nv());
  const auto message = [](auto f) {
    try {
      f();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("nothing thrown");
  };
  for (const std::string& m : {message([&] { crba(paper, wrong, q); }),
                               message([&] { compute_all_terms(paper, wrong, q, v); }),
                               message([&] { forward_kinematics(paper, wrong, q, v); }),
                               message([&] { get_frame_placement(paper, wrong, 0); })}) {
    EXPECT_NE(m.find("the Data was built for model 'chain'"), std::string::npos) << m;
    EXPECT_NE(m.find("'paper_quadruped'"), std::string::npos) << m;
  }
  Data right(paper);
  EXPECT_NO_THROW(crba(paper, right, q));
}
