#include "pipeline/calib/epipolar.h"

#include <algorithm>
#include <cmath>

#include <opencv2/calib3d.hpp>

namespace pv {

RowDisparity rowDisparity(std::span<const cv::Point2f> left, std::span<const cv::Point2f> right) {
  RowDisparity r;
  const size_t n = std::min(left.size(), right.size());
  double sum = 0;
  for (size_t i = 0; i < n; ++i) {
    const double d = std::abs(static_cast<double>(left[i].y) - static_cast<double>(right[i].y));
    sum += d;
    r.max = std::max(r.max, d);
  }
  r.points = n;
  r.mean = n ? sum / static_cast<double>(n) : 0.0;
  return r;
}

PointRectification computePointRectification(const StereoCalibration& c) {
  PointRectification r;
  cv::stereoRectify(cv::Mat(c.K1), c.D1, cv::Mat(c.K2), c.D2, c.imageSize, cv::Mat(c.R), cv::Mat(c.T), r.R1, r.R2,
                    r.P1, r.P2, r.Q, cv::CALIB_ZERO_DISPARITY, -1);
  return r;
}

void rectifyPoints(const StereoCalibration& c, const PointRectification& rect, bool rightCamera,
                   std::span<const cv::Point2f> in, std::vector<cv::Point2f>& out) {
  out.clear();
  if (in.empty()) return;
  const cv::Mat src(static_cast<int>(in.size()), 1, CV_32FC2, const_cast<cv::Point2f*>(in.data()));
  // The default 5 iterations leave a visible error near the corners of wide-angle lenses.
  const cv::TermCriteria crit(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12);
  if (rightCamera)
    cv::undistortPoints(src, out, cv::Mat(c.K2), c.D2, rect.R2, rect.P2, crit);
  else
    cv::undistortPoints(src, out, cv::Mat(c.K1), c.D1, rect.R1, rect.P1, crit);
}

}  // namespace pv
