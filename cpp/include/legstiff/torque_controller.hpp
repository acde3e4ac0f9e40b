// What the simulator samples: anything that turns a measured state into joint torques.
#pragma once

#include "legstiff/spatial.hpp"
#include "legstiff/status.hpp"

namespace legstiff {

class TorqueController {
 public:
  virtual ~TorqueController() = default;
  // Torques (na) for the measured state at time t (s). Must not throw; reports trouble in the status.
  virtual Status compute(double t, const VectorX& q, const VectorX& v, VectorX& tau) noexcept = 0;
  // Wall time of the last compute() (s), or 0 when the controller does not measure it.
  virtual double last_compute_seconds() const noexcept { return 0.0; }
};

}  // namespace legstiff
