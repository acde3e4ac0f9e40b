#include "legstiff/trajectory.hpp"

#include <cmath>

#include "legstiff/configuration.hpp"
#include "legstiff/error.hpp"

namespace legstiff {

PolynomialTrajectory::PolynomialTrajectory(ModelPtr model, const VectorX& q0, const VectorX& qf, double duration,
                                           TrajectoryKind kind)
    : Reference(*require_model(model, "PolynomialTrajectory")), model_(std::move(model)), q0_(q0), qf_(qf),
      delta_(VectorX::Zero(model_->nv())), T_(duration), kind_(kind), step_(VectorX::Zero(model_->nv())) {
  check_configuration(*model_, q0, "q0");
  check_configuration(*model_, qf, "q_f");
  if (!(duration > 0.0) || !std::isfinite(duration))
    throw Error("trajectory duration must be positive and finite, got " + std::to_string(duration) + " s");
  difference(*model_, q0, qf, delta_);
}

PolynomialTrajectory::PolynomialTrajectory(const Model& model, const VectorX& q0, const VectorX& qf, double duration,
                                           TrajectoryKind kind)
    : PolynomialTrajectory(std::make_shared<const Model>(model), q0, qf, duration, kind) {}

namespace {

const Reference& require_reference(const std::shared_ptr<const Reference>& reference) {
  if (!reference) throw Error("TimeShiftedReference: the reference is null");
  return *reference;
}

}  // namespace

TimeShiftedReference::TimeShiftedReference(std::shared_ptr<const Reference> reference, double start_time)
    : Reference(require_reference(reference)),  // the wrapped reference's model: its tag and sizes, copied
      reference_(std::move(reference)), start_time_(start_time) {
  if (!std::isfinite(start_time))
    throw Error("TimeShiftedReference: start_time must be finite, got " + std::to_string(start_time) + " s");
}

ConstantReference::ConstantReference(const Model& model, const VectorX& q) : Reference(model), q_(q) {
  check_configuration(model, q, "q");
}

void PolynomialTrajectory::profile(TrajectoryKind kind, double x, double& s, double& ds, double& dds) noexcept {
  if (x <= 0.0) {
    s = ds = dds = 0.0;
    return;
  }
  if (x >= 1.0) {
    s = 1.0;
    ds = dds = 0.0;
    return;
  }
  const double x2 = x * x, x3 = x2 * x;
  if (kind == TrajectoryKind::Quartic) {
    // s = 6x^2 - 8x^3 + 3x^4: s(0) = s'(0) = 0, s(1) = 1, s'(1) = s''(1) = 0.
    s = 6.0 * x2 - 8.0 * x3 + 3.0 * x3 * x;
    ds = 12.0 * x - 24.0 * x2 + 12.0 * x3;
    dds = 12.0 - 48.0 * x + 36.0 * x2;
  } else {
    // s = 10x^3 - 15x^4 + 6x^5.
    s = 10.0 * x3 - 15.0 * x3 * x + 6.0 * x3 * x2;
    ds = 30.0 * x2 - 60.0 * x3 + 30.0 * x3 * x;
    dds = 60.0 * x - 180.0 * x2 + 120.0 * x3;
  }
}

void PolynomialTrajectory::sample(double t, VectorX& q, VectorX& v, VectorX& a) const noexcept {
  double s, ds, dds;
  profile(kind_, t / T_, s, ds, dds);
  step_ = s * delta_;
  detail::integrate_unchecked(*model_, q0_.data(), step_.data(), q.data());
  v = (ds / T_) * delta_;
  a = (dds / (T_ * T_)) * delta_;
  if (s == 1.0) q = qf_;
}

}  // namespace legstiff
