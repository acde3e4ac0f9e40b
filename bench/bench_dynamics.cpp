// Per-loop dynamics set on Unitree B1+Z1: M, h, four foot Jacobians with their dJ/dt v, and the
// end-effector Jacobian. legstiff and Pinocchio run the same set in the same process.
#include <benchmark/benchmark.h>

#include "legstiff/dynamics.hpp"
#include "legstiff/urdf.hpp"

#ifdef LEGSTIFF_WITH_PINOCCHIO
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody/joint/joint-free-flyer.hpp>
#include <pinocchio/parsers/urdf.hpp>
#endif

namespace {

const char* kFeet[] = {"FR_foot", "FL_foot", "RR_foot", "RL_foot"};
const char* kEndEffector = "gripperMover";

Eigen::VectorXd state_q(int nq) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(nq);
  q[2] = 0.5;
  const Eigen::Vector4d quat = Eigen::Vector4d(0.1, -0.2, 0.05, 1.0).normalized();
  q.segment<4>(3) = quat;
  for (int k = 7; k < nq; ++k) q[k] = 0.1 * std::sin(k);
  return q;
}

Eigen::VectorXd state_v(int nv) {
  Eigen::VectorXd v(nv);
  for (int k = 0; k < nv; ++k) v[k] = 0.3 * std::cos(k);
  return v;
}

void BM_legstiff_per_loop_set(benchmark::State& st) {
  using namespace legstiff;
  const Model model = model_from_urdf(LEGSTIFF_B1_Z1_URDF, FloatingBase::Spatial);
  Data data(model);
  const VectorX q = state_q(model.nq()), v = state_v(model.nv());
  int feet[4];
  for (int i = 0; i < 4; ++i) feet[i] = model.frame_id(kFeet[i]);
  const int ee = model.frame_id(kEndEffector);
  Matrix3X Jf(3, model.nv());
  Vector3 acc = Vector3::Zero();
  for (auto _ : st) {
    compute_all_terms(model, data, q, v);
    for (int f : feet) {
      Jf = get_frame_jacobian(model, data, f).topRows<3>();
      acc += get_frame_bias_acceleration(model, data, f).head<3>();
    }
    Jf = get_frame_jacobian(model, data, ee).topRows<3>();
    benchmark::DoNotOptimize(Jf.data());
    benchmark::DoNotOptimize(acc.data());
    benchmark::DoNotOptimize(data.M.data());
    benchmark::DoNotOptimize(data.nle.data());
  }
}
BENCHMARK(BM_legstiff_per_loop_set)->Repetitions(15)->ReportAggregatesOnly(true)->MinTime(0.2);

#ifdef LEGSTIFF_WITH_PINOCCHIO
void BM_pinocchio_per_loop_set(benchmark::State& st) {
  pinocchio::Model model;
  pinocchio::urdf::buildModel(LEGSTIFF_B1_Z1_URDF, pinocchio::JointModelFreeFlyer(), model);
  pinocchio::Data data(model);
  const Eigen::VectorXd q = state_q(model.nq), v = state_v(model.nv);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model.nv);
  pinocchio::FrameIndex feet[4];
  for (int i = 0; i < 4; ++i) feet[i] = model.getFrameId(kFeet[i]);
  const auto ee = model.getFrameId(kEndEffector);
  pinocchio::Data::Matrix6x J6 = pinocchio::Data::Matrix6x::Zero(6, model.nv);
  Eigen::Matrix<double, 3, Eigen::Dynamic> Jf(3, model.nv);
  Eigen::Vector3d acc = Eigen::Vector3d::Zero();
  for (auto _ : st) {
    pinocchio::forwardKinematics(model, data, q, v, zero);
    pinocchio::computeJointJacobians(model, data);
    pinocchio::crba(model, data, q, pinocchio::Convention::WORLD);
    pinocchio::nonLinearEffects(model, data, q, v);
    pinocchio::updateFramePlacements(model, data);
    for (auto f : feet) {
      J6.setZero();
      pinocchio::getFrameJacobian(model, data, f, pinocchio::LOCAL_WORLD_ALIGNED, J6);
      Jf = J6.topRows<3>();
      acc += pinocchio::getFrameClassicalAcceleration(model, data, f, pinocchio::LOCAL_WORLD_ALIGNED).linear();
    }
    J6.setZero();
    pinocchio::getFrameJacobian(model, data, ee, pinocchio::LOCAL_WORLD_ALIGNED, J6);
    Jf = J6.topRows<3>();
    benchmark::DoNotOptimize(Jf.data());
    benchmark::DoNotOptimize(acc.data());
    benchmark::DoNotOptimize(data.M.data());
    benchmark::DoNotOptimize(data.nle.data());
  }
}
BENCHMARK(BM_pinocchio_per_loop_set)->Repetitions(15)->ReportAggregatesOnly(true)->MinTime(0.2);
#endif

}  // namespace

BENCHMARK_MAIN();
