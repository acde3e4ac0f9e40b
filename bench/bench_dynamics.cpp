// Per-loop dynamics set on Unitree B1+Z1: M, h, four foot Jacobians with their dJ/dt v, and the
// end-effector Jacobian. legstiff and Pinocchio run the same set in the same process.
#include <benchmark/benchmark.h>

#include "legstiff/dynamics.hpp"
#include "legstiff/urdf.hpp"

#include "pinocchio_set.hpp"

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
  legstiff_bench::PinocchioSet set(LEGSTIFF_B1_Z1_URDF);
  const Eigen::VectorXd q = state_q(set.nq()), v = state_v(set.nv());
  for (auto _ : st) {
    set.run(q, v);
    benchmark::DoNotOptimize(set.sink());
  }
}
BENCHMARK(BM_pinocchio_per_loop_set)->Repetitions(15)->ReportAggregatesOnly(true)->MinTime(0.2);
#endif

}  // namespace

BENCHMARK_MAIN();
