// Pinocchio's per-loop dynamics set on B1+Z1, the reference every benchmark quotes its ratio against:
// forward kinematics, M (CRBA), h, four foot Jacobians with their classical accelerations, the end-effector Jacobian.
#pragma once

#include <Eigen/Core>
#include <string>

#ifdef LEGSTIFF_WITH_PINOCCHIO
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody/joint/joint-free-flyer.hpp>
#include <pinocchio/parsers/urdf.hpp>

namespace legstiff_bench {

class PinocchioSet {
 public:
  explicit PinocchioSet(const std::string& urdf) {
    pinocchio::urdf::buildModel(urdf, pinocchio::JointModelFreeFlyer(), model_);
    data_ = pinocchio::Data(model_);
    for (int i = 0; i < 4; ++i) feet_[i] = model_.getFrameId(kFeet[i]);
    ee_ = model_.getFrameId("gripperMover");
    J6_ = pinocchio::Data::Matrix6x::Zero(6, model_.nv);
    Jf_.setZero(3, model_.nv);
    zero_ = Eigen::VectorXd::Zero(model_.nv);
  }
  int nq() const { return model_.nq; }
  int nv() const { return model_.nv; }

  void run(const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
    pinocchio::forwardKinematics(model_, data_, q, v, zero_);
    pinocchio::computeJointJacobians(model_, data_);
    pinocchio::crba(model_, data_, q, pinocchio::Convention::WORLD);
    pinocchio::nonLinearEffects(model_, data_, q, v);
    pinocchio::updateFramePlacements(model_, data_);
    for (auto f : feet_) {
      J6_.setZero();
      pinocchio::getFrameJacobian(model_, data_, f, pinocchio::LOCAL_WORLD_ALIGNED, J6_);
      Jf_ = J6_.topRows<3>();
      acc_ += pinocchio::getFrameClassicalAcceleration(model_, data_, f, pinocchio::LOCAL_WORLD_ALIGNED).linear();
    }
    J6_.setZero();
    pinocchio::getFrameJacobian(model_, data_, ee_, pinocchio::LOCAL_WORLD_ALIGNED, J6_);
    Jf_ = J6_.topRows<3>();
  }
  const double* sink() const { return Jf_.data(); }

 private:
  static constexpr const char* kFeet[4] = {"FR_foot", "FL_foot", "RR_foot", "RL_foot"};
  pinocchio::Model model_;
  pinocchio::Data data_;
  pinocchio::FrameIndex feet_[4], ee_ = 0;
  pinocchio::Data::Matrix6x J6_;
  Eigen::Matrix<double, 3, Eigen::Dynamic> Jf_;
  Eigen::Vector3d acc_ = Eigen::Vector3d::Zero();
  Eigen::VectorXd zero_;
};

}  // namespace legstiff_bench
#endif
