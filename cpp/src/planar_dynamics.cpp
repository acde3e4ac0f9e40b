#include "legstiff/planar_dynamics.hpp"

#include <algorithm>
#include <cmath>

#include "legstiff/dynamics.hpp"

namespace legstiff {

namespace {

// A turn about z, by the angle of cosine c and sine s.
struct Turn {
  double c = 1.0, s = 0.0;
};
Turn compose(const Turn& a, const Turn& b) { return {a.c * b.c - a.s * b.s, a.s * b.c + a.c * b.s}; }
Turn turn_of(const Matrix3& R) { return {R(0, 0), R(1, 0)}; }
// R (x, y) and R^T (x, y).
void turn(const Turn& r, double x, double y, double& ox, double& oy) {
  ox = r.c * x - r.s * y;
  oy = r.s * x + r.c * y;
}
void turn_back(const Turn& r, double x, double y, double& ox, double& oy) {
  ox = r.c * x + r.s * y;
  oy = -r.s * x + r.c * y;
}

// Entry by entry: Eigen's comma initializer checks its count at each entry.
void write_placement(const Turn& r, double x, double y, SE3& M) {
  double* R = M.R.data();  // column-major
  R[0] = r.c, R[1] = r.s, R[2] = 0.0;
  R[3] = -r.s, R[4] = r.c, R[5] = 0.0;
  R[6] = 0.0, R[7] = 0.0, R[8] = 1.0;
  M.p = Vector3(x, y, 0.0);
}
// A motion or force (x, y, 0, 0, 0, w) into 6 contiguous entries.
void write_planar(double x, double y, double w, double* m) {
  m[0] = x, m[1] = y, m[2] = 0.0, m[3] = 0.0, m[4] = 0.0, m[5] = w;
}

// A turn about z only, with no offset along z: the placements a planar tree's 2-D passes can carry. To round-off
// (1e-12), which a rotation built from an angle about z, or composed with one, carries in its z entries.
bool stays_in_plane(const SE3& X) {
  const Matrix3& R = X.R;
  const double off_plane = std::max({std::abs(R(0, 2)), std::abs(R(1, 2)), std::abs(R(2, 0)), std::abs(R(2, 1)),
                                     std::abs(R(2, 2) - 1.0), std::abs(X.p.z()), std::abs(R(0, 0) - R(1, 1)),
                                     std::abs(R(0, 1) + R(1, 0))});
  return off_plane <= 1e-12;
}

// The in-plane momentum (x, y, n_z) of a body of mass m, centre (cx, cy) and z-z moment izz about it, moving with
// (x, y, w), all in its body frame: the plane's rows of Inertia::apply.
struct PlanarInertia {
  double m, cx, cy, izz;
  void apply(double x, double y, double w, double& hx, double& hy, double& hn) const {
    hx = m * (x - cy * w);
    hy = m * (y + cx * w);
    hn = izz * w + cx * hy - cy * hx;
  }
};

// Joint placements, velocities and bias accelerations (body frame), world Jacobian columns, each body's RNEA force
// and its world inertia: the forward sweep of kinematics_pass, joint_jacobians_pass, rnea_pass and
// composite_inertia_pass at once.
void forward_sweep(const Model& model, Data& data, const double* q, const double* v) {
  const auto& bodies = model.bodies();
  const Vector3 up = -model.gravity();
  for (int i = 0; i < model.nbodies(); ++i) {
    const Body& b = bodies[i];
    Turn local = turn_of(b.placement.R);
    double px = b.placement.p.x(), py = b.placement.p.y();
    double jx = 0.0, jy = 0.0, jw = 0.0;  // the joint's velocity, body frame
    const double* qi = q + b.idx_q;
    const double* vi = v + b.idx_v;
    if (b.joint_type == JointType::Revolute) {
      const double az = b.axis.z();  // +-1: about -z is the opposite angle
      local = compose(local, {std::cos(qi[0]), az * std::sin(qi[0])});
      jw = az * vi[0];
    } else if (b.joint_type == JointType::Planar) {
      double dx, dy;
      turn(local, qi[0], qi[1], dx, dy);
      px += dx;
      py += dy;
      const Turn j{std::cos(qi[2]), std::sin(qi[2])};
      local = compose(local, j);
      // Its linear columns are the joint turn's transpose: (x, y) rates in the parent, seen from the body.
      data.S(0, b.idx_v) = j.c;
      data.S(1, b.idx_v) = -j.s;
      data.S(0, b.idx_v + 1) = j.s;
      data.S(1, b.idx_v + 1) = j.c;
      turn_back(j, vi[0], vi[1], jx, jy);
      jw = vi[2];
    }
    write_placement(local, px, py, data.liMi[i]);

    const int p = b.parent;
    Turn world = local;
    double ox = px, oy = py;
    double vx = jx, vy = jy, w = jw, ax, ay, aw = 0.0;
    if (p < 0) {
      ax = w * jy;  // the planar root's c_J = -w x v_J
      ay = -w * jx;
    } else {
      const Turn pt = turn_of(data.oMi[p].R);
      world = compose(pt, local);
      turn(pt, px, py, ox, oy);
      ox += data.oMi[p].p.x();
      oy += data.oMi[p].p.y();
      const Vector6& vp = data.v[p];
      const Vector6& ap = data.a[p];
      turn_back(local, vp[0] - py * vp[5], vp[1] + px * vp[5], vx, vy);
      w += vp[5];
      turn_back(local, ap[0] - py * ap[5], ap[1] + px * ap[5], ax, ay);
      aw = ap[5];
      ax += vy * jw;  // v x v_J of a revolute joint
      ay -= vx * jw;
    }
    write_placement(world, ox, oy, data.oMi[i]);
    write_planar(vx, vy, w, data.v[i].data());
    write_planar(ax, ay, aw, data.a[i].data());

    for (int k = b.idx_v; k < b.idx_v + b.nv; ++k) {
      const double sw = data.S(5, k);
      double lx, ly;
      turn(world, data.S(0, k), data.S(1, k), lx, ly);
      write_planar(lx + oy * sw, ly - ox * sw, sw, data.J.col(k).data());
    }

    const Inertia& I = b.inertia;
    const PlanarInertia body{I.mass, I.com.x(), I.com.y(), I.rotational(2, 2)};
    double gx, gy, fx, fy, fn, hx, hy, hn;
    turn_back(world, up.x(), up.y(), gx, gy);
    body.apply(ax + gx, ay + gy, aw, fx, fy, fn);
    body.apply(vx, vy, w, hx, hy, hn);
    write_planar(fx - w * hy, fy + w * hx, fn + vx * hy - vy * hx, data.f[i].data());

    double cx, cy;
    turn(world, I.com.x(), I.com.y(), cx, cy);
    cx += ox;
    cy += oy;
    CompositeInertia& Y = data.oYcrb[i];
    Y.mass = I.mass;
    Y.first_moment = Vector3(I.mass * cx, I.mass * cy, I.mass * I.com.z());
    Y.rotational.setZero();
    Y.rotational(2, 2) = I.rotational(2, 2) + I.mass * (cx * cx + cy * cy);
  }
}

// RNEA's projection and the forces' and composite inertias' sums towards the root.
void backward_sweep(const Model& model, Data& data) {
  const auto& bodies = model.bodies();
  for (int i = model.nbodies() - 1; i >= 0; --i) {
    const Body& b = bodies[i];
    const Vector6& f = data.f[i];
    for (int k = b.idx_v; k < b.idx_v + b.nv; ++k)
      data.nle[k] = data.S(0, k) * f[0] + data.S(1, k) * f[1] + data.S(5, k) * f[5];
    const int p = b.parent;
    if (p < 0) continue;
    const SE3& X = data.liMi[i];
    double lx, ly;
    turn(turn_of(X.R), f[0], f[1], lx, ly);
    Vector6& fp = data.f[p];
    fp[0] += lx;
    fp[1] += ly;
    fp[5] += f[5] + X.p.x() * ly - X.p.y() * lx;
    CompositeInertia& Yp = data.oYcrb[p];
    const CompositeInertia& Y = data.oYcrb[i];
    Yp.mass += Y.mass;
    Yp.first_moment += Y.first_moment;
    Yp.rotational(2, 2) += Y.rotational(2, 2);
  }
}

// crba_pass in the plane: M(r, k) = M(k, r) = J_r^T Y_i J_k over the branch above body i.
void planar_crba(const Model& model, Data& data) {
  const auto& bodies = model.bodies();
  const Matrix6X& J = data.J;
  for (int i = 0; i < model.nbodies(); ++i) {
    const Body& b = bodies[i];
    const CompositeInertia& Y = data.oYcrb[i];
    const double m = Y.mass, hx = Y.first_moment.x(), hy = Y.first_moment.y(), izz = Y.rotational(2, 2);
    for (int k = b.idx_v; k < b.idx_v + b.nv; ++k) {
      const double Fx = m * J(0, k) - hy * J(5, k);
      const double Fy = m * J(1, k) + hx * J(5, k);
      const double Fn = izz * J(5, k) + hx * J(1, k) - hy * J(0, k);
      auto entry = [&](int r) { data.M(r, k) = data.M(k, r) = J(0, r) * Fx + J(1, r) * Fy + J(5, r) * Fn; };
      for (int r = b.idx_v; r <= k; ++r) entry(r);
      for (int j = b.parent; j >= 0; j = bodies[j].parent)
        for (int r = bodies[j].idx_v; r < bodies[j].idx_v + bodies[j].nv; ++r) entry(r);
    }
  }
}

}  // namespace

bool detect_xy_planar(const Model& model) {
  if (model.nbodies() == 0) return false;
  for (const Body& b : model.bodies()) {
    if (!stays_in_plane(b.placement)) return false;
    switch (b.joint_type) {
      case JointType::Fixed: break;
      case JointType::Revolute:
        if (b.axis_coordinate != 2) return false;
        break;
      case JointType::Planar:
        if (b.parent >= 0) return false;
        break;
      default: return false;
    }
  }
  return true;
}

namespace detail {

void planar_all_terms(const Model& model, Data& data, const double* q, const double* v, bool with_com) {
  forward_sweep(model, data, q, v);
  backward_sweep(model, data);
  planar_crba(model, data);
  if (with_com) com_pass(model, data);
}

}  // namespace detail

}  // namespace legstiff
