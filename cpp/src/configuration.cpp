#include "legstiff/configuration.hpp"

#include <algorithm>
#include <cmath>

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

void integrate_joints(const Model& model, const double* q, const double* dq, double* q_out) {
  const int off_v = model.root_nv();
  for (int i = 1; i < model.nbodies(); ++i) {
    const Body& b = model.bodies()[i];
    const double step = dq[b.idx_v - off_v];
    if (b.joint_type == JointType::Continuous) {
      // Rotates (cos, sin) by the step, then renormalises, so round-off does not drift off the circle.
      const double c = q[b.idx_q], s = q[b.idx_q + 1], cd = std::cos(step), sd = std::sin(step);
      const double c1 = c * cd - s * sd, s1 = s * cd + c * sd, n = std::hypot(c1, s1);
      q_out[b.idx_q] = c1 / n;
      q_out[b.idx_q + 1] = s1 / n;
    } else {
      q_out[b.idx_q] = q[b.idx_q] + step;
    }
  }
}

void difference_joints(const Model& model, const double* q0, const double* q1, double* dq) {
  const int off_v = model.root_nv();
  for (int i = 1; i < model.nbodies(); ++i) {
    const Body& b = model.bodies()[i];
    double& out = dq[b.idx_v - off_v];
    if (b.joint_type == JointType::Continuous) {
      // The signed angle from q0 to q1, in (-pi, pi]: the shortest way round.
      const double c0 = q0[b.idx_q], s0 = q0[b.idx_q + 1], c1 = q1[b.idx_q], s1 = q1[b.idx_q + 1];
      out = std::atan2(c0 * s1 - s0 * c1, c0 * c1 + s0 * s1);
    } else {
      out = q1[b.idx_q] - q0[b.idx_q];
    }
  }
}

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
  integrate_joints(model, q, v + off_v, q_out);
}

}  // namespace detail

void integrate(const Model& model, ConstVectorRef q, ConstVectorRef v, VectorRef q_out) {
  check_configuration(model, q);
  check_velocity(model, v);
  if (q_out.size() != model.nq()) throw Error("q_out has size " + std::to_string(q_out.size()) + ", expected " +
                                              std::to_string(model.nq()));
  detail::integrate_unchecked(model, q.data(), v.data(), q_out.data());
}

void integrate_joints(const Model& model, ConstVectorRef q, ConstVectorRef dq_joints, VectorRef q_out) {
  check_configuration(model, q);
  check_vector(dq_joints, model.na(), "dq_joints");
  if (q_out.size() != model.nq()) throw Error("q_out has size " + std::to_string(q_out.size()) + ", expected " +
                                              std::to_string(model.nq()));
  if (q_out.data() != q.data()) q_out = q;
  detail::integrate_joints(model, q_out.data(), dq_joints.data(), q_out.data());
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
  detail::difference_joints(model, q0.data(), q1.data(), v_out.data() + off_v);
}

void normalize(const Model& model, VectorRef q) {
  if (q.size() != model.nq()) throw Error("q has size " + std::to_string(q.size()) + ", expected " +
                                          std::to_string(model.nq()));
  for (const UnitNormBlock& u : model.unit_norm_blocks()) {
    auto unit = q.segment(u.begin, u.size);
    const double n = unit.norm();
    if (!(n > 0.0) || !std::isfinite(n))
      throw Error(u.kind == UnitNormKind::Quaternion ? std::string("q[3:7] is a zero or non-finite quaternion")
                              : "q[" + std::to_string(u.begin) + ":" + std::to_string(u.begin + 2) +
                                    "], the (cos, sin) of continuous joint '" + model.bodies()[u.body].joint_name +
                                    "', is zero or non-finite");
    unit /= n;
  }
}

}  // namespace legstiff
