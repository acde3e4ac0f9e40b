#include "legstiff/path_check.hpp"

#include "legstiff/error.hpp"

namespace legstiff {

PathReport check_path(Controller& controller, const Reference& reference, double t0, double t1, int n) {
  if (n < 2) throw Error("check_path needs at least 2 samples, got " + std::to_string(n));
  if (!(t1 > t0) || !std::isfinite(t0) || !std::isfinite(t1)) throw Error("check_path needs finite t0 < t1");
  const Model& model = controller.model();
  check_same_model(model, reference.model_tag(), "the reference");
  ControllerInput in(model);
  ControllerOutput out(model, controller.stance());
  PathReport report;
  bool open = false;
  for (int k = 0; k < n; ++k) {
    const double t = t0 + (t1 - t0) * k / (n - 1);
    reference.sample(t, in.q_des, in.v_des, in.a_des);
    in.q = in.q_des;
    in.v = in.v_des;
    PathSample s;
    s.t = t;
    s.status = controller.update(in, out);
    s.slack_norm = out.diagnostics.slack_norm;
    s.binding_family = out.diagnostics.binding_family;
    s.min_normal_force = out.normal_force.minCoeff();
    const bool bad = s.status == Status::Relaxed || holds_safe_torques(s.status);
    report.relaxed += s.status == Status::Relaxed;
    report.failed += holds_safe_torques(s.status);
    report.worst_slack = std::max(report.worst_slack, s.slack_norm);
    if (bad && !open) report.relaxed_intervals.emplace_back(t, t);
    if (bad) report.relaxed_intervals.back().second = t;
    open = bad;
    report.samples.push_back(s);
  }
  return report;
}

}  // namespace legstiff
