// The references a controller tracks: point-to-point polynomial trajectories on the configuration space, a held
// configuration, and any reference shifted in time.
#pragma once

#include <memory>

#include "legstiff/model.hpp"

namespace legstiff {

enum class TrajectoryKind {
  Quartic,  // the paper's: rest at the start, q'(T) = q''(T) = 0 (q''(0) is free)
  Quintic,  // rest at both ends: q'(0) = q''(0) = q'(T) = q''(T) = 0
};

// A reference the controller tracks: desired (q, v, a) at time t.
class Reference {
 public:
  virtual ~Reference() = default;
  // q (nq), v and a (nv), already sized. Must not allocate or throw.
  virtual void sample(double t, VectorX& q, VectorX& v, VectorX& a) const noexcept = 0;
  const ModelTag& model_tag() const { return model_tag_; }  // the model whose coordinates it produces
  int nq() const { return nq_; }
  int nv() const { return nv_; }

 protected:
  explicit Reference(const Model& model) : model_tag_(model), nq_(model.nq()), nv_(model.nv()) {}

 private:
  ModelTag model_tag_;
  int nq_ = 0, nv_ = 0;
};

// q(t) = q0 (+) s(t/T) (q_f (-) q0), held at q_f after T and at q0 before 0. On a free-flyer base this is the
// constant-twist screw motion, so the orientation moves along the quaternion manifold.
class PolynomialTrajectory final : public Reference {
 public:
  PolynomialTrajectory(ModelPtr model, const VectorX& q0, const VectorX& qf, double duration,
                       TrajectoryKind kind = TrajectoryKind::Quartic);
  // The same on a copy of `model`; pass a ModelPtr to share one model.
  PolynomialTrajectory(const Model& model, const VectorX& q0, const VectorX& qf, double duration,
                       TrajectoryKind kind = TrajectoryKind::Quartic);
  void sample(double t, VectorX& q, VectorX& v, VectorX& a) const noexcept override;
  double duration() const { return T_; }
  TrajectoryKind kind() const { return kind_; }
  const VectorX& start() const { return q0_; }
  const VectorX& end() const { return qf_; }

  // The normalised profile s(x) and its first two derivatives in x, for x in [0, 1].
  static void profile(TrajectoryKind kind, double x, double& s, double& ds, double& dds) noexcept;

 private:
  ModelPtr model_;
  VectorX q0_, qf_, delta_;
  double T_;
  TrajectoryKind kind_;
  mutable VectorX step_;
};

// Another reference started at start_time: sample(t) is the other's sample(t - start_time). A reference handed to
// a running loop (Controller::set_reference) is sampled at the loop's clock, which is past its own t = 0; shifted
// to the loop's time of the handoff, it starts where it should instead of part-way through.
class TimeShiftedReference final : public Reference {
 public:
  // Throws Error when `reference` is null or start_time is not finite.
  TimeShiftedReference(std::shared_ptr<const Reference> reference, double start_time);
  // As safe to call from two threads as the wrapped reference's sample().
  void sample(double t, VectorX& q, VectorX& v, VectorX& a) const noexcept override {
    reference_->sample(t - start_time_, q, v, a);
  }
  double start_time() const { return start_time_; }  // s, on the clock sample() is called with
  const std::shared_ptr<const Reference>& reference() const { return reference_; }

 private:
  std::shared_ptr<const Reference> reference_;
  double start_time_;
};

// Holds one configuration, at rest.
class ConstantReference final : public Reference {
 public:
  ConstantReference(const Model& model, const VectorX& q);
  void sample(double, VectorX& q, VectorX& v, VectorX& a) const noexcept override {
    q = q_;
    v.setZero();
    a.setZero();
  }

 private:
  VectorX q_;
};

}  // namespace legstiff
