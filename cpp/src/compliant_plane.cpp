#include "legstiff/compliant_plane.hpp"

#include "legstiff/error.hpp"
#include "legstiff/stance.hpp"

namespace legstiff {

CompliantPlane::CompliantPlane(const Model& model, const std::string& frame, const Vector3& point,
                               const Vector3& normal, double stiffness)
    : model_tag_(model), frame_name_(frame), point_(point), normal_(unit_direction(model, normal, "plane normal")), stiffness_(stiffness) {
  if (!model.has_frame(frame)) throw Error("plane end-effector frame '" + frame + "' is not in model '" + model.name() + "'");
  frame_ = model.frame_id(frame);
  if (!point.allFinite()) throw Error("plane point is not finite");
  if (!(stiffness >= 0.0) || !std::isfinite(stiffness))
    throw Error("plane stiffness must be finite and non-negative, got " + std::to_string(stiffness));
}

bool CompliantPlane::set_geometry(const Vector3& point, const Vector3& unit_normal, double stiffness) noexcept {
  if (!point.allFinite() || !unit_normal.allFinite() || std::abs(unit_normal.norm() - 1.0) > 1e-9 ||
      !(stiffness >= 0.0 && std::isfinite(stiffness)))
    return false;
  point_ = point;
  normal_ = unit_normal;
  stiffness_ = stiffness;
  return true;
}

}  // namespace legstiff
