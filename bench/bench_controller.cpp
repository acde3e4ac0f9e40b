// The controller update on every status path, measured interleaved with Pinocchio's per-loop dynamics set on
// B1+Z1 in the same binary and run, so that the ratios hold on a noisy shared machine:
//   bench_controller [--seconds S]
// Each round times a batch of single updates of one case, then a batch of Pinocchio sets; rounds alternate over
// all cases until the time is spent. It prints, per case, the status reached, median, p99 and p99.9 (us), and
// ratio_to_pinocchio_set: the median over rounds of (the case's batch median / the Pinocchio batch median right
// after it), so that a slow spell of a shared machine scales both sides of a ratio; and per path the ratio to the
// OPTIMAL median, taken the same way.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "legstiff/controller.hpp"
#include "legstiff/sample_models.hpp"
#include "legstiff/urdf.hpp"
#include "pinocchio_set.hpp"

namespace {

using namespace legstiff;
using Clock = std::chrono::steady_clock;

struct Robot {
  Model model;
  VectorX q0;
  std::vector<std::string> feet;
  std::string ee;
  Vector3 normal;
};

Robot paper() {
  return {paper_quadruped(), paper_quadruped_q0(), {"E", "F"}, "D", Vector3(-std::cos(M_PI / 6), -std::sin(M_PI / 6), 0.0)};
}

Robot b1() {
  Model m = model_from_urdf(LEGSTIFF_B1_Z1_URDF, FloatingBase::Spatial);
  const VectorX q = b1_z1_standing_configuration(m);
  return {m, q, {"FR_foot", "FL_foot", "RR_foot", "RL_foot"}, "gripperMover", Vector3(-1.0, 0.2, 0.1).normalized()};
}

// Relaxed asks more acceleration than the torque limits give, which the torque-box certificate catches before any
// solver runs; RelaxedContacts asks every foot for 1.2x its share of the weight, which only the last tick's
// multipliers certify (the input repeats, so every tick after the first). RelaxedBySolvers is the same without
// that certificate: what the first such tick costs (the least-effort candidate, then the reduced QP, fail
// before the relaxed QP answers). Sweep moves the arm's desired acceleration in and out of the torque limits, one
// step per call over a cycle of kSweepTicks, so that the active sets change along the run as a real loop's do.
// EdgeOptimal and EdgeRelaxed are a loop at the edge of the feasible set: the actuated joints' desired acceleration
// toggles each call between 0 and the least power of two that only the contact rows refuse, and only one kind of
// call is timed, the OPTIMAL one right after a RELAXED one or the RELAXED one right after an OPTIMAL one.
enum class Path { Optimal, Relaxed, RelaxedContacts, RelaxedBySolvers, Failed, Baseline, Sweep, EdgeOptimal,
                  EdgeRelaxed };
constexpr int kSweepTicks = 2000;
const char* path_name(Path p) {
  switch (p) {
    case Path::Optimal: return "OPTIMAL";
    case Path::Relaxed: return "RELAXED";
    case Path::RelaxedContacts: return "RELAXED-feet";
    case Path::RelaxedBySolvers: return "RELAXED-feet-solve";
    case Path::Failed: return "FAILED";
    case Path::Baseline: return "BASELINE";
    case Path::Sweep: return "SWEEP";
    case Path::EdgeOptimal: return "EDGE-OPTIMAL";
    case Path::EdgeRelaxed: return "EDGE-RELAXED";
  }
  return "?";
}

// One controller and input that land on one status path.
struct Case {
  std::string robot;
  Path path;
  bool warm;  // the QPs' warm start; the input repeats, so a warm case is answered warm on every call
  std::unique_ptr<Stance> stance;
  std::unique_ptr<Controller> ctrl;
  std::unique_ptr<ControllerInput> in;
  std::unique_ptr<ControllerOutput> out;
  std::vector<double> us;
  std::vector<double> batch_medians, pin_ratios;  // per round: this case's median, and its ratio to Pinocchio's
  Status status = Status::Failed;
  MatrixX sweep_v, sweep_a;  // Sweep: per call k, v and a_des (nv x kSweepTicks), copied in before the update
  long calls = 0, cold_solves = 0;  // Sweep: updates, and those that ran the cold solver (qp_iterations > 0)
  VectorX timed_a, other_a;         // Edge cases: a_des of the timed call, and of the untimed one before it
};

bool is_edge(Path p) { return p == Path::EdgeOptimal || p == Path::EdgeRelaxed; }

Case make_case(const std::string& name, const Robot& r, Path path, bool warm = true) {
  Case c{name, path, warm, nullptr, nullptr, nullptr, nullptr, {}, {}, {}, Status::Failed, {}, {}, 0, 0, {}, {}};
  c.stance = std::make_unique<Stance>(Stance::at_configuration(r.model, r.q0, r.feet));
  Data d(r.model);
  forward_kinematics(r.model, d, r.q0);
  const CompliantPlane plane(r.model, r.ee, get_frame_placement(r.model, d, r.model.frame_id(r.ee)).p + 0.01 * r.normal,
                             r.normal, 1000.0);
  ControllerSettings s;
  s.friction_ratio = r.model.name() == "paper_quadruped" ? 0.2 : 0.5;
  if (path == Path::Baseline) s.mode = ControllerMode::Baseline;
  s.warm_start = warm;
  if (path == Path::RelaxedContacts || path == Path::RelaxedBySolvers)
    s.min_normal_force = 1.2 * r.model.total_mass() * 9.81 / c.stance->size();
  s.reuse_certificate = path != Path::RelaxedBySolvers;
  if (path == Path::Failed) {
    // No torque within +-1e-3 gives every foot 1 kN: the relaxed QP is infeasible too.
    s.min_normal_force = 1000.0;
    s.tau_min = VectorX::Constant(r.model.na(), -1e-3);
    s.tau_max = VectorX::Constant(r.model.na(), 1e-3);
  }
  c.ctrl = std::make_unique<Controller>(r.model, *c.stance, plane, s);
  c.in = std::make_unique<ControllerInput>(r.model);
  c.out = std::make_unique<ControllerOutput>(r.model, *c.stance);
  c.in->q = r.q0;
  c.in->q_des = r.q0;
  c.in->q_des.tail(2).array() += 0.01;
  for (int k = 0; k < r.model.nv(); ++k) c.in->v[k] = 0.01 * std::cos(k);
  if (path == Path::Relaxed) c.in->a_des.tail(r.model.na()).setConstant(1e3);  // beyond what the limits allow
  if (path == Path::Sweep) {
    const int nv = r.model.nv(), np = r.model.root_nv();
    c.sweep_v.setZero(nv, kSweepTicks);
    c.sweep_a.setZero(nv, kSweepTicks);
    for (int k = 0; k < kSweepTicks; ++k) {
      const double phase = 2.0 * M_PI * k / kSweepTicks;
      for (int j = 0; j < nv; ++j) c.sweep_v(j, k) = 0.02 * std::cos(j + 3.0 * phase);
      for (int j = 0; j < r.model.na(); ++j)  // 0 to 200 rad/s^2: OPTIMAL, then past the limits, and back
        c.sweep_a(np + j, k) = 200.0 * (0.5 - 0.5 * std::cos(phase)) * std::cos(1.7 * j + 0.5 * phase);
    }
  }
  if (is_edge(path)) {
    VectorX refused = VectorX::Zero(r.model.nv());
    for (double a = 1.0; a < 1e4; a *= 2.0) {
      c.in->a_des.tail(r.model.na()).setConstant(a);
      Controller probe(r.model, *c.stance, plane, s);
      if (probe.update(*c.in, *c.out) == Status::Relaxed && !c.out->diagnostics.certified_infeasible) {
        refused = c.in->a_des;
        break;
      }
    }
    const VectorX none = VectorX::Zero(r.model.nv());
    c.timed_a = path == Path::EdgeRelaxed ? refused : none;
    c.other_a = path == Path::EdgeRelaxed ? none : refused;
    c.in->a_des = c.other_a;
    c.ctrl->update(*c.in, *c.out);
    c.in->a_des = c.timed_a;
  }
  c.status = c.ctrl->update(*c.in, *c.out);
  c.us.reserve(1 << 21);
  return c;
}

double quantile(std::vector<double> x, double p) {
  if (x.empty()) return NAN;
  std::sort(x.begin(), x.end());
  return x[static_cast<std::size_t>(p * (x.size() - 1))];
}

template <typename F>
void time_batch(int n, std::vector<double>& us, F&& f) {
  for (int i = 0; i < n; ++i) {
    const auto t0 = Clock::now();
    f();
    const auto t1 = Clock::now();
    us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
  }
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 6.0;
  for (int i = 1; i < argc; ++i)
    if (std::string(argv[i]) == "--seconds" && i + 1 < argc) seconds = std::atof(argv[++i]);
  const Robot rp = paper(), rb = b1();
  std::vector<Case> cases;
  for (const auto& [name, robot] : {std::pair<std::string, const Robot*>{"paper", &rp}, {"b1_z1", &rb}})
  {
    for (Path p : {Path::Optimal, Path::Relaxed, Path::RelaxedContacts, Path::RelaxedBySolvers, Path::Failed,
                   Path::Baseline, Path::EdgeOptimal, Path::EdgeRelaxed})
      cases.push_back(make_case(name, *robot, p));
    cases.push_back(make_case(name, *robot, Path::Sweep));
    // The same paths cold: what a tick costs when the last tick's active set is not this one's.
    for (Path p : {Path::Optimal, Path::Relaxed, Path::RelaxedContacts, Path::RelaxedBySolvers, Path::Failed,
                   Path::Sweep})
      cases.push_back(make_case(name, *robot, p, false));
  }

  std::vector<double> pin_us;
  pin_us.reserve(1 << 21);
#ifdef LEGSTIFF_WITH_PINOCCHIO
  legstiff_bench::PinocchioSet pin(LEGSTIFF_B1_Z1_URDF);
  const auto first_b1 = std::find_if(cases.begin(), cases.end(), [](const Case& c) { return c.robot == "b1_z1"; });
  const Eigen::VectorXd pq = rb.q0, pv = first_b1->in->v;  // the B1+Z1 cases' state
  auto pin_batch = [&](int n) { time_batch(n, pin_us, [&] { pin.run(pq, pv); }); };
#else
  auto pin_batch = [&](int) {};
#endif
  const int batch = 200;
  const auto end = Clock::now() + std::chrono::duration<double>(seconds);
  for (Case& c : cases) c.ctrl->update(*c.in, *c.out);  // warm
  std::vector<double> round;
  round.reserve(batch);
  auto tail_median = [&](const std::vector<double>& all) {
    round.assign(all.end() - batch, all.end());
    return quantile(round, 0.5);
  };
  while (Clock::now() < end) {
    for (Case& c : cases) {
      if (c.path == Path::Sweep) {
        time_batch(batch, c.us, [&] {
          const Eigen::Index k = c.calls++ % kSweepTicks;
          c.in->v = c.sweep_v.col(k);  // about 50 doubles: noise against an update
          c.in->a_des = c.sweep_a.col(k);
          c.ctrl->update(*c.in, *c.out);
          c.cold_solves += c.out->diagnostics.qp_iterations > 0;
        });
      } else if (is_edge(c.path)) {
        for (int i = 0; i < batch; ++i) {
          c.in->a_des = c.other_a;
          c.ctrl->update(*c.in, *c.out);
          c.in->a_des = c.timed_a;
          time_batch(1, c.us, [&] { c.ctrl->update(*c.in, *c.out); });
        }
      } else {
        time_batch(batch, c.us, [&] { c.ctrl->update(*c.in, *c.out); });
      }
      c.batch_medians.push_back(tail_median(c.us));
      pin_batch(batch);
      if (!pin_us.empty()) c.pin_ratios.push_back(c.batch_medians.back() / tail_median(pin_us));
    }
  }
  const double pin_median = quantile(pin_us, 0.5);
  std::printf("Pinocchio per-loop set (B1+Z1): median %.2f us, p99 %.2f us, p99.9 %.2f us over %zu calls\n\n",
              pin_median, quantile(pin_us, 0.99), quantile(pin_us, 0.999), pin_us.size());
  std::printf("%-7s %-24s %-14s %9s %9s %9s %10s %24s %17s\n", "robot", "path", "status", "median_us", "p99_us",
              "p999_us", "p999/med", "ratio_to_pinocchio_set", "ratio_to_optimal");
  const Case* optimal = nullptr;
  for (const Case& c : cases) {
    const double med = quantile(c.us, 0.5), p999 = quantile(c.us, 0.999);
    if (c.path == Path::Optimal && c.warm) optimal = &c;
    std::vector<double> to_optimal;  // round by round, against the same robot's OPTIMAL batch of that round
    for (std::size_t k = 0; k < c.batch_medians.size(); ++k)
      to_optimal.push_back(c.batch_medians[k] / optimal->batch_medians[k]);
    const std::string path = std::string(path_name(c.path)) + (c.warm ? "" : "-cold");
    std::printf("%-7s %-24s %-14s %9.2f %9.2f %9.2f %10.2f %24.3f %17.2f\n", c.robot.c_str(), path.c_str(),
                c.path == Path::Sweep ? "moving" : to_string(c.status), med, quantile(c.us, 0.99), p999, p999 / med,
                c.pin_ratios.empty() ? NAN : quantile(c.pin_ratios, 0.5), quantile(to_optimal, 0.5));
  }
  std::printf("\nSWEEP: updates that ran the cold solver, per robot:");
  for (const Case& c : cases)
    if (c.path == Path::Sweep)
      std::printf(" %s%s %ld of %ld;", c.robot.c_str(), c.warm ? "" : "-cold", c.cold_solves, c.calls);
  std::printf("\n");
  bool ok = true;
  for (const Case& c : cases) {
    if (c.path == Path::Sweep) continue;  // its statuses move by design
    const Status want = c.path == Path::Optimal || c.path == Path::EdgeOptimal ? Status::Optimal
                        : c.path == Path::Relaxed || c.path == Path::RelaxedContacts ||
                                  c.path == Path::RelaxedBySolvers || c.path == Path::EdgeRelaxed
                            ? Status::Relaxed
                        : c.path == Path::Failed ? Status::Failed : Status::Unconstrained;
    if (c.status != want) {
      std::fprintf(stderr, "bench_controller: %s %s reached %s\n", c.robot.c_str(), path_name(c.path), to_string(c.status));
      ok = false;
    }
    // Each RELAXED-feet case on the route it names, on its last tick (the torque box must not answer).
    const ControllerDiagnostics& dg = c.out->diagnostics;
    const bool feet = c.path == Path::RelaxedContacts || c.path == Path::RelaxedBySolvers || c.path == Path::EdgeRelaxed;
    const bool by_multipliers = c.path == Path::RelaxedContacts || c.path == Path::EdgeRelaxed;
    if (feet && (dg.certified_infeasible || dg.certified_by_last_multipliers != by_multipliers)) {
      std::fprintf(stderr, "bench_controller: %s %s took the wrong route (torque box %d, last multipliers %d)\n",
                   c.robot.c_str(), path_name(c.path), dg.certified_infeasible, dg.certified_by_last_multipliers);
      ok = false;
    }
  }
  return ok ? 0 : 1;
}
