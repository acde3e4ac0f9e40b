// The paper's 2 s scenario simulated in C++ (RK4, 1 ms step, 200 Hz control) under a plain
// PD-plus-gravity controller. Reports wall time per run and RK4 steps per second.
#include <benchmark/benchmark.h>

#include <Eigen/SVD>

#include "legstiff/dynamics.hpp"
#include "legstiff/sample_models.hpp"
#include "legstiff/simulator.hpp"

namespace {

using namespace legstiff;

// Joint PD about q_hold plus the torques that hold q_hold statically (least squares on C^T B tau = C^T h_k).
class PDGravity : public TorqueController {
 public:
  PDGravity(const Model& m, const VectorX& q_hold, const VectorX& tau_hold, double kp, double kd)
      : m_(m), q_(q_hold), tau0_(tau_hold), kp_(kp), kd_(kd) {}
  Status compute(double, const VectorX& q, const VectorX& v, VectorX& tau) noexcept override {
    const int na = m_.na();
    tau = tau0_ + kp_ * (q_.tail(na) - q.tail(na)) - kd_ * v.tail(na);
    return Status::Optimal;
  }

 private:
  const Model& m_;
  VectorX q_, tau0_;
  double kp_, kd_;
};

VectorX holding_torque(const Model& m, const Stance& st, const CompliantPlane& pl, const VectorX& q) {
  Data d(m);
  ContactData cd(m, st);
  compute_all_terms(m, d, q, VectorX::Zero(m.nv()));
  compute_constraint_terms(m, d, st, &pl, cd);
  Eigen::JacobiSVD<MatrixX> svd(cd.A, Eigen::ComputeFullV);
  const MatrixX C = svd.matrixV().rightCols(m.nv() - cd.A.rows());
  const MatrixX CB = C.transpose().rightCols(m.na());
  return CB.completeOrthogonalDecomposition().solve(C.transpose() * cd.bias_with_plane);
}

void BM_paper_2s_simulation(benchmark::State& st) {
  const Model model = paper_quadruped();
  const VectorX q0 = paper_quadruped_q0();
  const Stance stance = Stance::at_configuration(model, q0, {"E", "F"});
  Data d(model);
  forward_kinematics(model, d, q0);
  const Vector3 D0 = get_frame_placement(model, d, model.frame_id("D")).p;
  const CompliantPlane plane(model, "D", D0, Vector3(-std::cos(M_PI / 6), -std::sin(M_PI / 6), 0.0), 1000.0);
  PDGravity ctrl(model, q0, holding_torque(model, stance, plane, q0), 20.0, 0.5);
  Simulator sim(model, stance, plane, SimulationSettings());
  long steps = 0;
  for (auto _ : st) {
    const SimulationLog& log = sim.run(q0, VectorX::Zero(model.nv()), ctrl);
    steps += log.steps;
    benchmark::DoNotOptimize(log.q.data());
  }
  st.counters["rk4_steps_per_s"] = benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
  st.counters["steps_per_run"] = static_cast<double>(sim.log().steps);
}
BENCHMARK(BM_paper_2s_simulation)->Unit(benchmark::kMillisecond)->Repetitions(7)->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
