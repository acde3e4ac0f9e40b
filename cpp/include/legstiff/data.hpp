// Every workspace the algorithms need, allocated once from a Model.
#pragma once

#include <vector>

#include "legstiff/model.hpp"

namespace legstiff {

struct Data {
  explicit Data(const Model& model);
  ModelTag model_tag;  // the model these workspaces are sized for

  // Per body, filled by forward kinematics.
  std::vector<SE3> liMi;     // body in its parent's frame
  std::vector<SE3> oMi;      // body in the world frame
  std::vector<Vector6> v;    // body spatial velocity, body frame
  std::vector<Vector6> a;    // body spatial acceleration (no gravity), body frame
  std::vector<Vector6> f;    // RNEA body force, body frame
  std::vector<CompositeInertia> oYcrb;  // composite rigid-body inertia of the subtree, world frame

  Matrix6X S;  // joint motion subspaces in their body frames, column per dof (6 x nv)
  Matrix6X J;  // joint motion subspaces in the world frame at the world origin (6 x nv)

  MatrixX M;       // joint-space inertia matrix (nv x nv), both triangles filled
  VectorX tau;     // RNEA output (nv)
  VectorX nle;     // nonlinear effects h(q, v) (nv)
  VectorX g;       // gravity torques (nv)

  std::vector<SE3> oMf;  // frame placements in the world
  Matrix6X frame_J;      // last frame Jacobian, 6 x nv
  Matrix3X frame_J3;     // its translational rows, 3 x nv
  Vector6 frame_bias;    // last frame bias acceleration [linear; angular], world-aligned

  Vector3 com = Vector3::Zero();  // centre of mass, world frame
  Matrix3X Jcom;                  // centre-of-mass Jacobian, 3 x nv

  VectorX q_work;  // integrate/difference scratch (nq)
};

// Throws Error, naming both models, when `data` was not built for `model`: its workspaces would be the wrong size.
void check_data(const Model& model, const Data& data);

}  // namespace legstiff
