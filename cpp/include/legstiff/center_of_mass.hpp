// Centre of mass of the whole robot and its Jacobian.
#pragma once

#include "legstiff/data.hpp"
#include "legstiff/kinematics.hpp"

namespace legstiff {

// World position of the centre of mass (data.com).
const Vector3& center_of_mass(const Model& model, Data& data, ConstVectorRef q);
// d com / dt = Jcom v, world frame, 3 x nv (data.Jcom); also updates data.com.
const Matrix3X& com_jacobian(const Model& model, Data& data, ConstVectorRef q);

}  // namespace legstiff
