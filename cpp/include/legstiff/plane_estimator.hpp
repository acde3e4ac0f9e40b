// Online estimate of an unknown compliant environment from the measured contact force and the end-effector
// position: the normal from the force's direction (a frictionless plane pushes along its normal), and the stiffness
// k with the plane's offset by recursive least squares on the force magnitude against the position along that
// normal, F = k (d - n^T r_D), that is F = theta_1 (-n^T r_D) + theta_2 with theta = [k, k d].
#pragma once

#include <Eigen/Core>

#include "legstiff/spatial.hpp"

namespace legstiff {

struct PlaneEstimatorSettings {
  double forgetting = 0.999;      // RLS forgetting factor per sample, in (0, 1]
  double min_force = 0.5;         // N: samples with a smaller force are not used (no contact, noise)
  double normal_rate = 0.05;      // fraction by which each used sample moves the normal toward the force direction
  double initial_covariance = 1e6;  // RLS prior covariance of theta (large: the prior k counts little)
  int min_samples = 200;          // samples before the estimate is reported as ready
  double min_excitation = 1e-3;   // m: range of positions along the normal seen before it is ready; a hold at one
                                  // depth cannot separate k from the plane's offset
  double max_ratio = 10.0;        // the stiffness estimate stays within [k0 / max_ratio, k0 max_ratio] of the prior
};

class PlaneEstimator {
 public:
  // Starts from a prior plane (the scenario's): point on it, outward normal, stiffness (N/m).
  PlaneEstimator(const Vector3& point, const Vector3& normal, double stiffness,
                 const PlaneEstimatorSettings& settings = PlaneEstimatorSettings());

  // One sample: the end-effector position (m, world) and the force the plane exerts on it (N, world).
  // Returns true when the sample was used. Never throws; non-finite input is ignored.
  bool update(const Vector3& end_effector, const Vector3& force) noexcept;

  bool ready() const {
    return samples_ >= settings_.min_samples && depth_max_ - depth_min_ >= settings_.min_excitation;
  }
  int samples() const { return samples_; }
  const Vector3& normal() const { return normal_; }
  double stiffness() const { return stiffness_; }
  // A point on the estimated plane (its rest position, where the force is zero).
  Vector3 point() const { return offset_ * normal_; }

 private:
  PlaneEstimatorSettings settings_;
  Vector3 normal_;
  double stiffness_, offset_;  // k and d, the plane {r : n^T r = d}
  double prior_stiffness_;
  double depth_min_ = 0.0, depth_max_ = 0.0;  // range of -n^T r over the samples used
  Eigen::Vector2d theta_;
  Eigen::Matrix2d P_;
  int samples_ = 0;
};

}  // namespace legstiff
