#include "config/range_params.h"

#include "config/yaml_reader.h"

namespace pv {

RangeParams parseRangeParams(const MapReader& m) {
  RangeParams p;
  p.width = m.integer("width", p.width, 64, 4096);
  p.numDisparities = m.integer("num_disparities", p.numDisparities, 0, 1024);
  if (p.numDisparities % 16 != 0) m.error("num_disparities", "must be a multiple of 16 (or 0 = automatic)");
  p.minDisparity = m.integer("min_disparity", p.minDisparity, -1024, 1024);
  if (m.has("min_disparity") && p.numDisparities == 0)
    m.error("min_disparity", "needs num_disparities (automatic range otherwise)");
  p.depthNearMm = m.number("depth_near_mm", p.depthNearMm, 10, 1e6);
  p.depthFarMm = m.number("depth_far_mm", p.depthFarMm, 10, 1e6);
  if (p.depthFarMm <= p.depthNearMm) m.error("depth_far_mm", "must be larger than depth_near_mm");
  p.blockSize = m.integer("block_size", p.blockSize, 3, 51);
  if (p.blockSize % 2 == 0) m.error("block_size", "must be odd");
  const std::string matcher = m.choice("matcher", {"bm", "sgbm"}, matcherName(p.matcher));
  p.matcher = matcher == "sgbm" ? StereoMatcherKind::kSemiGlobal : StereoMatcherKind::kBlock;
  if (p.matcher == StereoMatcherKind::kBlock && p.blockSize < 5)
    m.error("block_size", "must be at least 5 with matcher bm");
  const std::string ds = m.choice("downsample", {"area_remap", "remap", "remap_area"}, downsampleName(p.downsample));
  p.downsample = ds == "remap" ? Downsample::kRemapLowRes
                 : ds == "remap_area" ? Downsample::kRemapThenArea
                                      : Downsample::kAreaThenRemap;
  p.leftRightCheck = m.boolean("left_right_check", p.leftRightCheck);
  p.leftRightMaxDiff = m.integer("left_right_max_diff", p.leftRightMaxDiff, 0, 64);
  p.uniquenessRatio = m.integer("uniqueness_ratio", p.uniquenessRatio, 0, 100);
  p.speckleWindow = m.integer("speckle_window", p.speckleWindow, 0, 10000);
  p.speckleRange = m.number("speckle_range", p.speckleRange, 0.0625, 64);
  m.finish();
  return p;
}

std::string matcherName(StereoMatcherKind kind) { return kind == StereoMatcherKind::kSemiGlobal ? "sgbm" : "bm"; }

std::string downsampleName(Downsample mode) {
  switch (mode) {
    case Downsample::kRemapLowRes: return "remap";
    case Downsample::kRemapThenArea: return "remap_area";
    case Downsample::kAreaThenRemap: break;
  }
  return "area_remap";
}

}  // namespace pv
