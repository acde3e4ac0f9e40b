// Building a Model from a URDF file.
#pragma once

#include <string>

#include "legstiff/model.hpp"

namespace legstiff {

// Reads links (inertias), joints (type, axis, origin, limits) and names a frame after every link.
// The root link gets the floating base; fixed joints are merged into their parent body.
// Throws Error for a missing file, malformed XML, an unsupported joint type or a massless moving subtree.
Model model_from_urdf(const std::string& path, FloatingBase base,
                      const Vector3& gravity = Vector3(0.0, 0.0, -9.81));
Model model_from_urdf_string(const std::string& xml, FloatingBase base,
                             const Vector3& gravity = Vector3(0.0, 0.0, -9.81), const std::string& source = "<string>");

}  // namespace legstiff
