#pragma once
// Test images with a known sub-pixel pose: a rotated rectangle rendered 8x supersampled and
// area-averaged, optionally with a stripe ("label") inside and noise.

#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace pv::testing {

struct RectScene {
  cv::Size size{320, 240};
  double cx = 160, cy = 120, angleDeg = 0, w = 120, h = 80;  // pixels, equation (2) angle
  int inside = 200, outside = 60;
  bool label = false;       // a darker stripe inside the face (a false edge)
  double noiseSigma = 0;
  unsigned seed = 1;
};

inline cv::Mat renderRect(const RectScene& s) {
  constexpr int k = 8;
  cv::Mat big(s.size.height * k, s.size.width * k, CV_8UC1, cv::Scalar(s.outside));
  auto poly = [&](double w, double h, double ox, double oy) {
    const double a = s.angleDeg * CV_PI / 180.0, c = std::cos(a), sn = std::sin(a);
    std::vector<cv::Point> pts;
    for (auto [x, y] : {std::pair{-w / 2, -h / 2}, {w / 2, -h / 2}, {w / 2, h / 2}, {-w / 2, h / 2}}) {
      x += ox;
      y += oy;
      const double px = s.cx + x * c - y * sn, py = s.cy + x * sn + y * c;
      pts.emplace_back(static_cast<int>(std::lround(px * k + (k - 1) / 2.0)),
                       static_cast<int>(std::lround(py * k + (k - 1) / 2.0)));
    }
    return pts;
  };
  cv::fillConvexPoly(big, poly(s.w, s.h, 0, 0), cv::Scalar(s.inside));
  if (s.label) cv::fillConvexPoly(big, poly(s.w * 0.5, s.h * 0.2, s.w * 0.1, 0), cv::Scalar((s.inside + s.outside) / 2));
  cv::Mat img;
  cv::resize(big, img, s.size, 0, 0, cv::INTER_AREA);
  if (s.noiseSigma > 0) {
    cv::RNG rng(s.seed);
    cv::Mat noise(img.size(), CV_32F);
    rng.fill(noise, cv::RNG::NORMAL, 0, s.noiseSigma);
    cv::Mat f;
    img.convertTo(f, CV_32F);
    f += noise;
    f.convertTo(img, CV_8U);
  }
  return img;
}

}  // namespace pv::testing
