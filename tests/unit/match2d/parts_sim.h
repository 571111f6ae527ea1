#pragma once
// Generated scenes of planar parts on a table, as in the seed's sorting experiment: two
// similar shapes (crank, bracket) and a control (spacer), plus a plate no model knows.
// Parts are bright on a darker table with a lighting gradient, blur and noise; the truth is
// each part's centre of gravity (from its rendered silhouette) and its angle.

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace pv::match2d::test {

struct PartTruth {
  std::string model;  // crank, bracket, spacer or unknown
  double u = 0, v = 0, angle = 0;
};

inline const std::vector<std::string>& partNames() {
  static const std::vector<std::string> names{"crank", "bracket", "spacer"};
  return names;
}

// Draws part `name` filled with `value` (holes with `holeValue`), centred on `at` rotated by
// `angle` degrees (getRotationMatrix2D sign), anti-aliased with 1/16 px precision.
inline void drawPart(cv::Mat& img, const std::string& name, cv::Point2d at, double angle, int value,
                     int holeValue, double scale = 1.0) {
  const double a = angle * CV_PI / 180.0, c = std::cos(a) * scale, s = std::sin(a) * scale;
  auto map = [&](double x, double y) { return cv::Point2d(at.x + c * x + s * y, at.y - s * x + c * y); };
  constexpr int kShift = 4;
  auto fix = [](cv::Point2d p) { return cv::Point(cvRound(p.x * 16), cvRound(p.y * 16)); };
  auto disc = [&](double x, double y, double r, int v) {
    cv::circle(img, fix(map(x, y)), cvRound(r * scale * 16), cv::Scalar(v), cv::FILLED, cv::LINE_AA, kShift);
  };
  auto box = [&](double x0, double y0, double x1, double y1, int v) {
    const cv::Point pts[4] = {fix(map(x0, y0)), fix(map(x1, y0)), fix(map(x1, y1)), fix(map(x0, y1))};
    cv::fillConvexPoly(img, pts, 4, cv::Scalar(v), cv::LINE_AA, kShift);
  };
  if (name == "crank") {
    disc(-30, 0, 26, value);
    disc(34, 0, 16, value);
    box(-30, -10, 34, 10, value);
    disc(-30, 0, 10, holeValue);
    disc(34, 0, 6, holeValue);
  } else if (name == "bracket") {  // the crank's big end, a square small end
    disc(-30, 0, 26, value);
    box(18, -16, 50, 16, value);
    box(-30, -10, 34, 10, value);
    disc(-30, 0, 10, holeValue);
    disc(34, 0, 6, holeValue);
  } else if (name == "spacer") {
    disc(0, 0, 28, value);
    disc(0, 0, 12, holeValue);
  } else {  // unknown: a plain plate of about the same size
    box(-40, -18, 40, 18, value);
  }
}

struct PartScene {
  cv::Mat image;
  std::vector<PartTruth> parts;
};

// `models` lists the part of every cell (3 x 2 cells of an 840 x 600 image), in order.
inline PartScene makePartScene(const std::vector<std::string>& models, unsigned seed, double scale = 1.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-25, 25), turn(0, 360), light(0.85, 1.15);
  constexpr int kW = 840, kH = 600, kTable = 70, kPart = 185;
  PartScene out;
  cv::Mat f(kH, kW, CV_32F);
  const double gx = light(rng) - 1, gy = light(rng) - 1;
  cv::Mat img(kH, kW, CV_8U, cv::Scalar(kTable));
  for (size_t i = 0; i < models.size() && i < 6; ++i) {
    const cv::Point2d at(140 + 280 * (i % 3) + jitter(rng), 150 + 300 * (i / 3) + jitter(rng));
    PartTruth t{models[i], 0, 0, turn(rng)};
    cv::Mat sil = cv::Mat::zeros(kH, kW, CV_8U);
    drawPart(sil, t.model, at, t.angle, 255, 0, scale);
    const cv::Moments m = cv::moments(sil, false);
    t.u = m.m10 / m.m00;
    t.v = m.m01 / m.m00;
    drawPart(img, t.model, at, t.angle, kPart, kTable, scale);
    out.parts.push_back(t);
  }
  img.convertTo(f, CV_32F);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      f.at<float>(y, x) *= static_cast<float>(1.0 + gx * (x - kW / 2.0) / kW + gy * (y - kH / 2.0) / kH);
  cv::GaussianBlur(f, f, cv::Size(0, 0), 0.8);
  cv::Mat noise(kH, kW, CV_32F);
  cv::RNG(seed * 7 + 1).fill(noise, cv::RNG::NORMAL, 0, 4.0);
  f += noise;
  f.convertTo(out.image, CV_8U);
  return out;
}

}  // namespace pv::match2d::test
