// Status codes of the real-time path.
#pragma once

namespace legstiff {

enum class Status : int {
  Optimal = 0,       // the QP (26) was solved as posed
  Relaxed = 1,       // (26) was infeasible; tracking was relaxed, contact and torque limits held
  Failed = 2,        // no solution; the output holds the documented safe torques
  InvalidInput = 3,  // NaN/inf or wrongly sized input; the output holds the safe torques
  Unconstrained = 4,  // exact tracking by the pseudo-inverse (24) (ControllerMode::Baseline): no contact or
                      // torque limit was enforced or checked
};

const char* to_string(Status s);

// FAILED and INVALID_INPUT: no solution, and the output holds the safe torques, which are meant for a moment.
constexpr bool holds_safe_torques(Status s) noexcept { return s == Status::Failed || s == Status::InvalidInput; }

}  // namespace legstiff
