// 2-D passes for a model whose bodies all move in the world xy plane, such as the paper's quadruped. There a motion
// is (v_x, v_y, w_z) and a force (f_x, f_y, n_z), so the 3-D passes' other entries are zeros multiplied out.
#pragma once

#include "legstiff/data.hpp"

namespace legstiff {

// Whether every body of `model` stays in the world xy plane: a planar or welded root, revolute joints about +-z
// only, and joint placements that turn about z alone and keep z = 0. ModelBuilder::build records it
// (Model::xy_planar()); compute_all_terms then runs the 2-D passes below.
bool detect_xy_planar(const Model& model);

namespace detail {

// compute_all_terms_unchecked for a Model::xy_planar() model. It fills data.liMi, oMi, v, a (body frame, velocity
// terms only), J, M and nle, and with with_com the com and Jcom, as the 3-D passes do, with out-of-plane entries
// exactly zero. Of the workspaces, data.f keeps (f_x, f_y, n_z) and data.oYcrb its mass, first moment and z-z
// moment only: the moments about x and y that an off-plane inertia gives do no work in the plane.
void planar_all_terms(const Model& model, Data& data, const double* q, const double* v, bool with_com);

}  // namespace detail

}  // namespace legstiff
