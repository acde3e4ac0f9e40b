// Checks a whole reference path before it is run: at sampled points, is the controller's QP (26) feasible as
// posed, and if not, how much tracking slack would the relaxed problem need, and which constraints bind?
#pragma once

#include <vector>

#include "legstiff/controller.hpp"

namespace legstiff {

struct PathSample {
  double t = 0.0;                    // s
  Status status = Status::Failed;    // OPTIMAL, RELAXED or FAILED at the reference state
  double slack_norm = 0.0;           // tracking slack the relaxed QP needed (0 when OPTIMAL)
  int binding_family = kNoFamily;    // family with the largest multiplier when RELAXED
  double min_normal_force = 0.0;     // smallest predicted N_i (N)
};

struct PathReport {
  std::vector<PathSample> samples;
  int relaxed = 0;                   // samples that needed the relaxed QP
  int failed = 0;                    // samples where even that failed
  double worst_slack = 0.0;
  // [start, end] times of each run of consecutive samples that needed relaxed tracking or failed.
  std::vector<std::pair<double, double>> relaxed_intervals;
  bool feasible() const { return relaxed == 0 && failed == 0; }
};

// Evaluates `controller` at n >= 2 evenly spaced times of [t0, t1] with the measured state set to the reference
// (q_d, v_d), as if tracking were perfect. Runs offline: it allocates its report.
PathReport check_path(Controller& controller, const Reference& reference, double t0, double t1, int n);

}  // namespace legstiff
