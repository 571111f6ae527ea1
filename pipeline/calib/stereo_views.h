#pragma once
// Input of `calibrate stereo`: the left and right image files named by two glob patterns,
// paired in sorted order, read, checked, and searched for the chessboard.

#include <string>
#include <vector>

#include "common/error.h"
#include "pipeline/calib/stereo_calibration.h"

namespace pv {

struct StereoViewSet {
  std::vector<StereoViewInput> views;  // file paths as matched; corners empty = not found
  cv::Size imageSize;
};

// Sorted paths matching a shell glob pattern (glob(3): * ? [..]); empty when none match.
std::vector<std::string> globFiles(const std::string& pattern);

// Errors (Errc::kInvalidArgument, naming the pattern or the files): a pattern matching
// nothing, different numbers of left and right files, an unreadable image, images whose
// sizes differ (names the first file of each size). The board being absent is not an error
// here: that view's corners stay empty.
Expected<StereoViewSet> loadStereoViews(const std::string& leftGlob, const std::string& rightGlob, cv::Size inner);

struct MonoViewSet {
  std::vector<std::string> files;
  std::vector<std::vector<cv::Point2f>> corners;  // per file; empty = not found
  cv::Size imageSize;
};

// The same for one camera (`calibrate camera --images GLOB`).
Expected<MonoViewSet> loadMonoViews(const std::string& pattern, cv::Size inner);

}  // namespace pv
