// Spatial algebra: rigid transforms, motion and force vectors, rigid-body inertia.
// Vectors are ordered [linear; angular], as in Pinocchio.
#pragma once

#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace legstiff {

using Vector3 = Eigen::Vector3d;
using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix3 = Eigen::Matrix3d;
using Matrix6 = Eigen::Matrix<double, 6, 6>;
using VectorX = Eigen::VectorXd;
using MatrixX = Eigen::MatrixXd;
using RowMatrixX = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;  // rows contiguous
using Matrix3X = Eigen::Matrix<double, 3, Eigen::Dynamic>;
using Matrix6X = Eigen::Matrix<double, 6, Eigen::Dynamic>;

inline Matrix3 skew(const Vector3& w) {
  Matrix3 S;
  S << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return S;
}

// log of a rotation: phi with R = exp(skew(phi)), |phi| <= pi.
inline Vector3 log3(const Matrix3& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

// Inverse right Jacobian of SO(3): d log3(R) = Jr^-1(phi) w_local, t = |phi|. Written with cot(t/2), which
// avoids the cancellation of the textbook (1 + cos t) / sin t near a half turn.
inline Matrix3 right_jacobian_inverse(const Vector3& phi) {
  const double t = phi.norm();
  const Matrix3 P = skew(phi);
  const double c = t < 1e-6 ? 1.0 / 12.0 : 1.0 / (t * t) - std::cos(0.5 * t) / (2.0 * t * std::sin(0.5 * t));
  return Matrix3::Identity() + 0.5 * P + c * P * P;
}

// Placement of a child frame in a parent frame: x_parent = R * x_child + p.
struct SE3 {
  Matrix3 R = Matrix3::Identity();
  Vector3 p = Vector3::Zero();

  SE3() = default;
  SE3(const Matrix3& R_, const Vector3& p_) : R(R_), p(p_) {}
  static SE3 Identity() { return SE3(); }

  SE3 operator*(const SE3& o) const { return SE3(R * o.R, R * o.p + p); }
  SE3 inverse() const { return SE3(R.transpose(), -(R.transpose() * p)); }

  // Motion vector given in the child frame, expressed in the parent frame.
  Vector6 act_motion(const Vector6& m) const {
    Vector6 out;
    out.tail<3>().noalias() = R * m.tail<3>();
    out.head<3>().noalias() = R * m.head<3>();
    out.head<3>() += p.cross(out.tail<3>());
    return out;
  }
  // Motion vector given in the parent frame, expressed in the child frame.
  Vector6 act_inv_motion(const Vector6& m) const {
    Vector6 out;
    out.tail<3>().noalias() = R.transpose() * m.tail<3>();
    out.head<3>().noalias() = R.transpose() * (m.head<3>() - p.cross(m.tail<3>()));
    return out;
  }
  // Force vector given in the child frame, expressed in the parent frame.
  Vector6 act_force(const Vector6& f) const {
    Vector6 out;
    out.head<3>().noalias() = R * f.head<3>();
    out.tail<3>().noalias() = R * f.tail<3>();
    out.tail<3>() += p.cross(out.head<3>());
    return out;
  }
};

// Spatial cross products: motion x motion, and motion x* force.
inline Vector6 cross_motion(const Vector6& v, const Vector6& m) {
  Vector6 out;
  out.head<3>() = v.tail<3>().cross(m.head<3>()) + v.head<3>().cross(m.tail<3>());
  out.tail<3>() = v.tail<3>().cross(m.tail<3>());
  return out;
}
inline Vector6 cross_force(const Vector6& v, const Vector6& f) {
  Vector6 out;
  out.head<3>() = v.tail<3>().cross(f.head<3>());
  out.tail<3>() = v.tail<3>().cross(f.tail<3>()) + v.head<3>().cross(f.head<3>());
  return out;
}

// Rigid-body inertia: mass, centre of mass and rotational inertia about the centre of mass,
// all in the body's frame.
struct Inertia {
  double mass = 0.0;
  Vector3 com = Vector3::Zero();
  Matrix3 rotational = Matrix3::Zero();

  Inertia() = default;
  Inertia(double m, const Vector3& c, const Matrix3& I) : mass(m), com(c), rotational(I) {}

  // Momentum of a body moving with spatial velocity v (both in the body frame).
  Vector6 apply(const Vector6& v) const {
    Vector6 h;
    h.head<3>() = mass * (v.head<3>() - com.cross(v.tail<3>()));
    h.tail<3>().noalias() = rotational * v.tail<3>();
    h.tail<3>() += com.cross(h.head<3>());
    return h;
  }

  // This inertia expressed in the parent frame of placement M.
  Inertia transformed(const SE3& M) const {
    return Inertia(mass, M.R * com + M.p, M.R * rotational * M.R.transpose());
  }

  // Sum of two inertias given in the same frame.
  Inertia operator+(const Inertia& o) const {
    const double m = mass + o.mass;
    if (m <= 0.0) return Inertia(0.0, Vector3::Zero(), rotational + o.rotational);
    const Vector3 c = (mass * com + o.mass * o.com) / m;
    const Vector3 d1 = com - c, d2 = o.com - c;
    const Matrix3 I = rotational + o.rotational +
                      mass * (d1.squaredNorm() * Matrix3::Identity() - d1 * d1.transpose()) +
                      o.mass * (d2.squaredNorm() * Matrix3::Identity() - d2 * d2.transpose());
    return Inertia(m, c, I);
  }
};

// A subtree's composite inertia in the world frame, in its 10 parameters: mass m, first moment h = m c and the
// rotational inertia I_o about the world origin. Summing (13 adds) and applying them take
// fewer operations than the 6x6 form (36 adds, 36 multiply-adds).
struct CompositeInertia {
  double mass = 0.0;
  Vector3 first_moment = Vector3::Zero();  // h = m c
  Matrix3 rotational = Matrix3::Zero();    // I_o = I_c + m (|c|^2 1 - c c^T)

  // The body inertia I (in its body frame) expressed in the world, with the body at placement oMi.
  static CompositeInertia of_body(const Inertia& I, const SE3& oMi) {
    const Inertia world = I.transformed(oMi);  // centre of mass and I_c in world axes
    CompositeInertia Y;
    Y.mass = world.mass;
    Y.first_moment = world.mass * world.com;
    Y.rotational = world.rotational;
    Y.rotational.noalias() -= Y.first_moment * world.com.transpose();  // parallel axes, to the origin
    Y.rotational.diagonal().array() += Y.first_moment.dot(world.com);
    return Y;
  }
  CompositeInertia& operator+=(const CompositeInertia& o) {
    mass += o.mass;
    first_moment += o.first_moment;
    rotational += o.rotational;
    return *this;
  }
  // Momentum [linear; angular] of the subtree moving rigidly with world motion [v; w]: the 6x6 form's product.
  // A template, so a column of a 6 x nv Jacobian is read in place.
  template <typename Motion>
  Vector6 apply(const Eigen::MatrixBase<Motion>& motion) const {
    Vector6 h;
    h.head<3>() = linear_momentum(motion);
    h.tail<3>().noalias() = rotational * motion.template tail<3>();
    h.tail<3>() += first_moment.cross(motion.template head<3>());
    return h;
  }
  // Its linear rows alone: m v - h x w.
  template <typename Motion>
  Vector3 linear_momentum(const Eigen::MatrixBase<Motion>& motion) const {
    return mass * motion.template head<3>() - first_moment.cross(motion.template tail<3>());
  }
};

// SE(3) exponential of a twist [v; w] (body velocity integrated over unit time).
inline SE3 exp6(const Vector6& nu) {
  const Vector3 v = nu.head<3>(), w = nu.tail<3>();
  const double t2 = w.squaredNorm();
  const double t = std::sqrt(t2);
  double a, b, c;  // sin(t)/t, (1-cos t)/t^2, (t - sin t)/t^3
  if (t < 1e-4) {
    a = 1.0 - t2 / 6.0;
    b = 0.5 - t2 / 24.0;
    c = 1.0 / 6.0 - t2 / 120.0;
  } else {
    a = std::sin(t) / t;
    b = (1.0 - std::cos(t)) / t2;
    c = (t - std::sin(t)) / (t2 * t);
  }
  const Matrix3 W = skew(w);
  const Matrix3 W2 = W * W;
  SE3 M;
  M.R = Matrix3::Identity() + a * W + b * W2;
  M.p = (Matrix3::Identity() + b * W + c * W2) * v;
  return M;
}

// Inverse of exp6: the twist that moves the identity to M in unit time.
inline Vector6 log6(const SE3& M) {
  const Eigen::AngleAxisd aa(M.R);
  const Vector3 w = aa.angle() * aa.axis();
  const double t = aa.angle();
  const Matrix3 W = skew(w);
  double k;  // (1 - t/2 * cot(t/2)) / t^2
  if (t < 1e-4) {
    k = 1.0 / 12.0 + t * t / 720.0;
  } else {
    k = (1.0 - 0.5 * t * std::cos(0.5 * t) / std::sin(0.5 * t)) / (t * t);
  }
  const Matrix3 Vinv = Matrix3::Identity() - 0.5 * W + k * W * W;
  Vector6 nu;
  nu.head<3>() = Vinv * M.p;
  nu.tail<3>() = w;
  return nu;
}

}  // namespace legstiff
