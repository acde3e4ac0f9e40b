// Operations on the configuration space, aware of the spatial base's quaternion and of continuous joints' (cos, sin).
#pragma once

#include "legstiff/kinematics.hpp"

namespace legstiff {

using VectorRef = Eigen::Ref<VectorX>;

// q_out = q (+) v: moves along v for unit time (SE(3) exponential on a free-flyer). q_out may alias q.
void integrate(const Model& model, ConstVectorRef q, ConstVectorRef v, VectorRef q_out);
// v_out = q1 (-) q0: the velocity that integrate() turns q0 into q1 with.
void difference(const Model& model, ConstVectorRef q0, ConstVectorRef q1, VectorRef v_out);
// q_out = q with only the joints below the root moved by dq_joints (size na, one entry per actuated dof), each on
// its manifold (a continuous joint turns its (cos, sin)); the floating base is copied. q_out may alias q.
void integrate_joints(const Model& model, ConstVectorRef q, ConstVectorRef dq_joints, VectorRef q_out);
// Rescales the base quaternion and each continuous joint's (cos, sin) to unit norm.
void normalize(const Model& model, VectorRef q);

namespace detail {
// The joints below the root only: dq and the difference have one entry per actuated dof (size na).
void integrate_joints(const Model& model, const double* q, const double* dq, double* q_out);
void difference_joints(const Model& model, const double* q0, const double* q1, double* dq);
void integrate_unchecked(const Model& model, const double* q, const double* v, double* q_out);
}  // namespace detail

}  // namespace legstiff
