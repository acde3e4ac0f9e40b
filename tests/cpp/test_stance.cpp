// A stance: anchors at the feet's positions, normals normalised (zero: against gravity), and a clear rejection
// of what does not fit.
#include <gtest/gtest.h>

#include "legstiff/data.hpp"
#include "legstiff/error.hpp"
#include "legstiff/kinematics.hpp"
#include "legstiff/stance.hpp"
#include "legstiff/urdf.hpp"
#include "test_support.hpp"

using namespace legstiff;
using namespace legstiff_test;

TEST(Stance, AnchorsSitOnTheFeetAndNormalsAreUnit) {
  const Model b1 = model_from_urdf(b1_z1_urdf(), FloatingBase::Spatial);
  const VectorX q = b1_stand_q(b1);
  const Stance st = Stance::at_configuration(b1, q, {"FR_foot", "FL_foot", "RR_foot", "RL_foot"},
                                             Vector3(0.0, 0.0, 2.0));
  Data d(b1);
  ASSERT_EQ(st.size(), 4);
  EXPECT_EQ(st.dim(), 3);
  for (int i = 0; i < st.size(); ++i) {
    const auto& foot = st.feet()[i];
    EXPECT_LT((foot.anchor - frame_placement(b1, d, q, foot.frame).p).norm(), 1e-15);
    EXPECT_NEAR(foot.normal.norm(), 1.0, 1e-15);
    EXPECT_NEAR(foot.normal.z(), 1.0, 1e-15);
  }
  EXPECT_EQ(st.rows(), 12);
}

TEST(Stance, RejectsUnknownFramesAndNonFiniteAnchorsByName) {
  const PaperScene s;
  try {
    Stance::at_configuration(s.model, s.q0, {"E", "no_such_foot"});
    FAIL() << "an unknown frame was accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_foot"), std::string::npos) << e.what();
  }
  // A non-finite anchor is refused; a zero normal means the default, against gravity.
  EXPECT_ANY_THROW(Stance(s.model, {Foot{"E", Vector3(std::nan(""), 0, 0), Vector3::UnitY(), 0.5}}));
  const Stance up(s.model, {Foot{"E", Vector3::Zero(), Vector3::Zero(), 0.5}});
  EXPECT_LT((up.feet()[0].normal - (-s.model.gravity()).normalized()).norm(), 1e-12);
}
