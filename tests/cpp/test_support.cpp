#include "test_support.hpp"

#include "legstiff/kinematics.hpp"

namespace legstiff_test {

void random_state(const Model& model, std::mt19937& rng, const VectorX& q_ref, VectorX& q, VectorX& v,
                  double spread) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> n(0.0, 1.0);
  q = q_ref;
  const int nq0 = model.root_nq();
  if (model.floating_base() == legstiff::FloatingBase::Spatial) {
    for (int k = 0; k < 3; ++k) q[k] = u(rng);
    Eigen::Vector4d quat(n(rng), n(rng), n(rng), n(rng));
    q.segment<4>(3) = quat.normalized();
  } else {
    for (int k = 0; k < nq0; ++k) q[k] += 0.5 * spread * u(rng);
  }
  for (int k = nq0; k < model.nq(); ++k) q[k] += spread * u(rng);
  v.resize(model.nv());
  for (int k = 0; k < model.nv(); ++k) v[k] = 2.0 * u(rng);
}

MatrixX finite_difference(const Model& model, const std::function<VectorX(const VectorX&)>& f, const VectorX& q,
                          double eps) {
  const VectorX f0 = f(q);
  MatrixX out(f0.size(), model.nv());
  VectorX dq = VectorX::Zero(model.nv()), qp(model.nq()), qm(model.nq());
  for (int k = 0; k < model.nv(); ++k) {
    dq.setZero();
    dq[k] = eps;
    legstiff::integrate(model, q, dq, qp);
    legstiff::integrate(model, q, -dq, qm);
    out.col(k) = (f(qp) - f(qm)) / (2.0 * eps);
  }
  return out;
}

legstiff::CompliantPlane paper_plane(const Model& model, const VectorX& q0, double depth) {
  legstiff::Data d(model);
  legstiff::forward_kinematics(model, d, q0);
  const legstiff::Vector3 n(-std::cos(M_PI / 6), -std::sin(M_PI / 6), 0.0);
  const legstiff::Vector3 D0 = legstiff::get_frame_placement(model, d, model.frame_id("D")).p;
  return legstiff::CompliantPlane(model, "D", D0 + depth * n, n, 1000.0);
}

std::string b1_z1_urdf() { return LEGSTIFF_B1_Z1_URDF; }

}  // namespace legstiff_test
