#include "legstiff/plane_estimator.hpp"

#include <algorithm>
#include <cmath>

#include "legstiff/error.hpp"

namespace legstiff {

PlaneEstimator::PlaneEstimator(const Vector3& point, const Vector3& normal, double stiffness,
                               const PlaneEstimatorSettings& settings)
    : settings_(settings) {
  if (!point.allFinite() || !normal.allFinite() || !(normal.norm() > 0.0))
    throw Error("PlaneEstimator: the prior point and normal must be finite, the normal nonzero");
  if (!(stiffness > 0.0 && std::isfinite(stiffness)))
    throw Error("PlaneEstimator: the prior stiffness must be > 0 (N/m), got " + std::to_string(stiffness));
  if (!(settings.forgetting > 0.0 && settings.forgetting <= 1.0))
    throw Error("PlaneEstimator: forgetting must be in (0, 1], got " + std::to_string(settings.forgetting));
  if (!(settings.max_ratio >= 1.0) || !(settings.min_excitation >= 0.0))
    throw Error("PlaneEstimator: max_ratio must be >= 1 and min_excitation >= 0");
  if (!(settings.normal_rate >= 0.0 && settings.normal_rate <= 1.0) || !(settings.initial_covariance > 0.0) ||
      !(settings.min_force >= 0.0))
    throw Error("PlaneEstimator: normal_rate must be in [0, 1], initial_covariance > 0 and min_force >= 0");
  normal_ = normal.normalized();
  stiffness_ = prior_stiffness_ = stiffness;
  offset_ = normal_.dot(point);
  theta_ << stiffness_, stiffness_ * offset_;
  P_ = settings.initial_covariance * Eigen::Matrix2d::Identity();
}

bool PlaneEstimator::update(const Vector3& r, const Vector3& f) noexcept {
  if (!r.allFinite() || !f.allFinite()) return false;
  const double F = f.norm();
  if (!(F > settings_.min_force)) return false;
  // The normal: a low-pass of the force direction.
  normal_ = ((1.0 - settings_.normal_rate) * normal_ + settings_.normal_rate * (f / F)).normalized();
  // RLS on F = theta_1 (-n^T r) + theta_2, with this sample's force direction as n: for a frictionless plane it is
  // the true normal at once, where the low-passed one still carries the prior (a wrong prior biased k by 3x).
  const Eigen::Vector2d phi(-(f / F).dot(r), 1.0);
  const double lambda = settings_.forgetting;
  const Eigen::Vector2d Pphi = P_ * phi;
  const double denom = lambda + phi.dot(Pphi);
  const Eigen::Vector2d gain = Pphi / denom;
  theta_ += gain * (F - phi.dot(theta_));
  P_ -= gain * Pphi.transpose();
  P_ = 0.5 * (P_ + P_.transpose()).eval();
  // Forgetting inflates P in directions a steady hold does not excite; capping it stops that wind-up.
  if (P_.trace() / lambda <= 2.0 * settings_.initial_covariance) P_ /= lambda;
  depth_min_ = samples_ == 0 ? phi[0] : std::min(depth_min_, phi[0]);
  depth_max_ = samples_ == 0 ? phi[0] : std::max(depth_max_, phi[0]);
  ++samples_;
  const double k = std::clamp(theta_[0], prior_stiffness_ / settings_.max_ratio, prior_stiffness_ * settings_.max_ratio);
  if (std::isfinite(theta_[0]) && std::isfinite(theta_[1]) && theta_[0] > 0.0) {
    stiffness_ = k;
    offset_ = theta_[1] / theta_[0];
  }
  return true;
}

}  // namespace legstiff
