// Status codes of the real-time path.
#pragma once

namespace legstiff {

enum class Status : int {
  Optimal = 0,       // the QP (26) was solved as posed
  Relaxed = 1,       // (26) was infeasible; tracking was relaxed, contact and torque limits held
  Failed = 2,        // no solution; the output holds the documented safe torques
  InvalidInput = 3,  // NaN/inf or wrongly sized input; the output holds the safe torques
  Baseline = 4,      // the unconstrained pseudo-inverse baseline of eq. (24), no limits enforced
};

const char* to_string(Status s);

}  // namespace legstiff
