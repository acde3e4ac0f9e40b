#include "legstiff/configuration.hpp"

#include <algorithm>

#include "legstiff/error.hpp"

namespace legstiff {

namespace {

SE3 free_flyer_placement(const double* q) {
  const Eigen::Quaterniond quat(q[6], q[3], q[4], q[5]);
  return SE3(quat.normalized().toRotationMatrix(), Vector3(q[0], q[1], q[2]));
}

// Stores M, choosing the quaternion sign on the side of `hemisphere` (as Pinocchio does).
void store_free_flyer(const SE3& M, const double* hemisphere, double* q) {
  Eigen::Quaterniond quat(M.R);
  quat.normalize();
  const double dot = quat.x() * hemisphere[3] + quat.y() * hemisphere[4] + quat.z() * hemisphere[5] +
                     quat.w() * hemisphere[6];
  if (dot < 0.0) quat.coeffs() *= -1.0;
  q[0] = M.p.x();
  q[1] = M.p.y();
  q[2] = M.p.z();
  q[3] = quat.x();
  q[4] = quat.y();
  q[5] = quat.z();
  q[6] = quat.w();
}

}  // namespace

namespace detail {

void integrate_unchecked(const Model& model, const double* q, const double* v, double* q_out) {
  const int off_q = model.root_nq(), off_v = model.root_nv();
  if (model.floating_base() == FloatingBase::Spatial) {
    const SE3 M = free_flyer_placement(q) * exp6(Eigen::Map<const Vector6>(v));
    double ref[7];
    std::copy(q, q + 7, ref);
    store_free_flyer(M, ref, q_out);
  } else {
    for (int k = 0; k < off_q; ++k) q_out[k] = q[k] + v[k];
  }
  for (int k = 0; k < model.nv() - off_v; ++k) q_out[off_q + k] = q[off_q + k] + v[off_v + k];
}

}  // namespace detail

void integrate(const Model& model, ConstVectorRef q, ConstVectorRef v, VectorRef q_out) {
  check_configuration(model, q);
  check_velocity(model, v);
  if (q_out.size() != model.nq()) throw Error("q_out has size " + std::to_string(q_out.size()) + ", expected " +
                                              std::to_string(model.nq()));
  detail::integrate_unchecked(model, q.data(), v.data(), q_out.data());
}

void difference(const Model& model, ConstVectorRef q0, ConstVectorRef q1, VectorRef v_out) {
  check_configuration(model, q0, "q0");
  check_configuration(model, q1, "q1");
  if (v_out.size() != model.nv()) throw Error("v_out has size " + std::to_string(v_out.size()) + ", expected " +
                                              std::to_string(model.nv()));
  const int off_q = model.root_nq(), off_v = model.root_nv();
  if (model.floating_base() == FloatingBase::Spatial) {
    v_out.head<6>() = log6(free_flyer_placement(q0.data()).inverse() * free_flyer_placement(q1.data()));
  } else {
    v_out.head(off_v) = q1.head(off_q) - q0.head(off_q);
  }
  v_out.tail(model.nv() - off_v) = q1.tail(model.nq() - off_q) - q0.tail(model.nq() - off_q);
}

void normalize(const Model& model, VectorRef q) {
  if (q.size() != model.nq()) throw Error("q has size " + std::to_string(q.size()) + ", expected " +
                                          std::to_string(model.nq()));
  if (model.floating_base() != FloatingBase::Spatial) return;
  const double n = q.segment<4>(3).norm();
  if (!(n > 0.0) || !std::isfinite(n)) throw Error("q[3:7] is a zero or non-finite quaternion");
  q.segment<4>(3) /= n;
}

}  // namespace legstiff
