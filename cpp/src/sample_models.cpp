#include "legstiff/sample_models.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "legstiff/error.hpp"

namespace legstiff {

namespace {

// Uniform slender bar along its local x axis, from the origin to (length, 0, 0).
Inertia bar(double mass, double length, bool centred) {
  const double I = mass * length * length / 12.0;
  return Inertia(mass, Vector3(centred ? 0.0 : 0.5 * length, 0.0, 0.0), Vector3(0.0, I, I).asDiagonal());
}

SE3 along_x(double d) { return SE3(Matrix3::Identity(), Vector3(d, 0.0, 0.0)); }

}  // namespace

Model paper_quadruped(const PaperQuadrupedParameters& p) {
  const double l = p.link_length;
  ModelBuilder b("paper_quadruped", FloatingBase::Planar, "body", bar(p.body_mass, 2.0 * l, true));
  JointLimits lim;
  lim.effort = p.torque_limit;
  const Vector3 z = Vector3::UnitZ();
  const Inertia link = bar(p.link_mass, l, false);
  b.add_joint("rear_hip", JointType::Revolute, "body", along_x(-l), z, "rear_thigh", link, lim);
  b.add_joint("rear_knee", JointType::Revolute, "rear_thigh", along_x(l), z, "rear_shank", link, lim);
  b.add_joint("front_hip", JointType::Revolute, "body", along_x(l), z, "front_thigh", link, lim);
  b.add_joint("front_knee", JointType::Revolute, "front_thigh", along_x(l), z, "front_shank", link, lim);
  b.add_joint("shoulder", JointType::Revolute, "body", SE3::Identity(), z, "upper_arm", link, lim);
  b.add_joint("elbow", JointType::Revolute, "upper_arm", along_x(l), z, "forearm", link, lim);
  b.add_frame("F", "rear_shank", along_x(l));
  b.add_frame("E", "front_shank", along_x(l));
  b.add_frame("D", "forearm", along_x(l));
  b.set_gravity(Vector3(0.0, -9.81, 0.0));
  return b.build();
}

VectorX paper_quadruped_q0(const PaperQuadrupedParameters& p) {
  const double pi = M_PI;
  VectorX q(9);
  q << 0.0, 2.0 * p.link_length * std::cos(pi / 4.0), 0.0, 7.0 * pi / 4.0, -pi / 2.0, 5.0 * pi / 4.0, pi / 2.0, 2.09,
      4.71;
  return q;
}

VectorX b1_z1_standing_configuration(const Model& m) {
  VectorX q = m.neutral();
  q[2] = 0.5;
  const auto names = m.joint_names();
  auto set = [&](const std::string& j, double x) {
    const auto it = std::find(names.begin(), names.end(), j);
    if (it == names.end() || m.floating_base() != FloatingBase::Spatial)
      throw Error("b1_z1_standing_configuration: model '" + m.name() + "' has no joint '" + j + "'");
    q[7 + (it - names.begin()) - 1] = x;
  };
  for (const char* leg : {"FR", "FL", "RR", "RL"}) {
    set(std::string(leg) + "_thigh_joint", 0.8);
    set(std::string(leg) + "_calf_joint", -1.5);
  }
  set("joint2", 1.2);
  set("joint3", -1.0);
  return q;
}

}  // namespace legstiff
