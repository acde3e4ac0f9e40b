// Building a Model from a URDF file.
#pragma once

#include <string>

#include "legstiff/model.hpp"

namespace legstiff {

// Opt-ins for files that published URDFs get wrong: an opt-in repair for bodies no rigid body can be, and a reading
// of effort="0". Each change or assumption is one of the model's notes (Model::notes).
struct UrdfOptions {
  bool repair = false;                 // lock massless moving subtrees; clamp round-off negative principal moments
  double inertia_round_off = 1e-6;     // kg m^2: the largest negative principal moment the repair sets to zero
  bool unbounded_zero_effort = false;  // read a moving joint's effort="0" as unbounded instead of rejecting the file
};

// Reads links (inertias), joints (type, axis, origin, limits) and names a frame after every link.
// The root link gets the floating base; fixed joints are merged into their parent body.
// Throws Error for a missing file, malformed XML, an unsupported joint type, an indefinite inertia or a massless
// moving subtree (the last two unless options.repair fixes them), or a moving joint of effort="0" (unless
// options.unbounded_zero_effort).
Model model_from_urdf(const std::string& path, FloatingBase base, const Vector3& gravity = Vector3(0.0, 0.0, -9.81),
                      const UrdfOptions& options = UrdfOptions());
Model model_from_urdf_string(const std::string& xml, FloatingBase base,
                             const Vector3& gravity = Vector3(0.0, 0.0, -9.81), const std::string& source = "<string>",
                             const UrdfOptions& options = UrdfOptions());

}  // namespace legstiff
