#pragma once
// Matching of a rectified 8-bit pair: OpenCV's StereoBM or StereoSGBM, then the left-right
// check (the same matcher on the mirrored pair) and cv::filterSpeckles. Used by RangeStage
// on its low-resolution grid and by `pickvision disparity` on already rectified pairs.

#include <cstdint>

#include <opencv2/calib3d.hpp>

#include "common/error.h"
#include "config/range_params.h"
#include "pipeline/stereo/rectify.h"

namespace pv {

// Wall time and CPU time of the calling thread for one step (statistics). The CPU time
// leaves out OpenCV's worker threads; with cv::setNumThreads(0) it is the step's whole work,
// independent of what else runs on the machine.
struct StepTime {
  double wallMs = 0, cpuMs = 0;
};

class StepTimer {
 public:
  StepTimer();
  StepTime elapsed() const;

 private:
  int64_t wall0_;
  double cpu0_;
};

class RectifiedMatcher {
 public:
  // size: the pair's size. Errors (Errc::kConfig): a search that does not fit the width,
  // block sizes the matcher cannot use.
  static Expected<RectifiedMatcher> create(const RangeParams& params, const DisparitySearch& search, cv::Size size);

  RectifiedMatcher(RectifiedMatcher&&) noexcept = default;
  RectifiedMatcher& operator=(RectifiedMatcher&&) noexcept = default;

  // left/right: CV_8UC1 of the size given to create(). disparity: CV_32FC1 of that size
  // (created if needed), image disparity + search.offset in pixels, NaN where invalid.
  // Returns the number of valid pixels. match/filter (may be null) receive the time of the
  // two steps. Allocates nothing after the first call.
  size_t compute(const cv::Mat& left, const cv::Mat& right, cv::Mat& disparity, StepTime* match = nullptr,
                 StepTime* filter = nullptr);

  // Optional: the parts of the grid each camera sees (CV_8UC1 of the size, non-zero inside).
  // Matches whose block reaches outside either field are dropped (maskOutsideField).
  void setFields(const cv::Mat& leftField, const cv::Mat& rightField);

  const DisparitySearch& search() const { return search_; }

 private:
  RectifiedMatcher() = default;
  RangeParams params_;
  DisparitySearch search_;
  cv::Size size_;
  cv::Ptr<cv::StereoMatcher> matcher_;
  cv::Mat flipL_, flipR_, disp16_, dispRightFlipped16_, dispRight16_, speckleBuf_;
  cv::Mat leftInside_, rightInside_;  // fields eroded by the block; empty = no masking
};

}  // namespace pv
