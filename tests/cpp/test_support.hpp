// Shared helpers for the C++ tests: seeded random states, finite differences, the B1+Z1 model.
#pragma once

#include <functional>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "legstiff/compliant_plane.hpp"
#include "legstiff/configuration.hpp"
#include "legstiff/controller.hpp"
#include "legstiff/sample_models.hpp"
#include "legstiff/stance.hpp"
#include "legstiff/model.hpp"

namespace legstiff_test {

using legstiff::MatrixX;
using legstiff::Model;
using legstiff::VectorX;

// A random configuration near q_ref (unit quaternion for a spatial base) and a random velocity.
void random_state(const Model& model, std::mt19937& rng, const VectorX& q_ref, VectorX& q, VectorX& v,
                  double spread = 1.0);

// Central differences of f along the tangent directions of the configuration space at q: (rows, nv).
MatrixX finite_difference(const Model& model, const std::function<VectorX(const VectorX&)>& f, const VectorX& q,
                          double eps = 1e-6);

// The paper's plane (normal (-cos pi/6, -sin pi/6)) through D at q0, shifted `depth` into the environment.
legstiff::CompliantPlane paper_plane(const Model& model, const VectorX& q0, double depth = 0.0);

// The paper's robot standing on E and F at q0, with its plane through D.
struct PaperScene {
  Model model = legstiff::paper_quadruped();
  VectorX q0 = legstiff::paper_quadruped_q0();
  legstiff::Stance stance = legstiff::Stance::at_configuration(model, q0, {"E", "F"});
  legstiff::CompliantPlane plane = paper_plane(model, q0);
};

// Path of b1-z1.urdf from the example-robot-data wheel, found at configure time; empty if absent.
std::string b1_z1_urdf();

}  // namespace legstiff_test

namespace legstiff_test {

// A spatial quadruped (3 joints a leg) carrying two arms of `arm_joints` revolute joints each: large enough, with
// arm_joints = 25, that its QRs have more than 48 reflectors (Eigen's blocked Householder path).
struct LargeRobot {
  Model model;
  VectorX q0;
  legstiff::Stance stance;
};
LargeRobot large_legged_manipulator(int arm_joints);

}  // namespace legstiff_test

namespace legstiff_test {
// B1+Z1 standing on bent legs, base at 0.5 m, the arm raised (the pose of the B1+Z1 tests and benchmarks).
VectorX b1_stand_q(const Model& b1);

// A robot on its stance in front of its plane, for the controller's tests.
struct ControllerCase {
  Model model;
  VectorX q0;
  legstiff::Stance stance;
  legstiff::CompliantPlane plane;
};

// The paper's robot with D 1 cm into its plane, and B1+Z1 standing (b1_stand_q) with its gripper 2 cm into a
// tilted wall.
std::vector<ControllerCase> controller_cases();
}  // namespace legstiff_test

namespace legstiff_test {
// `model` rebuilt body by body with the named joints of the given type (revolute or continuous; position limits
// dropped) and every other joint as it was: twins whose dynamics must agree once q is mapped.
Model rebuilt_with(const Model& model, const std::vector<std::string>& joints, legstiff::JointType type);
// B1+Z1's six arm joints (the gripper's excluded).
std::vector<std::string> b1_arm_joints();
// The q of `continuous`, a twin of `revolute`, at the revolute angles q: each continuous angle as (cos, sin).
VectorX continuous_q(const Model& revolute, const Model& continuous, const VectorX& q);
// Whether (26) as posed on the controller's last update (its tracking equality, contact and torque rows) has a
// point, asked of a cold eiquadprog with an effort-free objective.
bool exact_qp_feasible(const legstiff::Controller& ctrl);
// The first of 1, 2, 4, ... rad/s^2 on every actuated joint at rest at q0 that a default controller answers RELAXED
// with the torque box not certifying it (only the contact rows refuse it); 0 if none below 1e4.
double contact_limited_acceleration(const Model& model, const VectorX& q0, const legstiff::Stance& stance,
                                    const std::optional<legstiff::CompliantPlane>& plane);

}  // namespace legstiff_test
