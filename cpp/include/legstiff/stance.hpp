// A stance: point feet held at fixed world points, each on ground with its own normal.
#pragma once

#include <string>
#include <vector>

#include "legstiff/model.hpp"

namespace legstiff {

// One foot as the user describes it.
struct Foot {
  std::string frame;                     // foot frame of the model
  Vector3 anchor = Vector3::Zero();      // fixed world contact point (m)
  Vector3 normal = Vector3::Zero();      // ground normal, world frame; zero means "up" (+z, or +y for planar)
  double friction_coefficient = 0.5;     // mu: Coulomb friction, for the simulator's slip flags (the controller's
                                         // bound is ControllerSettings::friction_ratio, zeta)
};

// A foot after validation: frame index, unit normal and the tangent basis of its ground.
struct StanceFoot {
  std::string frame_name;
  int frame = 0;
  Vector3 anchor;
  Vector3 normal;                                  // unit
  Eigen::Matrix<double, 3, 2> tangents;            // orthonormal, perpendicular to normal; planar uses col 0
  double friction_coefficient = 0.5;               // mu, as Foot's
};

class Stance {
 public:
  // Validates every foot: known frame, finite anchor, non-zero normal (normalised, in the xy plane for planar
  // models), non-negative friction coefficient. Throws Error naming the foot otherwise.
  Stance(const Model& model, const std::vector<Foot>& feet);
  // Feet anchored where their frames are at configuration q, all on ground with the same normal.
  static Stance at_configuration(const Model& model, const VectorX& q, const std::vector<std::string>& frames,
                                 const Vector3& normal = Vector3::Zero(), double friction_coefficient = 0.5);

  int size() const { return static_cast<int>(feet_.size()); }  // number of feet
  int dim() const { return dim_; }                              // 2 for planar models, 3 for spatial or fixed
  int rows() const { return dim_ * size(); }                    // rows of the contact Jacobian
  const std::vector<StanceFoot>& feet() const { return feet_; }
  const ModelTag& model_tag() const { return model_tag_; }  // the model the frames index into

 private:
  ModelTag model_tag_;
  int dim_ = 3;
  std::vector<StanceFoot> feet_;
};

// The world frame rows a contact constrains: x, y for a planar model; x, y, z otherwise.
inline int contact_dim(const Model& model) { return model.floating_base() == FloatingBase::Planar ? 2 : 3; }

// "Up" for a model: +y for planar models (the paper's convention), else the opposite of gravity.
Vector3 default_up(const Model& model);

// Checks and normalises a direction for `what`; planar models need a zero z component.
Vector3 unit_direction(const Model& model, const Vector3& n, const std::string& what);

}  // namespace legstiff
