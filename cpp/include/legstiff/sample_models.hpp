// Robots built in code: the paper's planar quadruped with a 2-link arm.
#pragma once

#include "legstiff/model.hpp"

namespace legstiff {

// Geometry of the paper's example (docs/paper_example.md): link length and masses.
struct PaperQuadrupedParameters {
  double link_length = 0.2;    // l: every leg and arm link (m); the body is 2 l long
  double body_mass = 2.0;      // uniform slender bar (kg)
  double link_mass = 1.0;      // each of the six links, uniform slender bars (kg)
  double torque_limit = 10.0;  // |tau| bound on all six joints (N m)
};

// q = [x_b, y_b, theta_b, rear hip, rear knee, front hip, front knee, shoulder, elbow].
// Frames "E" (front foot), "F" (rear foot) and "D" (arm tip); gravity -9.81 m/s^2 along y.
Model paper_quadruped(const PaperQuadrupedParameters& params = PaperQuadrupedParameters());

// The corrected initial configuration of docs/paper_example.md.
VectorX paper_quadruped_q0(const PaperQuadrupedParameters& params = PaperQuadrupedParameters());

// Unitree B1+Z1 (example-robot-data's b1-z1.urdf) standing on bent legs, base at 0.5 m, the arm raised: the pose
// of its tests, benchmarks and example. Throws Error when the model lacks one of those joints.
VectorX b1_z1_standing_configuration(const Model& b1_z1);

}  // namespace legstiff
