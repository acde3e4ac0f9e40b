#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/Eigenvalues>

#include "legstiff/error.hpp"
#include "legstiff/urdf.hpp"

using namespace legstiff;

namespace {
const char* kArm = R"(<robot name="arm">
  <link name="base"><inertial><mass value="2"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <link name="l1"><inertial><origin xyz="0 0 0.1"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="tool"><inertial><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.2" rpy="0 0 0.5"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="2" effort="30" velocity="3"/></joint>
  <joint name="fix" type="fixed"><parent link="l1"/><child link="tool"/><origin xyz="0 0 0.3"/></joint>
</robot>)";
}

TEST(Urdf, ReadsJointsLimitsInertiasAndFrames) {
  const Model m = model_from_urdf_string(kArm, FloatingBase::Fixed);
  EXPECT_EQ(m.nq(), 1);
  EXPECT_EQ(m.nbodies(), 2);  // the fixed tool merged into l1
  EXPECT_DOUBLE_EQ(m.total_mass(), 3.5);
  EXPECT_DOUBLE_EQ(m.lower_position_limit()[0], -1.0);
  EXPECT_DOUBLE_EQ(m.effort_limit()[0], 30.0);
  EXPECT_TRUE(m.has_frame("tool"));
  EXPECT_NEAR(m.bodies()[1].inertia.mass, 1.5, 1e-15);
  const Model f = model_from_urdf_string(kArm, FloatingBase::Spatial);
  EXPECT_EQ(f.nq(), 8);
  EXPECT_EQ(f.nv(), 7);
}

TEST(Urdf, NamesWhatIsWrong) {
  auto message = [](const std::string& xml) {
    try {
      model_from_urdf_string(xml, FloatingBase::Fixed);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message("<robot><link name='a'>").find("malformed URDF"), std::string::npos);
  std::string bad = kArm;
  bad.replace(bad.find("effort=\"30\""), 11, "effort=\"x\"");
  EXPECT_NE(message(bad).find("effort"), std::string::npos);
  bad = kArm;
  bad.replace(bad.find("type=\"revolute\""), 15, "type=\"planar\"");
  EXPECT_NE(message(bad).find("only revolute, continuous, prismatic and fixed"), std::string::npos);
  EXPECT_THROW(model_from_urdf("/does/not/exist.urdf", FloatingBase::Fixed), Error);
  // A link no joint reaches is named, not dropped; so are links on a cycle of joints.
  const std::string inertial = "<inertial><mass value='1'/><inertia ixx='1' iyy='1' izz='1' ixy='0' ixz='0' iyz='0'/>"
                               "</inertial>";
  const std::string stray = "<robot name='r'><link name='base'>" + inertial + "</link><link name='stray'>" + inertial +
                            "</link></robot>";
  EXPECT_NE(message(stray).find("'stray'"), std::string::npos) << message(stray);
  const std::string cycle = "<robot name='r'><link name='base'>" + inertial + "</link><link name='a'>" + inertial +
                            "</link><link name='b'>" + inertial + "</link>"
                            "<joint name='ab' type='fixed'><parent link='a'/><child link='b'/></joint>"
                            "<joint name='ba' type='fixed'><parent link='b'/><child link='a'/></joint></robot>";
  const std::string cyc = message(cycle);
  EXPECT_NE(cyc.find("'a', 'b'"), std::string::npos) << cyc;
  EXPECT_NE(cyc.find("cycle"), std::string::npos) << cyc;
}

TEST(Urdf, AnEffortOfZeroIsRejectedUnlessReadAsUnboundedOnRequestAndTheModelSaysSo) {
  const Model given = model_from_urdf_string(kArm, FloatingBase::Fixed);
  EXPECT_TRUE(given.notes().empty());
  std::string zero = kArm;
  zero.replace(zero.find("effort=\"30\""), 11, "effort=\"0\" ");
  try {
    model_from_urdf_string(zero, FloatingBase::Fixed);
    FAIL() << "effort=\"0\" accepted";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("joint 'j1' has effort=\"0\""), std::string::npos) << what;
    EXPECT_NE(what.find("line 6"), std::string::npos) << what;  // the <limit> element
    EXPECT_NE(what.find("unbounded_zero_effort"), std::string::npos) << what;
  }
  UrdfOptions o;
  o.unbounded_zero_effort = true;
  const Model m = model_from_urdf_string(zero, FloatingBase::Fixed, Vector3(0.0, 0.0, -9.81), "<string>", o);
  EXPECT_TRUE(std::isinf(m.effort_limit()[0]));
  ASSERT_EQ(m.notes().size(), 1u);
  EXPECT_NE(m.notes()[0].find("joint 'j1': effort=\"0\""), std::string::npos) << m.notes()[0];
  EXPECT_NE(m.notes()[0].find("unbounded on request"), std::string::npos) << m.notes()[0];
  // A continuous joint without <limit> gives no effort at all: unbounded, and noted.
  std::string none = kArm;
  none.replace(none.find("type=\"revolute\""), 15, "type=\"continuous\"");
  none.erase(none.find("<limit"), none.find("</joint>") - none.find("<limit"));
  const Model c = model_from_urdf_string(none, FloatingBase::Fixed);
  EXPECT_TRUE(std::isinf(c.effort_limit()[0]));
  ASSERT_EQ(c.notes().size(), 1u);
  EXPECT_NE(c.notes()[0].find("no effort limit"), std::string::npos) << c.notes()[0];
}

TEST(Urdf, TheOptInRepairLocksMasslessSubtreesAndClampsRoundOffAndSaysSo) {
  // kArm with a massless finger on a revolute joint (limits [0.2, 1]: locked at 0.2), and the base's inertia
  // given a product of inertia that makes it indefinite by 1e-9 kg m^2.
  std::string xml = kArm;
  xml.replace(xml.find("</robot>"), 8,
              "<link name='finger'/><joint name='flex' type='revolute'><parent link='tool'/><child link='finger'/>"
              "<axis xyz='0 0 1'/><limit lower='0.2' upper='1' effort='1' velocity='1'/></joint></robot>");
  const std::string indefinite = "ixx=\"0.95e-8\" ixy=\"1.05e-8\" ixz=\"0\" iyy=\"0.95e-8\" iyz=\"0\" izz=\"2e-8\"";
  const std::string base_inertia = "ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"0.1\"";
  xml.replace(xml.find(base_inertia), base_inertia.size(), indefinite);
  std::string off;
  try {
    model_from_urdf_string(xml, FloatingBase::Fixed);
  } catch (const Error& e) {
    off = e.what();
  }
  EXPECT_NE(off.find("link 'base'"), std::string::npos) << off;
  EXPECT_NE(off.find("repair"), std::string::npos) << off;  // the message points at the opt-in
  UrdfOptions repair;
  repair.repair = true;
  const Model m = model_from_urdf_string(xml, FloatingBase::Fixed, Vector3(0, 0, -9.81), "<arm>", repair);
  EXPECT_EQ(m.nv(), 1);  // j1 only: flex is locked
  ASSERT_EQ(m.notes().size(), 2u);
  EXPECT_NE(m.notes()[0].find("link 'base'"), std::string::npos) << m.notes()[0];
  EXPECT_NE(m.notes()[1].find("joint 'flex' locked at 0.2"), std::string::npos) << m.notes()[1];
  // The clamp projects onto the PSD cone: eigenvalues (-1e-9, 2e-8, 2e-8) become (0, 2e-8, 2e-8).
  const Matrix3 I = m.bodies()[0].inertia.rotational;
  const Vector3 moments = Eigen::SelfAdjointEigenSolver<Matrix3>(I).eigenvalues();
  EXPECT_NEAR(moments[0], 0.0, 1e-18);
  EXPECT_NEAR(moments[1], 2e-8, 1e-18);
  EXPECT_NEAR(moments[2], 2e-8, 1e-18);
  // Beyond the round-off bound the repair refuses: the file needs fixing.
  repair.inertia_round_off = 5e-10;
  off.clear();
  try {
    model_from_urdf_string(xml, FloatingBase::Fixed, Vector3(0, 0, -9.81), "<arm>", repair);
  } catch (const Error& e) {
    off = e.what();
  }
  EXPECT_NE(off.find("needs fixing"), std::string::npos) << off;
}

TEST(Urdf, AContinuousJointIsACosSinPairWithoutPositionLimits) {
  std::string text = kArm;
  text.replace(text.find("type=\"revolute\""), 15, "type=\"continuous\"");
  const Model m = model_from_urdf_string(text, FloatingBase::Fixed);
  ASSERT_EQ(m.bodies()[1].joint_type, JointType::Continuous);
  EXPECT_EQ(m.nq(), 2);
  EXPECT_EQ(m.nv(), 1);
  EXPECT_EQ(m.neutral(), (VectorX(2) << 1.0, 0.0).finished());
  // The URDF's lower and upper mean nothing on a continuous joint; its effort and velocity still bound it.
  EXPECT_TRUE(std::isinf(m.lower_position_limit()[0]) && std::isinf(m.upper_position_limit()[1]));
  EXPECT_DOUBLE_EQ(m.effort_limit()[0], 30.0);
  EXPECT_DOUBLE_EQ(m.velocity_limit()[0], 3.0);
}
