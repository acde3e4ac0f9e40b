// Inverse dynamics (RNEA), the mass matrix (CRBA) and the per-loop bundle of both.
#pragma once

#include "legstiff/data.hpp"
#include "legstiff/kinematics.hpp"

namespace legstiff {

// tau = M(q) a + h(q, v): the generalised forces that produce acceleration a (data.tau).
const VectorX& rnea(const Model& model, Data& data, ConstVectorRef q, ConstVectorRef v, ConstVectorRef a);
// h(q, v): Coriolis, centrifugal and gravity terms (data.nle).
const VectorX& nonlinear_effects(const Model& model, Data& data, ConstVectorRef q, ConstVectorRef v);
// g(q): gravity terms (data.g).
const VectorX& gravity_torques(const Model& model, Data& data, ConstVectorRef q);
// M(q), symmetric, both triangles filled (data.M).
const MatrixX& crba(const Model& model, Data& data, ConstVectorRef q);
inline const MatrixX& mass_matrix(const Model& model, Data& data, ConstVectorRef q) { return crba(model, data, q); }

// Everything a control loop reads, in one pass: placements, velocities, bias accelerations, the world joint
// Jacobian, M, h, the centre of mass and its Jacobian. Then read frame terms with the get_* functions.
void compute_all_terms(const Model& model, Data& data, ConstVectorRef q, ConstVectorRef v);

namespace detail {
void rnea_pass(const Model& model, Data& data, bool with_motion, VectorX& out);
void composite_inertia_pass(const Model& model, Data& data);
void crba_pass(const Model& model, Data& data);
void com_pass(const Model& model, Data& data);
// with_com = false skips the centre of mass, which the control loop does not read.
void compute_all_terms_unchecked(const Model& model, Data& data, const double* q, const double* v, bool with_com = true);
}  // namespace detail

}  // namespace legstiff
