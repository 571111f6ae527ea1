#pragma once
// `range:` of the cell config: the coarse range image (pipeline/stereo). docs/range.md lists
// the keys with their measured effect.

#include <string>

namespace pv {

class MapReader;

enum class StereoMatcherKind { kBlock, kSemiGlobal };  // cv::StereoBM, cv::StereoSGBM

// How the raw pair is brought down to the low-resolution rectified grid.
enum class Downsample {
  kAreaThenRemap,   // INTER_AREA on the raw image, then remap at low resolution (default)
  kRemapLowRes,     // remap the raw image straight onto the low-resolution grid (aliases)
  kRemapThenArea,   // remap at full resolution, then INTER_AREA
};

struct RangeParams {
  int width = 320;            // width of the low-resolution rectified pair that is matched
  // Disparity search range at the low resolution. numDisparities == 0 (the default) derives
  // both from depthNearMm/depthFarMm and the calibration; otherwise they are used as given.
  int numDisparities = 0;     // multiple of 16, or 0 = automatic
  int minDisparity = 0;       // used only when numDisparities > 0
  double depthNearMm = 1500;  // nearest depth to measure (camera z), automatic range only
  double depthFarMm = 4000;   // farthest depth to measure
  int blockSize = 9;          // odd
  StereoMatcherKind matcher = StereoMatcherKind::kBlock;
  Downsample downsample = Downsample::kAreaThenRemap;
  bool leftRightCheck = true;
  int leftRightMaxDiff = 1;   // low-res pixels between the left and the right disparity
  int uniquenessRatio = 10;   // percent margin of the best match over the second best
  int speckleWindow = 50;     // pixels; 0 disables speckle filtering
  double speckleRange = 1.0;  // low-res pixels of disparity change within one speckle blob
};

RangeParams parseRangeParams(const MapReader& m);

std::string matcherName(StereoMatcherKind kind);
std::string downsampleName(Downsample mode);

}  // namespace pv
