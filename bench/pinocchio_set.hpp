// Pinocchio's per-loop dynamics set on B1+Z1, the reference every benchmark quotes its ratio against:
// forward kinematics, M (CRBA), h, four foot Jacobians with their classical accelerations, the end-effector Jacobian.
// Its Pinocchio code lives in pinocchio_set.cpp, a target of its own built with the wheel's portable flags: a
// LEGSTIFF_NATIVE benchmark then compiles only legstiff for this CPU, and no Pinocchio type crosses into its objects.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>

#ifdef LEGSTIFF_WITH_PINOCCHIO
namespace legstiff_bench {

class PinocchioSet {
 public:
  explicit PinocchioSet(const std::string& urdf);
  ~PinocchioSet();
  PinocchioSet(const PinocchioSet&) = delete;
  PinocchioSet& operator=(const PinocchioSet&) = delete;
  int nq() const;
  int nv() const;
  /// One loop's set at q (nq) and v (nv).
  void run(const Eigen::VectorXd& q, const Eigen::VectorXd& v);
  /// The last end-effector Jacobian's data, for the benchmark to keep alive.
  const double* sink() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace legstiff_bench
#endif
