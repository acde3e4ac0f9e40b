#include "pinocchio_set.hpp"

#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody/joint/joint-free-flyer.hpp>
#include <pinocchio/parsers/urdf.hpp>

namespace legstiff_bench {

struct PinocchioSet::Impl {
  static constexpr const char* kFeet[4] = {"FR_foot", "FL_foot", "RR_foot", "RL_foot"};
  pinocchio::Model model;
  pinocchio::Data data;
  pinocchio::FrameIndex feet[4], ee = 0;
  pinocchio::Data::Matrix6x J6;
  Eigen::Matrix<double, 3, Eigen::Dynamic> Jf;
  Eigen::Vector3d acc = Eigen::Vector3d::Zero();
  Eigen::VectorXd zero;
};

PinocchioSet::PinocchioSet(const std::string& urdf) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  pinocchio::urdf::buildModel(urdf, pinocchio::JointModelFreeFlyer(), s.model);
  s.data = pinocchio::Data(s.model);
  for (int i = 0; i < 4; ++i) s.feet[i] = s.model.getFrameId(Impl::kFeet[i]);
  s.ee = s.model.getFrameId("gripperMover");
  s.J6 = pinocchio::Data::Matrix6x::Zero(6, s.model.nv);
  s.Jf.setZero(3, s.model.nv);
  s.zero = Eigen::VectorXd::Zero(s.model.nv);
}

PinocchioSet::~PinocchioSet() = default;

int PinocchioSet::nq() const { return impl_->model.nq; }
int PinocchioSet::nv() const { return impl_->model.nv; }
const double* PinocchioSet::sink() const { return impl_->Jf.data(); }

void PinocchioSet::run(const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
  Impl& s = *impl_;
  pinocchio::forwardKinematics(s.model, s.data, q, v, s.zero);
  pinocchio::computeJointJacobians(s.model, s.data);
  pinocchio::crba(s.model, s.data, q, pinocchio::Convention::WORLD);
  pinocchio::nonLinearEffects(s.model, s.data, q, v);
  pinocchio::updateFramePlacements(s.model, s.data);
  for (auto f : s.feet) {
    s.J6.setZero();
    pinocchio::getFrameJacobian(s.model, s.data, f, pinocchio::LOCAL_WORLD_ALIGNED, s.J6);
    s.Jf = s.J6.topRows<3>();
    s.acc += pinocchio::getFrameClassicalAcceleration(s.model, s.data, f, pinocchio::LOCAL_WORLD_ALIGNED).linear();
  }
  s.J6.setZero();
  pinocchio::getFrameJacobian(s.model, s.data, s.ee, pinocchio::LOCAL_WORLD_ALIGNED, s.J6);
  s.Jf = s.J6.topRows<3>();
}

}  // namespace legstiff_bench
