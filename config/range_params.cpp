#include "config/range_params.h"

#include "config/yaml_reader.h"

namespace pv {

RangeParams parseRangeParams(const MapReader& m) {
  RangeParams p;
  p.width = m.integer("width", p.width, 64, 4096);
  p.numDisparities = m.integer("num_disparities", p.numDisparities, 16, 1024);
  if (p.numDisparities % 16 != 0) m.error("num_disparities", "must be a multiple of 16");
  p.minDisparity = m.integer("min_disparity", p.minDisparity, -1024, 1024);
  p.blockSize = m.integer("block_size", p.blockSize, 5, 51);
  if (p.blockSize % 2 == 0) m.error("block_size", "must be odd");
  p.leftRightCheck = m.boolean("left_right_check", p.leftRightCheck);
  p.speckleWindow = m.integer("speckle_window", p.speckleWindow, 0, 10000);
  m.finish();
  return p;
}

}  // namespace pv
