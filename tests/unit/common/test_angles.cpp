#include <gtest/gtest.h>

#include "common/angles.h"

namespace pv {

TEST(Angles, WrapsIntoHalfOpenInterval) {
  EXPECT_DOUBLE_EQ(wrapAngleDeg(180.0), 180.0);
  EXPECT_DOUBLE_EQ(wrapAngleDeg(-180.0), 180.0);
  EXPECT_DOUBLE_EQ(wrapAngleDeg(190.0), -170.0);
  EXPECT_DOUBLE_EQ(wrapAngleDeg(720.5), 0.5);
  EXPECT_DOUBLE_EQ(wrapAngleDeg(90.0, 180.0), 90.0);
  EXPECT_DOUBLE_EQ(wrapAngleDeg(-90.0, 180.0), 90.0);
  EXPECT_DOUBLE_EQ(wrapAngleDeg(100.0, 180.0), -80.0);
  EXPECT_DOUBLE_EQ(wrapAngleDeg(-135.0, 90.0), -45.0 + 90.0);
}

TEST(Angles, DifferenceHonoursSymmetry) {
  EXPECT_NEAR(angleDiffDeg(89.5, -89.5, 180.0), 1.0, 1e-12);
  EXPECT_NEAR(angleDiffDeg(179.0, -179.0), 2.0, 1e-12);
  EXPECT_NEAR(angleDiffDeg(10.0, 190.0, 180.0), 0.0, 1e-12);
  EXPECT_NEAR(angleDiffDeg(10.0, 190.0), 180.0, 1e-12);
}

}  // namespace pv
