// libFuzzer target: the bytes become the loop's inputs (q, v, q_des, v_des, a_des, the measured plane force,
// any doubles: NaN, inf, huge) for the paper's robot and B1+Z1-sized settings. update() must return a status, never
// throw or crash, and never write a non-finite torque; and the torques stay inside their limits unless the status
// says the output is the safe fallback of an invalid state.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "legstiff/controller.hpp"
#include "legstiff/kinematics.hpp"
#include "legstiff/sample_models.hpp"

namespace {

struct Scene {
  legstiff::Model model = legstiff::paper_quadruped();
  legstiff::VectorX q0 = legstiff::paper_quadruped_q0();
  legstiff::Stance stance = legstiff::Stance::at_configuration(model, q0, {"E", "F"});
  legstiff::Controller plain{model, stance, std::nullopt};
  legstiff::Controller corrected;
  legstiff::ControllerInput in{model};
  legstiff::ControllerOutput out{model, stance};

  static legstiff::ControllerSettings loops() {
    legstiff::ControllerSettings s;
    s.ee_position_gain = 5.0;
    s.ee_force_gain = 5.0;
    s.control_period = 1e-3;
    s.estimate_environment = true;
    return s;
  }
  static legstiff::CompliantPlane plane(const legstiff::Model& m, const legstiff::VectorX& q) {
    legstiff::Data d(m);
    const legstiff::Vector3 r = legstiff::frame_placement(m, d, q, m.frame_id("D")).p;
    return legstiff::CompliantPlane(m, "D", r, legstiff::Vector3(-0.8660254, -0.5, 0.0), 2000.0);
  }
  Scene() : corrected(model, stance, plane(model, q0), loops()) {}
};

double take(const uint8_t*& p, size_t& n, double fallback) {
  if (n < sizeof(double)) return fallback;
  double x;
  std::memcpy(&x, p, sizeof(double));
  p += sizeof(double);
  n -= sizeof(double);
  return x;
}

// The controller's own acceptance tolerance on a solution, and then some.
double tol(const legstiff::Controller& c) {
  return 1e-5 * (1.0 + std::max(c.tau_max().cwiseAbs().maxCoeff(), c.tau_min().cwiseAbs().maxCoeff()));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* bytes, size_t size) {
  static Scene s;
  const uint8_t* p = bytes;
  size_t n = size;
  // Small perturbations of a valid state most of the time (deep paths), raw doubles otherwise (the checks).
  const bool raw = n > 0 && (*p & 1);
  auto fill = [&](legstiff::VectorX& x, const legstiff::VectorX& around) {
    for (int i = 0; i < x.size(); ++i) {
      const double d = take(p, n, 0.0);
      x[i] = raw ? d : around[i] + (std::isfinite(d) ? std::tanh(d) * 0.2 : d);
    }
  };
  const legstiff::VectorX zero = legstiff::VectorX::Zero(s.model.nv());
  fill(s.in.q, s.q0);
  fill(s.in.v, zero);
  fill(s.in.q_des, s.q0);
  fill(s.in.v_des, zero);
  fill(s.in.a_des, zero);
  for (int i = 0; i < 3; ++i) s.in.plane_force[i] = take(p, n, std::nan(""));
  for (legstiff::Controller* c : {&s.plain, &s.corrected}) {
    const legstiff::Status st = c->update(s.in, s.out);
    if (!s.out.tau.allFinite()) {
      std::fprintf(stderr, "non-finite torque with status %s\n", legstiff::to_string(st));
      std::abort();
    }
    if ((st == legstiff::Status::Optimal || st == legstiff::Status::Relaxed) &&
        ((s.out.tau - c->tau_max()).maxCoeff() > tol(*c) || (c->tau_min() - s.out.tau).maxCoeff() > tol(*c))) {
      std::fprintf(stderr, "torque outside its limits with status %s\n", legstiff::to_string(st));
      std::abort();
    }
  }
  return 0;
}
