#include "legstiff/dynamics.hpp"

#include "legstiff/center_of_mass.hpp"
#include "legstiff/planar_dynamics.hpp"

namespace legstiff {

namespace detail {

void rnea_pass(const Model& model, Data& data, bool with_motion, VectorX& out) {
  const auto& bodies = model.bodies();
  const int nb = model.nbodies();
  const Vector3 up = -model.gravity();
  for (int i = 0; i < nb; ++i) {
    const Inertia& I = bodies[i].inertia;
    Vector6 acc;
    acc.head<3>().noalias() = data.oMi[i].R.transpose() * up;
    acc.tail<3>().setZero();
    if (with_motion) {
      acc += data.a[i];
      data.f[i] = I.apply(acc) + cross_force(data.v[i], I.apply(data.v[i]));
    } else {
      data.f[i] = I.apply(acc);
    }
  }
  for (int i = nb - 1; i >= 0; --i) {
    const Body& b = bodies[i];
    if (b.nv == 1) {
      out[b.idx_v] = data.S.col(b.idx_v).dot(data.f[i]);
    } else if (b.nv > 1) {
      out.segment(b.idx_v, b.nv).noalias() = data.S.middleCols(b.idx_v, b.nv).transpose() * data.f[i];
    }
    if (b.parent >= 0) data.f[b.parent] += data.liMi[i].act_force(data.f[i]);
  }
}

void composite_inertia_pass(const Model& model, Data& data) {
  const int nb = model.nbodies();
  for (int i = 0; i < nb; ++i) data.oYcrb[i] = CompositeInertia::of_body(model.bodies()[i].inertia, data.oMi[i]);
  for (int i = nb - 1; i > 0; --i) data.oYcrb[model.bodies()[i].parent] += data.oYcrb[i];
}

void crba_pass(const Model& model, Data& data) {
  composite_inertia_pass(model, data);
  const auto& bodies = model.bodies();
  // Column k of M, one dof at a time: fixed-size 6-vectors, where a block of a joint's nv columns would be
  // dynamic-size (most joints have one dof, and Eigen's set-up of a dynamic product outweighs its arithmetic).
  for (int i = 0; i < model.nbodies(); ++i) {
    const Body& b = bodies[i];
    for (int k = b.idx_v; k < b.idx_v + b.nv; ++k) {
      const Vector6 F = data.oYcrb[i].apply(data.J.col(k));
      for (int r = b.idx_v; r <= k; ++r) data.M(r, k) = data.J.col(r).dot(F);
      for (int j = b.parent; j >= 0; j = bodies[j].parent)
        for (int r = bodies[j].idx_v; r < bodies[j].idx_v + bodies[j].nv; ++r) data.M(r, k) = data.J.col(r).dot(F);
    }
  }
  const int nv = model.nv();
  for (int c = 0; c < nv; ++c)
    for (int r = c + 1; r < nv; ++r) data.M(r, c) = data.M(c, r);
}

void com_pass(const Model& model, Data& data) {
  const double mass = model.total_mass();
  const auto& bodies = model.bodies();
  if (mass <= 0.0) {
    data.com.setZero();
    data.Jcom.setZero();
    return;
  }
  // The root composite inertia's first moment is m * com.
  data.com = data.oYcrb[0].first_moment / mass;
  for (int i = 0; i < model.nbodies(); ++i) {
    const Body& b = bodies[i];
    for (int k = b.idx_v; k < b.idx_v + b.nv; ++k)
      data.Jcom.col(k) = data.oYcrb[i].linear_momentum(data.J.col(k)) / mass;
  }
}

void compute_all_terms_unchecked(const Model& model, Data& data, const double* q, const double* v, bool with_com) {
  if (model.xy_planar()) return planar_all_terms(model, data, q, v, with_com);
  kinematics_pass(model, data, q, v, nullptr);
  joint_jacobians_pass(model, data);
  crba_pass(model, data);
  if (with_com) com_pass(model, data);
  rnea_pass(model, data, true, data.nle);
}

}  // namespace detail

const VectorX& rnea(const Model& model, Data& data, ConstVectorRef q, ConstVectorRef v, ConstVectorRef a) {
  forward_kinematics(model, data, q, v, a);
  detail::rnea_pass(model, data, true, data.tau);
  return data.tau;
}

const VectorX& nonlinear_effects(const Model& model, Data& data, ConstVectorRef q, ConstVectorRef v) {
  forward_kinematics(model, data, q, v);
  detail::rnea_pass(model, data, true, data.nle);
  return data.nle;
}

const VectorX& gravity_torques(const Model& model, Data& data, ConstVectorRef q) {
  forward_kinematics(model, data, q);
  detail::rnea_pass(model, data, false, data.g);
  return data.g;
}

const MatrixX& crba(const Model& model, Data& data, ConstVectorRef q) {
  compute_joint_jacobians(model, data, q);
  detail::crba_pass(model, data);
  return data.M;
}

void compute_all_terms(const Model& model, Data& data, ConstVectorRef q, ConstVectorRef v) {
  check_data(model, data);
  check_configuration(model, q);
  check_velocity(model, v);
  detail::compute_all_terms_unchecked(model, data, q.data(), v.data());
}

const Vector3& center_of_mass(const Model& model, Data& data, ConstVectorRef q) {
  forward_kinematics(model, data, q);
  const double mass = model.total_mass();
  data.com.setZero();
  for (int i = 0; i < model.nbodies(); ++i) {
    const Inertia& I = model.bodies()[i].inertia;
    data.com += I.mass * (data.oMi[i].R * I.com + data.oMi[i].p);
  }
  if (mass > 0.0) data.com /= mass;
  return data.com;
}

const Matrix3X& com_jacobian(const Model& model, Data& data, ConstVectorRef q) {
  compute_joint_jacobians(model, data, q);
  detail::composite_inertia_pass(model, data);
  detail::com_pass(model, data);
  return data.Jcom;
}

}  // namespace legstiff
