#include "legstiff/model.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <Eigen/Eigenvalues>

#include "legstiff/error.hpp"
#include "legstiff/planar_dynamics.hpp"

namespace legstiff {

const char* to_string(JointType t) {
  switch (t) {
    case JointType::Fixed: return "fixed";
    case JointType::Revolute: return "revolute";
    case JointType::Prismatic: return "prismatic";
    case JointType::Continuous: return "continuous";
    case JointType::Planar: return "planar";
    case JointType::FreeFlyer: return "free-flyer";
  }
  return "unknown";
}

int Model::frame_id(const std::string& name) const {
  for (std::size_t i = 0; i < frames_.size(); ++i)
    if (frames_[i].name == name) return static_cast<int>(i);
  throw Error("unknown frame '" + name + "' in model '" + name_ + "'");
}

bool Model::has_frame(const std::string& name) const {
  for (const auto& f : frames_)
    if (f.name == name) return true;
  return false;
}

std::vector<std::string> Model::frame_names() const {
  std::vector<std::string> out;
  for (const auto& f : frames_) out.push_back(f.name);
  return out;
}

std::vector<std::string> Model::joint_names() const {
  std::vector<std::string> out;
  for (const auto& b : bodies_)
    if (b.nv > 0) out.push_back(b.joint_name);
  return out;
}

std::vector<std::string> Model::actuated_joint_names() const {
  std::vector<std::string> out;
  for (std::size_t i = 1; i < bodies_.size(); ++i) out.push_back(bodies_[i].joint_name);
  return out;
}

VectorX Model::neutral() const {
  VectorX q = VectorX::Zero(nq_);
  if (floating_base_ == FloatingBase::Spatial) q[6] = 1.0;
  // Joints whose range excludes zero start at the middle of their range.
  for (std::size_t i = 1; i < bodies_.size(); ++i) {
    const int k = bodies_[i].idx_q;
    if (bodies_[i].joint_type == JointType::Continuous) q[k] = 1.0;
    else if (lower_[k] > 0.0 || upper_[k] < 0.0) q[k] = 0.5 * (lower_[k] + upper_[k]);
  }
  return q;
}

namespace {

// Every body's inertia, the root's and a fixed body's included: finite, mass >= 0, a symmetric positive
// semi-definite rotational part. A fixed body's is merged into its host's, so only the sum has to be definite
// (B1's 1 ug `base` link is fine there; MuJoCo, which keeps it as a body, would reject it).
void check_inertia(const Inertia& I, const std::string& body) {
  if (!std::isfinite(I.mass) || !(I.mass >= 0.0))
    throw Error("body '" + body + "': mass must be finite and non-negative, got " + std::to_string(I.mass));
  if (!I.com.allFinite() || !I.rotational.allFinite())
    throw Error("body '" + body + "': centre of mass and rotational inertia must be finite");
  const double scale = std::max(1.0, I.rotational.norm());
  if ((I.rotational - I.rotational.transpose()).norm() > 1e-9 * scale)
    throw Error("body '" + body + "': rotational inertia is not symmetric");
  if (Eigen::SelfAdjointEigenSolver<Matrix3>(I.rotational).eigenvalues().minCoeff() < -1e-12 * scale)
    throw Error("body '" + body + "': rotational inertia is not positive semi-definite");
}

}  // namespace

ModelBuilder::ModelBuilder(const std::string& model_name, FloatingBase base,
                           const std::string& root_body, const Inertia& root_inertia) {
  check_inertia(root_inertia, root_body);
  model_.name_ = model_name;
  model_.floating_base_ = base;
  Body b;
  b.name = root_body;
  b.joint_name = "root_joint";
  b.parent = -1;
  b.inertia = root_inertia;
  switch (base) {
    case FloatingBase::Fixed: b.joint_type = JointType::Fixed; b.nq = 0; b.nv = 0; break;
    case FloatingBase::Planar: b.joint_type = JointType::Planar; b.nq = 3; b.nv = 3; break;
    case FloatingBase::Spatial: b.joint_type = JointType::FreeFlyer; b.nq = 7; b.nv = 6; break;
  }
  model_.nq_ = b.nq;
  model_.nv_ = b.nv;
  model_.bodies_.push_back(b);
  model_.frames_.push_back(Frame{root_body, 0, SE3::Identity()});
  const double inf = std::numeric_limits<double>::infinity();
  model_.lower_ = VectorX::Constant(b.nq, -inf);
  model_.upper_ = VectorX::Constant(b.nq, inf);
  model_.velocity_limit_ = VectorX::Constant(b.nv, inf);
  model_.effort_limit_ = VectorX::Constant(b.nv, inf);
}

const Frame& ModelBuilder::find_parent(const std::string& parent, const char* what) const {
  for (const auto& f : model_.frames_)
    if (f.name == parent) return f;
  throw Error(std::string(what) + ": parent '" + parent + "' is neither a body nor a frame");
}

static void check_unique_frame(const Model& m, const std::string& name) {
  if (name.empty()) throw Error("frame or body name must not be empty");
  if (m.has_frame(name)) throw Error("duplicate frame or body name '" + name + "'");
}

int ModelBuilder::add_joint(const std::string& joint_name, JointType type, const std::string& parent,
                            const SE3& placement, const Vector3& axis, const std::string& body_name,
                            const Inertia& inertia, const JointLimits& limits) {
  if (type != JointType::Revolute && type != JointType::Prismatic && type != JointType::Continuous)
    throw Error("joint '" + joint_name + "': only revolute, continuous and prismatic joints can be added below the "
                "root, got " + to_string(type));
  if (type == JointType::Continuous && (std::isfinite(limits.lower) || std::isfinite(limits.upper)))
    throw Error("joint '" + joint_name + "': a continuous joint has no position limits, got [" +
                std::to_string(limits.lower) + ", " + std::to_string(limits.upper) + "]");
  const Frame& pf = find_parent(parent, ("joint '" + joint_name + "'").c_str());
  check_unique_frame(model_, body_name);
  for (const auto& b : model_.bodies_)
    if (b.joint_name == joint_name) throw Error("duplicate joint name '" + joint_name + "'");
  const double n = axis.norm();
  if (!(n > 1e-12) || !axis.allFinite())
    throw Error("joint '" + joint_name + "': axis must be a non-zero finite vector");
  if (limits.lower > limits.upper)
    throw Error("joint '" + joint_name + "': position limit lower " + std::to_string(limits.lower) +
                " > upper " + std::to_string(limits.upper));
  if (limits.velocity < 0.0 || limits.effort < 0.0)
    throw Error("joint '" + joint_name + "': velocity and effort limits must be non-negative");
  check_inertia(inertia, body_name);

  Body b;
  b.name = body_name;
  b.joint_name = joint_name;
  b.parent = pf.body;
  b.joint_type = type;
  b.axis = axis / n;
  b.axis_coordinate = -1;
  for (int k = 0; k < 3; ++k)
    if (std::abs(b.axis[k]) == 1.0 && b.axis[(k + 1) % 3] == 0.0 && b.axis[(k + 2) % 3] == 0.0) b.axis_coordinate = k;
  b.placement = pf.placement * placement;
  b.inertia = inertia;
  b.idx_q = model_.nq_;
  b.idx_v = model_.nv_;
  b.nq = type == JointType::Continuous ? 2 : 1;
  b.nv = 1;
  model_.nq_ += b.nq;
  model_.nv_ += 1;
  model_.bodies_.push_back(b);
  const int id = static_cast<int>(model_.bodies_.size()) - 1;
  model_.frames_.push_back(Frame{body_name, id, SE3::Identity()});

  auto grow = [](VectorX& v, double x) {
    v.conservativeResize(v.size() + 1);
    v[v.size() - 1] = x;
  };
  for (int k = 0; k < b.nq; ++k) {
    grow(model_.lower_, limits.lower);
    grow(model_.upper_, limits.upper);
  }
  grow(model_.velocity_limit_, limits.velocity);
  grow(model_.effort_limit_, limits.effort);
  return id;
}

void ModelBuilder::add_fixed_body(const std::string& parent, const SE3& placement,
                                  const std::string& body_name, const Inertia& inertia) {
  const Frame pf = find_parent(parent, ("fixed body '" + body_name + "'").c_str());
  check_unique_frame(model_, body_name);
  check_inertia(inertia, body_name);
  const SE3 M = pf.placement * placement;
  Body& host = model_.bodies_[pf.body];
  host.inertia = host.inertia + inertia.transformed(M);
  model_.frames_.push_back(Frame{body_name, pf.body, M});
}

void ModelBuilder::add_frame(const std::string& name, const std::string& parent, const SE3& placement) {
  const Frame pf = find_parent(parent, ("frame '" + name + "'").c_str());
  check_unique_frame(model_, name);
  model_.frames_.push_back(Frame{name, pf.body, pf.placement * placement});
}

void ModelBuilder::set_gravity(const Vector3& g) {
  if (!g.allFinite()) throw Error("gravity must be finite");
  model_.gravity_ = g;
}

namespace {

// FNV-1a over the bytes of everything that defines the model.
class Hasher {
 public:
  void bytes(const void* p, std::size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) h_ = (h_ ^ c[i]) * 1099511628211ull;
  }
  void text(const std::string& s) { bytes(s.data(), s.size()), integer(static_cast<long>(s.size())); }
  void integer(long x) { bytes(&x, sizeof x); }
  void real(double x) { bytes(&x, sizeof x); }
  template <typename Derived>
  void matrix(const Eigen::MatrixBase<Derived>& m) {
    for (Eigen::Index i = 0; i < m.size(); ++i) real(m.derived().data()[i]);
  }
  void se3(const SE3& x) { matrix(x.R), matrix(x.p); }
  std::uint64_t value() const { return h_; }

 private:
  std::uint64_t h_ = 14695981039346656037ull;
};

std::uint64_t model_signature(const Model& m) {
  Hasher h;
  h.text(m.name());
  h.integer(static_cast<long>(m.floating_base()));
  h.integer(m.nq()), h.integer(m.nv());
  h.matrix(m.gravity());
  for (const Body& b : m.bodies()) {
    h.text(b.name), h.text(b.joint_name), h.integer(b.parent), h.integer(static_cast<long>(b.joint_type));
    h.matrix(b.axis), h.se3(b.placement);
    h.real(b.inertia.mass), h.matrix(b.inertia.com), h.matrix(b.inertia.rotational);
  }
  for (const Frame& f : m.frames()) h.text(f.name), h.integer(f.body), h.se3(f.placement);
  h.matrix(m.lower_position_limit()), h.matrix(m.upper_position_limit());
  h.matrix(m.velocity_limit()), h.matrix(m.effort_limit());
  return h.value();
}

}  // namespace

ModelTag::ModelTag(const Model& model) : name(model.name()), signature(model.signature()) {}

void check_same_model(const Model& model, const ModelTag& tag, const std::string& what) {
  if (tag.signature == model.signature() && tag.name == model.name()) return;
  const bool same_name = tag.name == model.name();
  throw Error(what + " was built for model '" + tag.name + "'" +
              (same_name ? " (a different tree of the same name)" : "") + ", not for model '" + model.name() +
              "'");
}

const ModelPtr& require_model(const ModelPtr& model, const char* who) {
  if (!model) throw Error(std::string(who) + ": the model is null");
  return model;
}

Vector3 principal_moments(const Matrix3& rotational) {
  return Eigen::SelfAdjointEigenSolver<Matrix3>(rotational).eigenvalues();
}

bool breaks_triangle_inequality(const Vector3& moments) {
  return moments[0] + moments[1] < moments[2] - 1e-9 * moments[2] - 1e-12;  // 1e-12 kg m^2: round-off
}

Model ModelBuilder::build() const {
  Model m = model_;
  const int nb = m.nbodies();
  // Subtree mass and rotational inertia tell whether each joint moves something.
  std::vector<double> sub_mass(nb, 0.0), sub_rot(nb, 0.0);
  for (int i = nb - 1; i >= 0; --i) {
    sub_mass[i] += m.bodies_[i].inertia.mass;
    sub_rot[i] += m.bodies_[i].inertia.rotational.norm();
    const int p = m.bodies_[i].parent;
    if (p >= 0) {
      sub_mass[p] += sub_mass[i];
      sub_rot[p] += sub_rot[i];
    }
  }
  for (int i = 0; i < nb; ++i) {
    const Body& b = m.bodies_[i];
    if (b.nv == 0) continue;
    if (!moves_inertia(b.joint_type, sub_mass[i], sub_rot[i]))
      throw Error("body '" + b.name + "' and everything below it have no inertia, so joint '" + b.joint_name +
                  "' would have a singular mass matrix; give the link an <inertial>");
  }
  // On each body as merged, which is what the dynamics and MuJoCo see: no rigid body has a principal moment above
  // the sum of the other two. The dynamics stay defined, so it is a note; MuJoCo rejects such a body.
  for (const Body& b : m.bodies_) {
    const Vector3 moments = principal_moments(b.inertia.rotational);
    if (!breaks_triangle_inequality(moments)) continue;
    char buf[160];
    std::snprintf(buf, sizeof buf, "principal moments %.4g, %.4g, %.4g kg m^2 break the triangle inequality",
                  moments[0], moments[1], moments[2]);
    m.notes_.push_back("body '" + b.name + "' (its fixed links merged): " + buf +
                       "; no rigid body has them, and MuJoCo rejects the body");
  }
  if (m.floating_base_ == FloatingBase::Spatial && m.bodies_[0].inertia.rotational.norm() == 0.0 &&
      sub_rot[0] == 0.0)
    throw Error("a spatial floating base needs rotational inertia somewhere in the tree");
  m.unit_norm_blocks_.clear();
  for (int i = 0; i < nb; ++i) {
    const Body& b = m.bodies_[i];
    if (b.joint_type == JointType::FreeFlyer)
      m.unit_norm_blocks_.push_back({b.idx_q + 3, 4, i, UnitNormKind::Quaternion});
    if (b.joint_type == JointType::Continuous) m.unit_norm_blocks_.push_back({b.idx_q, 2, i, UnitNormKind::CosSin});
  }
  m.total_mass_ = sub_mass[0];
  m.xy_planar_ = detect_xy_planar(m);
  m.signature_ = model_signature(m);
  return m;
}

}  // namespace legstiff
