// The compliant environment: a plane of known normal and stiffness that an end-effector presses into.
#pragma once

#include <string>

#include "legstiff/model.hpp"

namespace legstiff {

class CompliantPlane {
 public:
  // `frame` is the end-effector D; `point` lies on the plane (r_D*); `normal` points out of the environment
  // toward the robot and is normalised (zero is rejected); stiffness k >= 0 (N/m).
  CompliantPlane(const Model& model, const std::string& frame, const Vector3& point, const Vector3& normal,
                 double stiffness);

  // s = n^T (r - r*): negative inside the environment (m).
  double penetration(const Vector3& r) const { return normal_.dot(r - point_); }
  // Magnitude of the force on the plane, k * (-s) inside and 0 outside (N).
  double force(const Vector3& r) const {
    const double s = penetration(r);
    return s < 0.0 ? -stiffness_ * s : 0.0;
  }

  // Moves the plane in place (an online estimate of it): point, unit normal, k >= 0. False, and unchanged, for
  // non-finite values, a normal that is not unit, or a negative k. Never allocates.
  bool set_geometry(const Vector3& point, const Vector3& unit_normal, double stiffness) noexcept;

  int frame() const { return frame_; }
  const std::string& frame_name() const { return frame_name_; }
  const Vector3& point() const { return point_; }
  const Vector3& normal() const { return normal_; }
  double stiffness() const { return stiffness_; }
  const ModelTag& model_tag() const { return model_tag_; }  // the model the frame indexes into

 private:
  ModelTag model_tag_;
  int frame_;
  std::string frame_name_;
  Vector3 point_, normal_;
  double stiffness_;
};

}  // namespace legstiff
