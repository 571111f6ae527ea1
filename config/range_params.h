#pragma once
// `range:` of the cell config: the coarse range image (pipeline/stereo).

namespace pv {

class MapReader;

struct RangeParams {
  int width = 320;            // width of the low-resolution rectified pair that is matched
  int numDisparities = 64;    // at the low resolution, multiple of 16
  int minDisparity = 0;       // at the low resolution
  int blockSize = 11;         // odd
  bool leftRightCheck = true;
  int speckleWindow = 50;     // pixels; 0 disables speckle filtering
};

RangeParams parseRangeParams(const MapReader& m);

}  // namespace pv
