// The paper's robot held by the per-loop controller at 200 Hz, as a real-time loop would call it:
// everything is allocated before the loop; update() is noexcept and reports through its Status.
#include <cstdio>

#include "legstiff/controller.hpp"
#include "legstiff/sample_models.hpp"
#include "legstiff/simulator.hpp"

int main() {
  using namespace legstiff;
  // One robot, shared by the controller, the simulator and the references (none holds a copy).
  const ModelPtr robot = std::make_shared<const Model>(paper_quadruped());
  const Model& model = *robot;
  const VectorX q0 = paper_quadruped_q0();
  const Stance stance = Stance::at_configuration(model, q0, {"E", "F"});
  Data data(model);
  forward_kinematics(model, data, q0);
  const Vector3 n(-0.8660254037844387, -0.5, 0.0);
  const CompliantPlane plane(model, "D", get_frame_placement(model, data, model.frame_id("D")).p, n, 1000.0);

  Controller controller(robot, stance, plane);  // the paper's defaults: kp 300, kd 120, N_L 10 N, zeta 0.2
  VectorX qf = q0;
  qf[8] += 0.05;
  controller.set_reference(std::make_shared<PolynomialTrajectory>(robot, q0, qf, 0.6));
  Simulator sim(robot, stance, plane, SimulationSettings());  // stands in for the robot
  const SimulationLog& log = sim.run(q0, VectorX::Zero(model.nv()), controller);

  int optimal = 0;
  for (int k = 0; k < log.samples; ++k) optimal += log.controller_status[k] == static_cast<int>(Status::Optimal);
  std::printf("%d/%d samples OPTIMAL, min N = %.3f N, max |tau| = %.3f N m\n", optimal, log.samples,
              log.normal_force.topRows(log.samples).minCoeff(), log.tau.topRows(log.samples).cwiseAbs().maxCoeff());
  return optimal == log.samples ? 0 : 1;
}
