#include "pipeline/match2d/segmentation.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace pv::match2d {

HistogramSplit histogramThreshold(const cv::Mat& gray, int minSeparation) {
  HistogramSplit out;
  std::array<double, 256> h{}, s{};
  for (int y = 0; y < gray.rows; ++y) {
    const uchar* p = gray.ptr<uchar>(y);
    for (int x = 0; x < gray.cols; ++x) h[p[x]] += 1;
  }
  // Gaussian smoothing (sigma 2 levels) so that noise does not make false local maxima.
  constexpr int kR = 6;
  std::array<double, 2 * kR + 1> w{};
  for (int k = -kR; k <= kR; ++k) w[k + kR] = std::exp(-0.5 * k * k / 4.0);
  for (int i = 0; i < 256; ++i)
    for (int k = -kR; k <= kR; ++k) s[i] += w[k + kR] * h[std::clamp(i + k, 0, 255)];
  out.background = static_cast<int>(std::max_element(s.begin(), s.end()) - s.begin());
  double best = 0;
  for (int i = 0; i < 256; ++i) {
    if (std::abs(i - out.background) < minSeparation) continue;
    const bool peak = (i == 0 || s[i] >= s[i - 1]) && (i == 255 || s[i] >= s[i + 1]);
    if (peak && s[i] > best) { best = s[i]; out.object = i; }
  }
  out.valid = best > 0;
  if (!out.valid) out.object = out.background;
  out.threshold = (out.background + out.object) / 2;
  out.objectBright = out.object > out.background;
  return out;
}

std::vector<PartBlob> segmentParts(const cv::Mat& gray, int threshold, bool objectBright, int minArea,
                                   int maxArea, int openRadius, cv::Mat* binary) {
  cv::Mat bin;
  cv::threshold(gray, bin, threshold, 255, objectBright ? cv::THRESH_BINARY : cv::THRESH_BINARY_INV);
  if (openRadius > 0) {
    const cv::Mat k = cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * openRadius + 1, 2 * openRadius + 1});
    cv::morphologyEx(bin, bin, cv::MORPH_OPEN, k);
  }
  // Outer contours filled: holes of a part are part of its region (and of its centre of
  // gravity as the template's mask sees it).
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(bin, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  std::vector<PartBlob> out;
  cv::Mat filled = cv::Mat::zeros(gray.size(), CV_8U);
  for (size_t i = 0; i < contours.size(); ++i) {
    const cv::Rect box = cv::boundingRect(contours[i]);
    cv::Mat region = cv::Mat::zeros(box.size(), CV_8U);
    cv::drawContours(region, contours, static_cast<int>(i), cv::Scalar(255), cv::FILLED, cv::LINE_8,
                     cv::noArray(), 0, -box.tl());
    const cv::Moments m = cv::moments(region, true);
    const int area = static_cast<int>(m.m00);
    if (area < minArea || area > maxArea) continue;
    if (binary) region.copyTo(filled(box), region);
    out.push_back({box, {box.x + m.m10 / m.m00, box.y + m.m01 / m.m00}, area});
  }
  std::sort(out.begin(), out.end(), [](const PartBlob& a, const PartBlob& b) { return a.area > b.area; });
  if (binary) *binary = filled;
  return out;
}

}  // namespace pv::match2d
