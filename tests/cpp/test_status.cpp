// Every status and constraint family has its documented name: the Python enum, the logs and the reports use them.
#include <gtest/gtest.h>

#include <string>

#include "legstiff/controller.hpp"
#include "legstiff/status.hpp"

using namespace legstiff;

TEST(Status, EveryStatusHasItsDocumentedName) {
  EXPECT_STREQ(to_string(Status::Optimal), "OPTIMAL");
  EXPECT_STREQ(to_string(Status::Relaxed), "RELAXED");
  EXPECT_STREQ(to_string(Status::Failed), "FAILED");
  EXPECT_STREQ(to_string(Status::InvalidInput), "INVALID_INPUT");
  EXPECT_STREQ(to_string(Status::Unconstrained), "UNCONSTRAINED");
  EXPECT_STREQ(to_string(static_cast<Status>(99)), "UNKNOWN");  // a corrupted value still prints
}

TEST(Status, OnlyFailedAndInvalidInputHoldTheSafeTorques) {
  static_assert(holds_safe_torques(Status::Failed) && holds_safe_torques(Status::InvalidInput));
  EXPECT_FALSE(holds_safe_torques(Status::Optimal));
  EXPECT_FALSE(holds_safe_torques(Status::Relaxed));
  EXPECT_FALSE(holds_safe_torques(Status::Unconstrained));
}

TEST(Status, EveryConstraintFamilyHasItsName) {
  EXPECT_STREQ(constraint_family_name(kNormalForce), "normal_force");
  EXPECT_STREQ(constraint_family_name(kFriction), "friction");
  EXPECT_STREQ(constraint_family_name(kTorqueLimit), "torque_limit");
  EXPECT_STREQ(constraint_family_name(kNoFamily), "none");
}
