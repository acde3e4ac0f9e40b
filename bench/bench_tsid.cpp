// TSID's full inverse-dynamics loop against the legstiff update, on B1+Z1 with four point feet and the arm's
// end-effector task, interleaved with Pinocchio's per-loop set in one binary (built only with --with-tsid):
//   bench_tsid [--seconds S]
// TSID: computeProblemData (its dynamics, 4 ContactPoint with friction cones and force bounds, a joint-posture
// task, an end-effector SE3 task on translation, actuation bounds) + eiquadprog-fast + getActuatorForces.
// legstiff: Controller::update on the same robot, stance and torque limits (QP (26), pressing a plane).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <tsid/contacts/contact-point.hpp>
#include <tsid/formulations/inverse-dynamics-formulation-acc-force.hpp>
#include <tsid/robots/robot-wrapper.hpp>
#include <tsid/solvers/solver-HQP-base.hpp>
#include <tsid/solvers/solver-HQP-factory.hxx>
#include <tsid/tasks/task-actuation-bounds.hpp>
#include <tsid/tasks/task-joint-posture.hpp>
#include <tsid/tasks/task-se3-equality.hpp>
#include <tsid/trajectories/trajectory-base.hpp>

#include "legstiff/controller.hpp"
#include "legstiff/sample_models.hpp"
#include "legstiff/urdf.hpp"
#include "pinocchio_set.hpp"

namespace {

using Clock = std::chrono::steady_clock;
const char* kFeet[] = {"FR_foot", "FL_foot", "RR_foot", "RL_foot"};

double quantile(std::vector<double> x, double p) {
  std::sort(x.begin(), x.end());
  return x.empty() ? NAN : x[static_cast<std::size_t>(p * (x.size() - 1))];
}

template <typename F>
void time_batch(int n, std::vector<double>& us, F&& f) {
  for (int i = 0; i < n; ++i) {
    const auto t0 = Clock::now();
    f();
    us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
  }
}


}  // namespace

int main(int argc, char** argv) {
  double seconds = 6.0;
  for (int i = 1; i < argc; ++i)
    if (std::string(argv[i]) == "--seconds" && i + 1 < argc) seconds = std::atof(argv[++i]);
  const std::string urdf = LEGSTIFF_B1_Z1_URDF;

  // legstiff, the same scene as bench_controller's B1+Z1 OPTIMAL case.
  using namespace legstiff;
  const Model model = model_from_urdf(urdf, FloatingBase::Spatial);
  const VectorX q0 = b1_z1_standing_configuration(model);
  const Stance stance = Stance::at_configuration(model, q0, {kFeet[0], kFeet[1], kFeet[2], kFeet[3]});
  Data d(model);
  forward_kinematics(model, d, q0);
  const Vector3 n = Vector3(-1.0, 0.2, 0.1).normalized();
  const CompliantPlane plane(model, "gripperMover",
                             get_frame_placement(model, d, model.frame_id("gripperMover")).p + 0.01 * n, n, 1000.0);
  ControllerSettings cs;
  cs.friction_ratio = 0.5;
  Controller ctrl(model, stance, plane, cs);
  ControllerInput in(model);
  ControllerOutput out(model, stance);
  in.q = q0;
  in.q_des = q0;
  in.q_des.tail(2).array() += 0.01;
  for (int k = 0; k < model.nv(); ++k) in.v[k] = 0.01 * std::cos(k);

  // TSID on the same URDF, state and limits (Pinocchio orders the joints as legstiff does: checked below).
  tsid::robots::RobotWrapper robot(urdf, {}, pinocchio::JointModelFreeFlyer(), false);
  if (robot.nq() != model.nq() || robot.nv() != model.nv()) {
    std::fprintf(stderr, "bench_tsid: TSID's model has nq %d nv %d, legstiff's %d %d\n", robot.nq(), robot.nv(),
                 model.nq(), model.nv());
    return 1;
  }
  tsid::InverseDynamicsFormulationAccForce formulation("tsid", robot, false);
  const Eigen::VectorXd q = q0, v = in.v;
  formulation.computeProblemData(0.0, q, v);
  std::vector<std::unique_ptr<tsid::contacts::ContactPoint>> contacts;
  for (const char* f : kFeet) {
    contacts.emplace_back(new tsid::contacts::ContactPoint(std::string("contact_") + f, robot, f,
                                                           Eigen::Vector3d::UnitZ(), 0.5, 10.0, 1e3));
    contacts.back()->Kp(30.0 * Eigen::VectorXd::Ones(3));
    contacts.back()->Kd(2.0 * std::sqrt(30.0) * Eigen::VectorXd::Ones(3));
    contacts.back()->setReference(robot.framePosition(formulation.data(), robot.model().getFrameId(f)));
    contacts.back()->useLocalFrame(false);
    formulation.addRigidContact(*contacts.back(), 1e-5);
  }
  tsid::tasks::TaskJointPosture posture("posture", robot);
  posture.Kp(300.0 * Eigen::VectorXd::Ones(robot.na()));
  posture.Kd(120.0 * Eigen::VectorXd::Ones(robot.na()));
  tsid::trajectories::TrajectorySample ref(robot.na());
  ref.setValue(in.q_des.tail(robot.na()));
  ref.setDerivative(Eigen::VectorXd::Zero(robot.na()));
  ref.setSecondDerivative(Eigen::VectorXd::Zero(robot.na()));
  posture.setReference(ref);
  formulation.addMotionTask(posture, 1e-3, 1);
  tsid::tasks::TaskSE3Equality ee("ee", robot, "gripperMover");
  ee.Kp(300.0 * Eigen::VectorXd::Ones(6));
  ee.Kd(120.0 * Eigen::VectorXd::Ones(6));
  Eigen::VectorXd mask = Eigen::VectorXd::Zero(6);
  mask.head<3>().setOnes();
  ee.setMask(mask);
  ee.setReference(robot.framePosition(formulation.data(), robot.model().getFrameId("gripperMover")));
  formulation.addMotionTask(ee, 1.0, 1);
  tsid::tasks::TaskActuationBounds bounds("torque_limits", robot);
  const Eigen::VectorXd effort = model.effort_limit().tail(model.na());
  bounds.setBounds(-effort, effort);
  formulation.addActuationTask(bounds, 1.0, 0);
  std::unique_ptr<tsid::solvers::SolverHQPBase> solver(
      tsid::solvers::SolverHQPFactory::createNewSolver(tsid::solvers::SOLVER_HQP_EIQUADPROG_FAST, "solver"));
  solver->resize(formulation.nVar(), formulation.nEq(), formulation.nIn());
  Eigen::VectorXd tau_tsid;
  int tsid_status = -1;
  auto tsid_loop = [&] {
    const tsid::solvers::HQPData& data = formulation.computeProblemData(0.0, q, v);
    const tsid::solvers::HQPOutput& sol = solver->solve(data);
    tsid_status = sol.status;
    tau_tsid = formulation.getActuatorForces(sol);
  };
  tsid_loop();

  legstiff_bench::PinocchioSet pin(urdf);
  std::vector<double> us_pin, us_ls, us_tsid;
  for (auto* x : {&us_pin, &us_ls, &us_tsid}) x->reserve(1 << 20);
  const auto end = Clock::now() + std::chrono::duration<double>(seconds);
  const Status st = ctrl.update(in, out);
  while (Clock::now() < end) {
    time_batch(200, us_ls, [&] { ctrl.update(in, out); });
    time_batch(200, us_tsid, tsid_loop);
    time_batch(200, us_pin, [&] { pin.run(q, v); });
  }
  const double pin_med = quantile(us_pin, 0.5);
  std::printf("B1+Z1, interleaved in one run (us):\n%-34s %9s %9s %9s %22s\n", "loop", "median", "p99", "p999",
              "ratio_to_pinocchio_set");
  auto row = [&](const char* name, const std::vector<double>& x) {
    std::printf("%-34s %9.2f %9.2f %9.2f %22.3f\n", name, quantile(x, 0.5), quantile(x, 0.99), quantile(x, 0.999),
                quantile(x, 0.5) / pin_med);
  };
  row("Pinocchio per-loop set", us_pin);
  row(("legstiff update (" + std::string(to_string(st)) + ")").c_str(), us_ls);
  row(("TSID full loop (status " + std::to_string(tsid_status) + ")").c_str(), us_tsid);
  std::printf("legstiff / TSID median: %.3f\n", quantile(us_ls, 0.5) / quantile(us_tsid, 0.5));
  return tsid_status == 0 && st == Status::Optimal ? 0 : 1;
}
