#include "legstiff/stance.hpp"

#include "legstiff/error.hpp"
#include "legstiff/kinematics.hpp"

namespace legstiff {

Vector3 default_up(const Model& model) {
  if (model.floating_base() == FloatingBase::Planar) return Vector3::UnitY();
  const double g = model.gravity().norm();
  return g > 0.0 ? Vector3(-model.gravity() / g) : Vector3(Vector3::UnitZ());
}

Vector3 unit_direction(const Model& model, const Vector3& n, const std::string& what) {
  if (!n.allFinite()) throw Error(what + " is not finite");
  const double norm = n.norm();
  if (norm < 1e-9) throw Error(what + " is zero; give a non-zero direction (it is normalised)");
  if (model.floating_base() == FloatingBase::Planar && std::abs(n.z()) > 1e-9 * norm)
    throw Error(what + " has a z component; a planar model's directions lie in the xy plane");
  return n / norm;
}

Stance::Stance(const Model& model, const std::vector<Foot>& feet) : model_tag_(model), dim_(contact_dim(model)) {
  if (feet.empty()) throw Error("stance has no feet");
  for (std::size_t i = 0; i < feet.size(); ++i) {
    const Foot& f = feet[i];
    const std::string who = "foot " + std::to_string(i) + " ('" + f.frame + "')";
    if (!model.has_frame(f.frame)) throw Error(who + ": frame '" + f.frame + "' is not in model '" + model.name() + "'");
    for (const auto& other : feet_)
      if (other.frame_name == f.frame) throw Error(who + ": frame listed twice");
    if (!f.anchor.allFinite()) throw Error(who + ": anchor is not finite");
    if (!(f.friction_coefficient >= 0.0)) throw Error(who + ": friction_coefficient must be non-negative");
    StanceFoot s;
    s.frame_name = f.frame;
    s.frame = model.frame_id(f.frame);
    s.anchor = f.anchor;
    if (dim_ == 2) s.anchor.z() = 0.0;
    s.normal = f.normal.isZero(0.0) ? default_up(model) : unit_direction(model, f.normal, who + ": normal");
    if (dim_ == 2) {
      s.tangents.col(0) = Vector3(s.normal.y(), -s.normal.x(), 0.0);
      s.tangents.col(1).setZero();
    } else {
      // Any orthonormal tangent pair; start from the world axis least aligned with the normal.
      Eigen::Index k;
      s.normal.cwiseAbs().minCoeff(&k);
      const Vector3 t1 = s.normal.cross(Vector3::Unit(k)).normalized();
      s.tangents.col(0) = t1;
      s.tangents.col(1) = s.normal.cross(t1);
    }
    s.friction_coefficient = f.friction_coefficient;
    feet_.push_back(s);
  }
}

Stance Stance::at_configuration(const Model& model, const VectorX& q, const std::vector<std::string>& frames,
                                const Vector3& normal, double friction_coefficient) {
  check_configuration(model, q);
  Data data(model);
  forward_kinematics(model, data, q);
  std::vector<Foot> feet;
  for (const auto& name : frames) {
    if (!model.has_frame(name)) throw Error("foot frame '" + name + "' is not in model '" + model.name() + "'");
    feet.push_back(Foot{name, get_frame_placement(model, data, model.frame_id(name)).p, normal, friction_coefficient});
  }
  return Stance(model, feet);
}

}  // namespace legstiff
