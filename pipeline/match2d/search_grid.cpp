#include "pipeline/match2d/search_grid.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace pv::match2d {

std::vector<double> gridSamples(double lo, double hi, double step, bool circle) {
  std::vector<double> out;
  const double span = hi - lo;
  if (span <= 0 || step <= 0) return {lo};
  if (circle) {
    const int n = std::max(1, static_cast<int>(std::ceil(span / step - 1e-9)));
    for (int i = 0; i < n; ++i) out.push_back(lo + span * i / n);
  } else {
    const int n = std::max(1, static_cast<int>(std::ceil(span / step - 1e-9)));
    for (int i = 0; i <= n; ++i) out.push_back(lo + span * i / n);
  }
  return out;
}

double normalizeAngle(double angle, const MatchParams& params) {
  if (params.fullCircle()) {
    double a = std::fmod(angle - params.angleMin, 360.0);
    if (a < 0) a += 360.0;
    if (a >= 360.0) a -= 360.0;
    return params.angleMin + a;
  }
  return std::clamp(angle, params.angleMin, params.angleMax);
}

int autoPyramidLevels(cv::Size templ, cv::Size image, double scaleMin, int minSide) {
  int levels = 0;
  double side = std::min(templ.width, templ.height) * scaleMin;
  double imageSide = std::min(image.width, image.height);
  while (levels < 6 && side / 2 >= minSide && imageSide / 2 >= 2 * minSide) {
    side /= 2;
    imageSide /= 2;
    ++levels;
  }
  return levels;
}

void warpTemplate(const cv::Mat& templ, const cv::Mat& mask, cv::Point2d centre, double angle,
                  double scale, cv::Size canvas, cv::Mat& outTempl, cv::Mat& outMask) {
  cv::Mat m = cv::getRotationMatrix2D(cv::Point2f(static_cast<float>(centre.x),
                                                  static_cast<float>(centre.y)),
                                      angle, scale);
  m.at<double>(0, 2) += (canvas.width - 1) / 2.0 - centre.x;
  m.at<double>(1, 2) += (canvas.height - 1) / 2.0 - centre.y;
  cv::warpAffine(templ, outTempl, m, canvas, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  cv::Mat inside = mask.empty() ? cv::Mat(templ.size(), CV_8U, cv::Scalar(255)) : mask;
  cv::warpAffine(inside, outMask, m, canvas, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
  cv::threshold(outMask, outMask, 200, 255, cv::THRESH_BINARY);
}

cv::Size rotationCanvas(cv::Size templ, double maxScale, cv::Size limit) {
  const double diag = std::hypot(templ.width, templ.height) * maxScale;
  int side = static_cast<int>(std::ceil(diag)) + 2;
  side |= 1;
  return {std::min(side, limit.width), std::min(side, limit.height)};
}

void buildPyramid(const cv::Mat& src, int levels, std::vector<cv::Mat>& out) {
  out.resize(static_cast<size_t>(levels) + 1);
  out[0] = src;
  for (int l = 1; l <= levels; ++l) cv::pyrDown(out[l - 1], out[l]);
}

}  // namespace pv::match2d
