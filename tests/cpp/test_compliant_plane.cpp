// The compliant plane in closed form: penetration along the unit normal, k times it inside and zero outside, and
// in-place moves that refuse invalid geometry.
#include <gtest/gtest.h>

#include "legstiff/compliant_plane.hpp"
#include "legstiff/error.hpp"
#include "test_support.hpp"

using namespace legstiff;
using namespace legstiff_test;

TEST(CompliantPlane, PenetrationAndForceInClosedForm) {
  const PaperScene s;
  const Vector3 point(0.3, 0.2, 0.0), n = Vector3(-1.0, -1.0, 0.0).normalized();
  const CompliantPlane p(s.model, "D", point, Vector3(-3.0, -3.0, 0.0), 2000.0);
  EXPECT_LT((p.normal() - n).norm(), 1e-15);
  const Vector3 inside = point - 0.004 * n, outside = point + 0.004 * n;
  EXPECT_NEAR(p.penetration(inside), -0.004, 1e-15);
  EXPECT_NEAR(p.force(inside), 8.0, 1e-12);
  EXPECT_EQ(p.force(outside), 0.0);
  // Moving along the plane changes nothing.
  EXPECT_NEAR(p.force(inside + 0.1 * Vector3(1.0, -1.0, 0.0).normalized()), 8.0, 1e-12);
}

TEST(CompliantPlane, SetGeometryRefusesInvalidValuesAndRejectsAZeroNormal) {
  const PaperScene s;
  CompliantPlane p(s.model, "D", Vector3::Zero(), Vector3::UnitX(), 100.0);
  EXPECT_FALSE(p.set_geometry(Vector3::Zero(), Vector3(2.0, 0, 0), 100.0));  // not unit
  EXPECT_FALSE(p.set_geometry(Vector3::Zero(), Vector3::UnitY(), -1.0));
  EXPECT_FALSE(p.set_geometry(Vector3(std::nan(""), 0, 0), Vector3::UnitY(), 1.0));
  EXPECT_EQ(p.normal(), Vector3::UnitX());
  EXPECT_TRUE(p.set_geometry(Vector3(0, 1, 0), Vector3::UnitY(), 50.0));
  EXPECT_EQ(p.stiffness(), 50.0);
  EXPECT_THROW(CompliantPlane(s.model, "D", Vector3::Zero(), Vector3::Zero(), 100.0), Error);
  EXPECT_ANY_THROW(CompliantPlane(s.model, "no_such_frame", Vector3::Zero(), Vector3::UnitX(), 100.0));
}
