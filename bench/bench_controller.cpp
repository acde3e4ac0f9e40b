// Full controller update (dynamics terms, projection, QP) on the paper model and on B1+Z1 with four
// stance feet and the arm pressing a plane, against the unconstrained baseline (24) in the same run.
// Reports median and p99 over many single updates.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>

#include "legstiff/controller.hpp"
#include "legstiff/sample_models.hpp"
#include "legstiff/urdf.hpp"

namespace {

using namespace legstiff;

struct Scene {
  Model model;
  VectorX q0;
  std::vector<std::string> feet;
  std::string ee;
  Vector3 normal;
  double depth;
};

Scene paper() {
  return {paper_quadruped(), paper_quadruped_q0(), {"E", "F"}, "D",
          Vector3(-std::cos(M_PI / 6), -std::sin(M_PI / 6), 0.0), 0.01};
}

Scene b1() {
  Model m = model_from_urdf(LEGSTIFF_B1_Z1_URDF, FloatingBase::Spatial);
  VectorX q = m.neutral();
  q[2] = 0.5;
  const auto names = m.joint_names();
  auto set = [&](const std::string& j, double x) {
    q[7 + std::find(names.begin(), names.end(), j) - names.begin() - 1] = x;
  };
  for (const char* leg : {"FR", "FL", "RR", "RL"}) {
    set(std::string(leg) + "_thigh_joint", 0.8);
    set(std::string(leg) + "_calf_joint", -1.5);
  }
  set("joint2", 1.2);
  set("joint3", -1.0);
  return {m, q, {"FR_foot", "FL_foot", "RR_foot", "RL_foot"}, "gripperMover", Vector3(-1.0, 0.2, 0.1).normalized(),
          0.02};
}

void run(benchmark::State& st, const Scene& sc, ControllerMode mode) {
  const Stance stance = Stance::at_configuration(sc.model, sc.q0, sc.feet);
  Data d(sc.model);
  forward_kinematics(sc.model, d, sc.q0);
  const CompliantPlane plane(sc.model, sc.ee,
                             get_frame_placement(sc.model, d, sc.model.frame_id(sc.ee)).p + sc.depth * sc.normal,
                             sc.normal, 1000.0);
  ControllerSettings s;
  s.mode = mode;
  s.friction_ratio = 0.5;
  Controller ctrl(sc.model, stance, plane, s);
  ControllerInput in(sc.model);
  ControllerOutput out(sc.model, stance);
  in.q = sc.q0;
  in.q_des = sc.q0;
  in.q_des.tail(2).array() += 0.01;
  for (int k = 0; k < sc.model.nv(); ++k) in.v[k] = 0.01 * std::cos(k);
  // Written before the loop so that page faults on first touch do not land in the timings.
  std::vector<double> times(1 << 20, 0.0);
  std::size_t n = 0;
  ctrl.update(in, out);
  for (auto _ : st) {
    const auto t0 = std::chrono::steady_clock::now();
    ctrl.update(in, out);
    const auto t1 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(out.tau.data());
    if (n < times.size()) times[n++] = std::chrono::duration<double, std::micro>(t1 - t0).count();
  }
  times.resize(n);
  std::sort(times.begin(), times.end());
  st.counters["median_us"] = times[times.size() / 2];
  st.counters["p99_us"] = times[static_cast<std::size_t>(0.99 * (times.size() - 1))];
  st.counters["status"] = static_cast<double>(out.status);
  st.counters["qp_iter"] = out.diagnostics.qp_iterations;
}

void BM_paper_update_qp(benchmark::State& st) { run(st, paper(), ControllerMode::Qp); }
void BM_paper_update_baseline(benchmark::State& st) { run(st, paper(), ControllerMode::Baseline); }
void BM_b1_z1_update_qp(benchmark::State& st) { run(st, b1(), ControllerMode::Qp); }
void BM_b1_z1_update_baseline(benchmark::State& st) { run(st, b1(), ControllerMode::Baseline); }
BENCHMARK(BM_paper_update_qp)->MinTime(0.5);
BENCHMARK(BM_paper_update_baseline)->MinTime(0.5);
BENCHMARK(BM_b1_z1_update_qp)->MinTime(0.5);
BENCHMARK(BM_b1_z1_update_baseline)->MinTime(0.5);

}  // namespace

BENCHMARK_MAIN();
