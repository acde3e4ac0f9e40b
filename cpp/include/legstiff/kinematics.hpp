// Forward kinematics, frame placements, Jacobians and bias accelerations.
#pragma once

#include "legstiff/data.hpp"
#include "legstiff/model.hpp"

namespace legstiff {

using ConstVectorRef = const Eigen::Ref<const VectorX>&;

// Axes in which a frame quantity is expressed. Linear parts are always taken at the frame's origin.
enum class ReferenceFrame {
  Local,              // the frame's own axes
  LocalWorldAligned,  // world axes
};

// Tolerance on |quaternion| - 1 before a configuration is rejected.
constexpr double kQuaternionTolerance = 1e-6;

// Throw Error naming the argument when q (size nq, finite, unit quaternion) or v (size nv, finite) is bad.
void check_configuration(const Model& model, ConstVectorRef q, const char* name = "q");
void check_velocity(const Model& model, ConstVectorRef v, const char* name = "v");
// The same checks as a predicate, for the real-time path.
bool is_valid_state(const Model& model, ConstVectorRef q, ConstVectorRef v) noexcept;

// Body placements (data.liMi, data.oMi).
void forward_kinematics(const Model& model, Data& data, ConstVectorRef q);
// Also body velocities data.v and bias accelerations data.a (zero joint acceleration, no gravity).
void forward_kinematics(const Model& model, Data& data, ConstVectorRef q, ConstVectorRef v);
// Also body accelerations data.a for joint accelerations a (no gravity).
void forward_kinematics(const Model& model, Data& data, ConstVectorRef q, ConstVectorRef v, ConstVectorRef a);

// World placement of a frame, from the last forward kinematics.
const SE3& get_frame_placement(const Model& model, Data& data, int frame);
const SE3& frame_placement(const Model& model, Data& data, ConstVectorRef q, int frame);

// World joint Jacobian data.J (6 x nv), and the placements.
const Matrix6X& compute_joint_jacobians(const Model& model, Data& data, ConstVectorRef q);
// Frame Jacobian (6 x nv, rows [linear; angular]) from the last compute_joint_jacobians or compute_all_terms.
// The reference stays valid until the next frame Jacobian call on this Data.
const Matrix6X& get_frame_jacobian(const Model& model, Data& data, int frame,
                                   ReferenceFrame ref = ReferenceFrame::LocalWorldAligned);
const Matrix6X& frame_jacobian(const Model& model, Data& data, ConstVectorRef q, int frame,
                               ReferenceFrame ref = ReferenceFrame::LocalWorldAligned);
// Translational rows only (3 x nv).
const Matrix3X& get_frame_jacobian_translation(const Model& model, Data& data, int frame,
                                               ReferenceFrame ref = ReferenceFrame::LocalWorldAligned);

// Classical acceleration of the frame origin at zero joint acceleration, dJ/dt v, as [linear; angular],
// from the last forward_kinematics(q, v) or compute_all_terms.
const Vector6& get_frame_bias_acceleration(const Model& model, Data& data, int frame,
                                           ReferenceFrame ref = ReferenceFrame::LocalWorldAligned);
const Vector6& frame_bias_acceleration(const Model& model, Data& data, ConstVectorRef q, ConstVectorRef v,
                                       int frame, ReferenceFrame ref = ReferenceFrame::LocalWorldAligned);

namespace detail {
// Unchecked passes shared by the algorithms; the caller has validated sizes and values.
void kinematics_pass(const Model& model, Data& data, const double* q, const double* v, const double* a);
void joint_jacobians_pass(const Model& model, Data& data);
// The first out.rows() (at most 3) rows of the frame's translational Jacobian, world-aligned, written straight into
// out (rows x nv; columns off the frame's branch zeroed); updates data.oMf[frame]. get_frame_jacobian(...).topRows
// without the 6 x nv detour, for the loop's contact rows.
void frame_translation_rows(const Model& model, Data& data, int frame, Eigen::Ref<MatrixX> out) noexcept;
}  // namespace detail

}  // namespace legstiff
