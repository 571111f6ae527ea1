// The `range:` section of the cell config: every key, defaults, strict errors.
#include <gtest/gtest.h>

#include "config/cell_config.h"

namespace pv {
namespace {

const std::string kCell = "calibration: stereo.yaml\nmodels:\n  - {name: box, type: box, size_mm: [600, 400, 150]}\n";

Expected<CellConfig> parse(const std::string& range) { return parseCellConfig(kCell + range, "/c/cell.yaml"); }

std::string errorOf(const std::string& range) {
  auto r = parse(range);
  EXPECT_FALSE(r) << range;
  return r ? "" : r.error().message;
}

TEST(RangeParams, DefaultsAreTheMeasuredChoice) {
  auto c = parse("");
  ASSERT_TRUE(c) << c.error().describe();
  const RangeParams& p = c->range;
  EXPECT_EQ(p.width, 320);
  EXPECT_EQ(p.numDisparities, 0);  // automatic from the depth range
  EXPECT_EQ(p.matcher, StereoMatcherKind::kBlock);
  EXPECT_EQ(p.downsample, Downsample::kAreaThenRemap);
  EXPECT_EQ(p.blockSize, 9);
  EXPECT_TRUE(p.leftRightCheck);
}

TEST(RangeParams, EveryKeyIsRead) {
  auto c = parse(
      "range:\n  width: 240\n  num_disparities: 48\n  min_disparity: 60\n  depth_near_mm: 2000\n"
      "  depth_far_mm: 3300\n  block_size: 7\n  matcher: sgbm\n  downsample: remap_area\n  left_right_check: false\n"
      "  left_right_max_diff: 2\n  uniqueness_ratio: 5\n  speckle_window: 80\n  speckle_range: 2\n");
  ASSERT_TRUE(c) << c.error().describe();
  const RangeParams& p = c->range;
  EXPECT_EQ(p.width, 240);
  EXPECT_EQ(p.numDisparities, 48);
  EXPECT_EQ(p.minDisparity, 60);
  EXPECT_EQ(p.depthNearMm, 2000);
  EXPECT_EQ(p.depthFarMm, 3300);
  EXPECT_EQ(p.blockSize, 7);
  EXPECT_EQ(p.matcher, StereoMatcherKind::kSemiGlobal);
  EXPECT_EQ(p.downsample, Downsample::kRemapThenArea);
  EXPECT_FALSE(p.leftRightCheck);
  EXPECT_EQ(p.leftRightMaxDiff, 2);
  EXPECT_EQ(p.uniquenessRatio, 5);
  EXPECT_EQ(p.speckleWindow, 80);
  EXPECT_EQ(p.speckleRange, 2.0);
}

TEST(RangeParams, BadValuesNameTheKey) {
  EXPECT_NE(errorOf("range: {num_disparities: 40}\n").find("multiple of 16"), std::string::npos);
  EXPECT_NE(errorOf("range: {min_disparity: 40}\n").find("range.min_disparity"), std::string::npos);
  EXPECT_NE(errorOf("range: {block_size: 8}\n").find("odd"), std::string::npos);
  EXPECT_NE(errorOf("range: {block_size: 3}\n").find("bm"), std::string::npos);
  EXPECT_NE(errorOf("range: {matcher: census}\n").find("range.matcher"), std::string::npos);
  EXPECT_NE(errorOf("range: {downsample: pyr}\n").find("area_remap"), std::string::npos);
  EXPECT_NE(errorOf("range: {depth_near_mm: 3000, depth_far_mm: 2000}\n").find("depth_far_mm"), std::string::npos);
  const std::string unknown = errorOf("range: {widht: 320}\n");
  EXPECT_NE(unknown.find("widht"), std::string::npos);
  EXPECT_NE(unknown.find("width"), std::string::npos);  // the allowed keys are listed
  EXPECT_TRUE(parse("range: {matcher: sgbm, block_size: 3}\n"));
}

}  // namespace
}  // namespace pv
