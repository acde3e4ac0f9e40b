#include "legstiff/kinematics.hpp"

#include <cmath>

#include "legstiff/error.hpp"
#include "legstiff/finite.hpp"

namespace legstiff {

namespace {

// P times the rotation about the body's unit axis by the angle of cosine c and sine s. About +-x, +-y or +-z (the
// model marks which), the axes URDF joints mostly have, it mixes two columns of P (12 products, where the general
// form takes 27 and Rodrigues).
void rotate_about_axis(const Matrix3& P, const Body& b, double c, double s, Matrix3& out) {
  const Vector3& axis = b.axis;
  if (const int k = b.axis_coordinate; k >= 0) {
    const int i = (k + 1) % 3, j = (k + 2) % 3;
    const double sk = axis[k] * s;  // about -e_k: the opposite angle
    out.col(k) = P.col(k);
    out.col(i) = c * P.col(i) + sk * P.col(j);
    out.col(j) = c * P.col(j) - sk * P.col(i);
    return;
  }
  // Rodrigues, with K^2 = a a^T - I for a unit a.
  Matrix3 R = ((1.0 - c) * axis) * axis.transpose();
  R.diagonal().array() += c;
  R += s * skew(axis);
  out.noalias() = P * R;
}

Matrix3 rot_z(double angle) {
  const double s = std::sin(angle), c = std::cos(angle);
  Matrix3 R;
  R << c, -s, 0, s, c, 0, 0, 0, 1;
  return R;
}

void check_frame(const Model& model, int frame) {
  if (frame < 0 || frame >= static_cast<int>(model.frames().size()))
    throw Error("frame index " + std::to_string(frame) + " out of range [0, " +
                std::to_string(model.frames().size()) + ")");
}

}  // namespace

namespace {

// The first unit-norm block (a quaternion, a continuous joint's cos and sin) off unit norm beyond the tolerance,
// or nullptr; `norm` is then its norm.
const UnitNormBlock* first_off_unit_norm(const Model& model, const double* q, double& norm) {
  for (const UnitNormBlock& u : model.unit_norm_blocks()) {
    norm = Eigen::Map<const VectorX>(q + u.begin, u.size).norm();
    if (!(std::abs(norm - 1.0) <= kQuaternionTolerance)) return &u;
  }
  return nullptr;
}

}  // namespace

void check_configuration(const Model& model, ConstVectorRef q, const char* name) {
  check_vector(q, model.nq(), name);
  double n = 0.0;
  const UnitNormBlock* u = first_off_unit_norm(model, q.data(), n);
  if (u == nullptr) return;
  const Body& b = model.bodies()[u->body];
  if (u->kind == UnitNormKind::Quaternion)
    throw Error(std::string(name) + "[3:7] is a quaternion of norm " + std::to_string(n) +
                "; legstiff rejects quaternions that are not unit to within 1e-6 (normalise it first)");
  throw Error(std::string(name) + "[" + std::to_string(b.idx_q) + ":" + std::to_string(b.idx_q + 2) +
              "], the (cos, sin) of continuous joint '" + b.joint_name + "', has norm " + std::to_string(n) +
              "; legstiff rejects pairs that are not unit to within 1e-6 (normalise it first)");
}

void check_velocity(const Model& model, ConstVectorRef v, const char* name) { check_vector(v, model.nv(), name); }

bool is_valid_state(const Model& model, ConstVectorRef q, ConstVectorRef v) noexcept {
  if (q.size() != model.nq() || v.size() != model.nv()) return false;
  if (!all_finite(q) || !all_finite(v)) return false;
  double n = 0.0;
  return first_off_unit_norm(model, q.data(), n) == nullptr;
}

namespace detail {

void kinematics_pass(const Model& model, Data& data, const double* q, const double* v, const double* a) {
  const auto& bodies = model.bodies();
  const int nb = model.nbodies();
  for (int i = 0; i < nb; ++i) {
    const Body& b = bodies[i];
    SE3& M = data.liMi[i];
    Vector6 vJ = Vector6::Zero(), cJ = Vector6::Zero();
    const double* qi = q + b.idx_q;
    switch (b.joint_type) {
      case JointType::Fixed:
        M = b.placement;
        break;
      case JointType::Revolute:
        rotate_about_axis(b.placement.R, b, std::cos(qi[0]), std::sin(qi[0]), M.R);
        M.p = b.placement.p;
        if (v) vJ.tail<3>() = b.axis * v[b.idx_v];
        break;
      case JointType::Continuous: {
        // Normalised as the base quaternion is, so a raw (cos, sin) off the circle still gives a rotation.
        const double n = std::hypot(qi[0], qi[1]);
        rotate_about_axis(b.placement.R, b, qi[0] / n, qi[1] / n, M.R);
        M.p = b.placement.p;
        if (v) vJ.tail<3>() = b.axis * v[b.idx_v];
        break;
      }
      case JointType::Prismatic:
        M.R = b.placement.R;
        M.p = b.placement.p + b.placement.R * (b.axis * qi[0]);
        if (v) vJ.head<3>() = b.axis * v[b.idx_v];
        break;
      case JointType::Planar: {
        const Matrix3 Rj = rot_z(qi[2]);
        M.R.noalias() = b.placement.R * Rj;
        M.p = b.placement.p + b.placement.R * Vector3(qi[0], qi[1], 0.0);
        auto S = data.S.middleCols<3>(b.idx_v);
        S.topLeftCorner<3, 2>() = Rj.transpose().leftCols<2>();
        if (v) {
          const double* vi = v + b.idx_v;
          vJ.head<3>() = S.topLeftCorner<3, 2>() * Eigen::Vector2d(vi[0], vi[1]);
          vJ[5] = vi[2];
          cJ.head<3>() = -vJ.tail<3>().cross(vJ.head<3>());
        }
        break;
      }
      case JointType::FreeFlyer: {
        Eigen::Quaterniond quat(qi[6], qi[3], qi[4], qi[5]);
        quat.normalize();
        M.R.noalias() = b.placement.R * quat.toRotationMatrix();
        M.p = b.placement.p + b.placement.R * Vector3(qi[0], qi[1], qi[2]);
        if (v) vJ = Eigen::Map<const Vector6>(v + b.idx_v);
        break;
      }
    }
    const int p = b.parent;
    if (p < 0) {
      data.oMi[i] = M;
    } else {
      data.oMi[i].R.noalias() = data.oMi[p].R * M.R;
      data.oMi[i].p.noalias() = data.oMi[p].R * M.p;
      data.oMi[i].p += data.oMi[p].p;
    }
    if (!v) continue;
    Vector6& vi = data.v[i];
    Vector6& ai = data.a[i];
    if (p < 0) {
      vi = vJ;
      ai = cJ;
    } else {
      vi = M.act_inv_motion(data.v[p]) + vJ;
      ai = M.act_inv_motion(data.a[p]) + cJ + cross_motion(vi, vJ);
    }
    if (a && b.nv > 0) ai.noalias() += data.S.middleCols(b.idx_v, b.nv) * Eigen::Map<const VectorX>(a + b.idx_v, b.nv);
  }
}

namespace {

// The frame's placement into data.oMf, unchecked.
const SE3& place_frame(const Model& model, Data& data, int frame) {
  const Frame& f = model.frames()[frame];
  data.oMf[frame] = data.oMi[f.body] * f.placement;
  return data.oMf[frame];
}

// Calls visit(k, linear, angular) for each dof k on the frame's branch: its world-aligned Jacobian column at the
// frame's origin (the one walk that get_frame_jacobian and frame_translation_rows share). Updates data.oMf[frame].
template <class Visit>
const SE3& for_each_branch_column(const Model& model, Data& data, int frame, Visit&& visit) {
  const SE3& oMf = place_frame(model, data, frame);
  for (int j = model.frames()[frame].body; j >= 0; j = model.bodies()[j].parent) {
    const Body& b = model.bodies()[j];
    for (int k = b.idx_v; k < b.idx_v + b.nv; ++k) {
      const auto Jk = data.J.col(k);
      visit(k, Vector3(Jk.head<3>() + Jk.tail<3>().cross(oMf.p)), Jk.tail<3>());
    }
  }
  return oMf;
}

}  // namespace

void joint_jacobians_pass(const Model& model, Data& data) {
  const auto& bodies = model.bodies();
  for (int i = 0; i < model.nbodies(); ++i) {
    const Body& b = bodies[i];
    for (int k = b.idx_v; k < b.idx_v + b.nv; ++k) data.J.col(k) = data.oMi[i].act_motion(data.S.col(k));
  }
}

namespace {
// A few rows of a column-major matrix, cleared row by row: column by column, Eigen and the compiler both make each
// column's two or three entries a call to memset.
void zero_rows(Eigen::Ref<MatrixX> out) noexcept {
  for (Eigen::Index r = 0; r < out.rows(); ++r)
    for (Eigen::Index k = 0; k < out.cols(); ++k) out(r, k) = 0.0;
}
}  // namespace

void frame_translation_rows(const Model& model, Data& data, int frame, Eigen::Ref<MatrixX> out) noexcept {
  const Eigen::Index rows = out.rows();
  if (model.xy_planar() && rows <= 3) {
    // In the plane a column is (x, y, w) at the world origin; at the frame's origin p it gains w e_z x p.
    const SE3& oMf = place_frame(model, data, frame);
    const double px = oMf.p.x(), py = oMf.p.y();
    zero_rows(out);
    const Matrix6X& J = data.J;
    for (int j = model.frames()[frame].body; j >= 0; j = model.bodies()[j].parent) {
      const Body& b = model.bodies()[j];
      for (int k = b.idx_v; k < b.idx_v + b.nv; ++k) {
        out(0, k) = J(0, k) - J(5, k) * py;
        if (rows > 1) out(1, k) = J(1, k) + J(5, k) * px;
      }
    }
    return;
  }
  zero_rows(out);
  for_each_branch_column(model, data, frame, [&](int k, const Vector3& lin, const auto&) {
    for (Eigen::Index r = 0; r < rows; ++r) out(r, k) = lin[r];
  });
}

}  // namespace detail

void forward_kinematics(const Model& model, Data& data, ConstVectorRef q) {
  check_data(model, data);
  check_configuration(model, q);
  detail::kinematics_pass(model, data, q.data(), nullptr, nullptr);
}

void forward_kinematics(const Model& model, Data& data, ConstVectorRef q, ConstVectorRef v) {
  check_data(model, data);
  check_configuration(model, q);
  check_velocity(model, v);
  detail::kinematics_pass(model, data, q.data(), v.data(), nullptr);
}

void forward_kinematics(const Model& model, Data& data, ConstVectorRef q, ConstVectorRef v, ConstVectorRef a) {
  check_data(model, data);
  check_configuration(model, q);
  check_velocity(model, v);
  check_velocity(model, a, "a");
  detail::kinematics_pass(model, data, q.data(), v.data(), a.data());
}

const SE3& get_frame_placement(const Model& model, Data& data, int frame) {
  check_data(model, data);
  check_frame(model, frame);
  return detail::place_frame(model, data, frame);
}

const SE3& frame_placement(const Model& model, Data& data, ConstVectorRef q, int frame) {
  check_frame(model, frame);
  forward_kinematics(model, data, q);
  return get_frame_placement(model, data, frame);
}

const Matrix6X& compute_joint_jacobians(const Model& model, Data& data, ConstVectorRef q) {
  forward_kinematics(model, data, q);
  detail::joint_jacobians_pass(model, data);
  return data.J;
}

const Matrix6X& get_frame_jacobian(const Model& model, Data& data, int frame, ReferenceFrame ref) {
  check_data(model, data);
  check_frame(model, frame);
  Matrix6X& out = data.frame_J;
  out.setZero();
  const SE3& oMf = detail::for_each_branch_column(model, data, frame, [&](int k, const Vector3& lin, const auto& ang) {
    out.col(k).head<3>() = lin;  // fixed-size halves: a comma initializer's dynamic block draws GCC 12's
    out.col(k).tail<3>() = ang;  // -Warray-bounds under -mavx
  });
  if (ref == ReferenceFrame::Local) {
    for (Eigen::Index k = 0; k < out.cols(); ++k) {
      const Vector3 lin = oMf.R.transpose() * out.col(k).head<3>();
      const Vector3 ang = oMf.R.transpose() * out.col(k).tail<3>();
      out.col(k).head<3>() = lin;
      out.col(k).tail<3>() = ang;
    }
  }
  return out;
}

const Matrix6X& frame_jacobian(const Model& model, Data& data, ConstVectorRef q, int frame, ReferenceFrame ref) {
  check_frame(model, frame);
  compute_joint_jacobians(model, data, q);
  return get_frame_jacobian(model, data, frame, ref);
}

const Matrix3X& get_frame_jacobian_translation(const Model& model, Data& data, int frame, ReferenceFrame ref) {
  data.frame_J3 = get_frame_jacobian(model, data, frame, ref).topRows<3>();
  return data.frame_J3;
}

const Vector6& get_frame_bias_acceleration(const Model& model, Data& data, int frame, ReferenceFrame ref) {
  check_data(model, data);
  check_frame(model, frame);
  const Frame& f = model.frames()[frame];
  const Vector6& v = data.v[f.body];
  const Vector6& a = data.a[f.body];
  const Vector3 w = v.tail<3>();
  const Vector3 vp = v.head<3>() + w.cross(f.placement.p);
  const Vector3 ap = a.head<3>() + a.tail<3>().cross(f.placement.p) + w.cross(vp);
  const Matrix3& R = data.oMi[f.body].R;
  if (ref == ReferenceFrame::LocalWorldAligned) {
    data.frame_bias.head<3>().noalias() = R * ap;
    data.frame_bias.tail<3>().noalias() = R * a.tail<3>();
  } else {
    data.frame_bias.head<3>().noalias() = f.placement.R.transpose() * ap;
    data.frame_bias.tail<3>().noalias() = f.placement.R.transpose() * a.tail<3>();
  }
  return data.frame_bias;
}

const Vector6& frame_bias_acceleration(const Model& model, Data& data, ConstVectorRef q, ConstVectorRef v,
                                       int frame, ReferenceFrame ref) {
  check_frame(model, frame);
  forward_kinematics(model, data, q, v);
  return get_frame_bias_acceleration(model, data, frame, ref);
}

}  // namespace legstiff
