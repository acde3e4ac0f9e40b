#include "legstiff/constrained_dynamics.hpp"

#include "legstiff/cholesky_rows.hpp"
#include "legstiff/dynamics.hpp"
#include "legstiff/error.hpp"
#include "legstiff/foot_rows.hpp"
#include "legstiff/small_product.hpp"

namespace legstiff {

namespace {

// The last dof on the branch above `frame`'s body (its own, or its nearest moving ancestor's), -1 if none.
int deepest_dof(const Model& model, int frame) {
  for (int j = model.frames()[frame].body; j >= 0; j = model.bodies()[j].parent)
    if (model.bodies()[j].nv > 0) return model.bodies()[j].idx_v + model.bodies()[j].nv - 1;
  return -1;
}

}  // namespace

ContactData::ContactData(const Model& model, const Stance& stance)
    : model_tag((check_same_model(model, stance.model_tag(), "the stance"), model)),
      A(MatrixX::Zero(stance.rows(), model.nv())),
      contact_bias_acceleration(VectorX::Zero(stance.rows())),
      closure_residual(VectorX::Zero(stance.rows())),
      bias_with_plane(VectorX::Zero(model.nv())),
      J_D(Matrix3X::Zero(3, model.nv())),
      M_factor(model),
      Y(RowMatrixX::Zero(model.nv(), stance.rows())),
      Minv_At(RowMatrixX::Zero(model.nv(), stance.rows())),
      AMinvAt(MatrixX::Zero(stance.rows(), stance.rows())),
      foot_dof(stance.size(), -1),
      AMinvAt_llt(stance.rows()),
      force_from_torque(RowMatrixX::Zero(stance.rows(), model.na())),
      force_bias(VectorX::Zero(stance.rows())),
      normal_map(MatrixX::Zero(stance.size(), model.na())),
      normal_offset(VectorX::Zero(stance.size())),
      tangent_map(MatrixX::Zero((stance.dim() - 1) * stance.size(), model.na())),
      tangent_offset(VectorX::Zero((stance.dim() - 1) * stance.size())),
      lambda(VectorX::Zero(stance.rows())),
      ddq(VectorX::Zero(model.nv())),
      normal_force(VectorX::Zero(stance.size())),
      tangential_force(VectorX::Zero((stance.dim() - 1) * stance.size())),
      rhs(VectorX::Zero(stance.rows())),
      rhs_v(VectorX::Zero(model.nv())) {
  for (int i = 0; i < stance.size(); ++i) foot_dof[i] = deepest_dof(model, stance.feet()[i].frame);
}

namespace {

// A M^-1 A^T = Y^T Y, block by block of feet (a, b): a foot's columns of Y are zero off its branch (L^-T keeps a
// column on the ancestors of its last entry), so the sum runs over the dofs both branches share, from where the
// two chains meet to the root. On B1+Z1 that is 6 of 25 rows for two legs, 9 for one.
template <int D>  // rows per foot, fixed so that the block's loops unroll
void gram_on_shared_branches(ContactData& cd, const std::vector<int>& parent) {
  const int s = static_cast<int>(cd.foot_dof.size());
  const double* Y = cd.Y.data();
  const Eigen::Index stride = cd.Y.outerStride();
  for (int b = 0; b < s; ++b) {
    for (int a = 0; a <= b; ++a) {
      int i = cd.foot_dof[a], j = cd.foot_dof[b];
      while (i != j) {  // a parent's index is below its child's, so the deeper of the two climbs
        if (i > j) i = parent[i]; else j = parent[j];
      }
      Eigen::Matrix<double, D, D> block = Eigen::Matrix<double, D, D>::Zero();
      for (int k = i; k >= 0; k = parent[k]) {
        const Eigen::Map<const Eigen::Matrix<double, D, 1>> ya(Y + k * stride + D * a), yb(Y + k * stride + D * b);
        block.noalias() += ya * yb.transpose();
      }
      cd.AMinvAt.template block<D, D>(D * a, D * b) = block;
      cd.AMinvAt.template block<D, D>(D * b, D * a) = block.transpose();
    }
  }
}

}  // namespace

bool factorize_contact_constraints(const Data& data, ContactData& cd) {
  // With M = L^T L: Y = L^-T A^T keeps each foot's column on that foot's ancestors, and A M^-1 A^T = Y^T Y.
  if (!cd.M_factor.compute(data.M)) return false;
  cd.Y = cd.A.transpose();  // the same memory order: a copy
  cd.M_factor.solve_lt_rows(cd.Y);
  if (cd.A.rows() == 3 * static_cast<Eigen::Index>(cd.foot_dof.size())) {
    gram_on_shared_branches<3>(cd, cd.M_factor.parents());
  } else {
    gram_on_shared_branches<2>(cd, cd.M_factor.parents());  // a planar stance
  }
  return cd.AMinvAt_llt.compute(cd.AMinvAt);
}

void compute_constraint_terms(const Model& model, Data& data, const Stance& stance, const CompliantPlane* plane,
                              ContactData& cd) {
  const int d = stance.dim();
  for (int i = 0; i < stance.size(); ++i) {
    const StanceFoot& foot = stance.feet()[i];
    detail::frame_translation_rows(model, data, foot.frame, cd.A.middleRows(d * i, d));
    cd.foot_dof[i] = deepest_dof(model, foot.frame);
    cd.contact_bias_acceleration.segment(d * i, d) = get_frame_bias_acceleration(model, data, foot.frame).head(d);
    cd.closure_residual.segment(d * i, d) = (data.oMf[foot.frame].p - foot.anchor).head(d);
  }
  cd.bias_with_plane = data.nle;
  if (plane) {
    detail::frame_translation_rows(model, data, plane->frame(), cd.J_D);
    cd.r_D = data.oMf[plane->frame()].p;
    cd.penetration = plane->penetration(cd.r_D);
    cd.plane_force = plane->force(cd.r_D);
    // Eq. (12) as corrected in docs/paper_example.md: h_k = h + k s J_D^T n inside the environment.
    if (cd.penetration < 0.0) cd.bias_with_plane.noalias() += (plane->stiffness() * cd.penetration) * (cd.J_D.transpose() * plane->normal());
  }
}

void split_contact_forces(const Stance& stance, const VectorX& lambda, VectorX& N, VectorX& f) {
  const int d = stance.dim();
  for (int i = 0; i < stance.size(); ++i) {
    const StanceFoot& foot = stance.feet()[i];
    const double* li = lambda.data() + d * i;  // 2 or 3 entries: plain loops, where Eigen sets up a dynamic dot
    double n = 0.0;
    for (int r = 0; r < d; ++r) n += foot.normal[r] * li[r];
    N[i] = n;
    for (int t = 0; t < d - 1; ++t) {
      double x = 0.0;
      for (int r = 0; r < d; ++r) x += foot.tangents(r, t) * li[r];
      f[(d - 1) * i + t] = x;
    }
  }
}

void contact_maps_from_factors(const Model& model, const Stance& stance, ContactData& cd) {
  reaction_maps_from_factors(model, cd);
  foot_maps_from_reaction_maps(stance, cd);
}

void reaction_maps_from_factors(const Model& model, ContactData& cd) {
  inverse_inertia_constraint_map(cd);
  reaction_maps_from_inverse_inertia_map(model, cd);
}

void inverse_inertia_constraint_map(ContactData& cd) {
  cd.Minv_At = cd.Y;  // M^-1 A^T = L^-1 Y
  cd.M_factor.solve_l_rows(cd.Minv_At);
}

void reaction_maps_from_inverse_inertia_map(const Model& model, ContactData& cd) {
  const int na = model.na();
  // B1 = -(A M^-1 A^T)^-1 A M^-1 B, and A M^-1 B is the last na columns of (M^-1 A^T)^T.
  cd.force_from_torque = -cd.Minv_At.bottomRows(na).transpose();
  cholesky_solve_rows(cd.AMinvAt_llt.matrixLLT(), cd.force_from_torque);
  // B2 = (A M^-1 A^T)^-1 (A M^-1 h_k - dA v).
  small_product_vector(cd.Minv_At.transpose(), cd.bias_with_plane, cd.force_bias);
  cd.force_bias -= cd.contact_bias_acceleration;
  cd.AMinvAt_llt.solve_in_place(cd.force_bias);
}

void foot_maps_from_reaction_maps(const Stance& stance, ContactData& cd) {
  const int d = stance.dim();
  for (int i = 0; i < stance.size(); ++i) {
    const StanceFoot& foot = stance.feet()[i];
    const auto n = foot.normal.head(d);
    const auto tangents = foot.tangents.topLeftCorner(d, d - 1);
    const auto b1_foot = cd.force_from_torque.middleRows(d * i, d);
    foot_rows_product(n.transpose(), b1_foot, cd.normal_map.row(i));
    foot_rows_product(tangents.transpose(), b1_foot, cd.tangent_map.middleRows((d - 1) * i, d - 1));
    cd.normal_offset[i] = n.dot(cd.force_bias.segment(d * i, d));
    cd.tangent_offset.segment((d - 1) * i, d - 1).noalias() = tangents.transpose() * cd.force_bias.segment(d * i, d);
  }
}

bool compute_contact_maps(const Model& model, const Data& data, const Stance& stance, ContactData& cd) {
  if (!factorize_contact_constraints(data, cd)) return false;
  contact_maps_from_factors(model, stance, cd);
  return true;
}

double reaction_map_adjoint(const Model& model, ContactData& cd, const VectorX& w, VectorX& B1t_w) {
  // s = (A M^-1 A^T)^-1 w and t = M^-1 A^T s = L^-1 Y s; then B1^T w = -(B^T t) and w^T B2 = t^T h_k - s^T dA v.
  cd.rhs = w;
  cholesky_solve_vector(cd.AMinvAt_llt.matrixLLT(), cd.rhs);
  small_product_vector(cd.Y, cd.rhs, cd.rhs_v);
  cd.M_factor.solve_l(cd.rhs_v);
  B1t_w = -cd.rhs_v.tail(model.na());
  return cd.rhs_v.dot(cd.bias_with_plane) - cd.rhs.dot(cd.contact_bias_acceleration);
}

namespace {

// lambda from cd.rhs_v = B tau - h_k: (A M^-1 A^T) lambda = rhs - A M^-1 rhs_v, with A M^-1 x = Y^T L^-T x.
// Leaves L^-T rhs_v in cd.rhs_v.
void solve_reactions(ContactData& cd) {
  cd.M_factor.solve_lt(cd.rhs_v);
  small_product_vector(cd.Y.transpose(), cd.rhs_v, cd.rhs, ProductInto::Subtract);
  cd.lambda = cd.rhs;
  cd.AMinvAt_llt.solve_in_place(cd.lambda);
}

}  // namespace

void contact_reactions(const Model& model, const Stance& stance, ContactData& cd, const VectorX& tau) {
  const int na = model.na();
  cd.rhs_v = -cd.bias_with_plane;
  cd.rhs_v.tail(na) += tau;
  cd.rhs = -cd.contact_bias_acceleration;
  solve_reactions(cd);
  split_contact_forces(stance, cd.lambda, cd.normal_force, cd.tangential_force);
}

namespace detail {

bool forward_dynamics_unchecked(const Model& model, Data& data, const Stance& stance, const CompliantPlane* plane,
                                ContactData& cd, const double* q, const double* v, const double* tau,
                                const Baumgarte& baumgarte) {
  compute_all_terms_unchecked(model, data, q, v);
  compute_constraint_terms(model, data, stance, plane, cd);
  if (!factorize_contact_constraints(data, cd)) return false;
  // lambda enforcing A qdd = -dA v - kd A v - kp c1, then qdd = M^-1 (B tau - h_k + A^T lambda).
  const int na = model.na();
  cd.rhs_v = -cd.bias_with_plane;
  cd.rhs_v.tail(na) += Eigen::Map<const VectorX>(tau, na);
  cd.rhs = -cd.contact_bias_acceleration;
  if (baumgarte.enabled) {
    cd.rhs.noalias() -= baumgarte.kd * (cd.A * Eigen::Map<const VectorX>(v, model.nv()));
    cd.rhs -= baumgarte.kp * cd.closure_residual;
  }
  solve_reactions(cd);
  // L^-T (B tau - h_k + A^T lambda) = L^-T (B tau - h_k) + Y lambda.
  cd.ddq = cd.rhs_v;
  small_product_vector(cd.Y, cd.lambda, cd.ddq, ProductInto::Add);
  cd.M_factor.solve_l(cd.ddq);
  split_contact_forces(stance, cd.lambda, cd.normal_force, cd.tangential_force);
  return true;
}

}  // namespace detail

bool forward_dynamics(const Model& model, Data& data, const Stance& stance, const CompliantPlane* plane,
                      ContactData& cd, ConstVectorRef q, ConstVectorRef v, ConstVectorRef tau,
                      const Baumgarte& baumgarte) {
  check_configuration(model, q);
  check_velocity(model, v);
  check_vector(tau, model.na(), "tau");
  check_data(model, data);
  check_same_model(model, stance.model_tag(), "the stance");
  check_same_model(model, cd.model_tag, "the ContactData");
  if (cd.A.rows() != stance.rows() || cd.A.cols() != model.nv())
    throw Error("ContactData was built for another model or stance");
  return detail::forward_dynamics_unchecked(model, data, stance, plane, cd, q.data(), v.data(), tau.data(), baumgarte);
}

}  // namespace legstiff
