#include "pipeline/extract/height_map.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace pv::extract {

int pointsToRobot(const cv::Mat& camPoints, const cv::Matx44d& T, cv::Mat& robot, cv::Point2d& lo,
                  cv::Point2d& hi) {
  CV_Assert(camPoints.type() == CV_32FC3);
  robot.create(camPoints.size(), CV_32FC3);
  lo = {std::numeric_limits<double>::max(), std::numeric_limits<double>::max()};
  hi = {std::numeric_limits<double>::lowest(), std::numeric_limits<double>::lowest()};
  int valid = 0;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int r = 0; r < camPoints.rows; ++r) {
    const cv::Vec3f* p = camPoints.ptr<cv::Vec3f>(r);
    cv::Vec3f* o = robot.ptr<cv::Vec3f>(r);
    for (int c = 0; c < camPoints.cols; ++c) {
      const cv::Vec3f& q = p[c];
      if (!(std::isfinite(q[0]) && std::isfinite(q[1]) && std::isfinite(q[2]))) {
        o[c] = cv::Vec3f(nan, nan, nan);
        continue;
      }
      const double x = T(0, 0) * q[0] + T(0, 1) * q[1] + T(0, 2) * q[2] + T(0, 3);
      const double y = T(1, 0) * q[0] + T(1, 1) * q[1] + T(1, 2) * q[2] + T(1, 3);
      const double z = T(2, 0) * q[0] + T(2, 1) * q[1] + T(2, 2) * q[2] + T(2, 3);
      o[c] = cv::Vec3f(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
      lo.x = std::min(lo.x, x);
      lo.y = std::min(lo.y, y);
      hi.x = std::max(hi.x, x);
      hi.y = std::max(hi.y, y);
      ++valid;
    }
  }
  return valid;
}

GridSpec makeGrid(cv::Point2d lo, cv::Point2d hi, double cellMm, double marginMm, int maxCells) {
  GridSpec g;
  const double w = hi.x - lo.x + 2 * marginMm, h = hi.y - lo.y + 2 * marginMm;
  g.cellMm = std::max({cellMm, w / maxCells, h / maxCells});
  g.x0 = std::floor((lo.x - marginMm) / g.cellMm) * g.cellMm;
  g.y0 = std::floor((lo.y - marginMm) / g.cellMm) * g.cellMm;
  g.cols = std::clamp(static_cast<int>(std::ceil((hi.x + marginMm - g.x0) / g.cellMm)), 1, maxCells);
  g.rows = std::clamp(static_cast<int>(std::ceil((hi.y + marginMm - g.y0) / g.cellMm)), 1, maxCells);
  return g;
}

namespace {

// Calls fn(row, col, z) for every valid point that falls in a cell of the grid.
template <class Fn>
void forEachPointInGrid(const cv::Mat& robot, const GridSpec& g, Fn&& fn) {
  for (int r = 0; r < robot.rows; ++r) {
    const cv::Vec3f* p = robot.ptr<cv::Vec3f>(r);
    for (int c = 0; c < robot.cols; ++c) {
      if (!std::isfinite(p[c][2])) continue;
      const int gc = static_cast<int>(std::floor((p[c][0] - g.x0) / g.cellMm));
      const int gr = static_cast<int>(std::floor((p[c][1] - g.y0) / g.cellMm));
      if (gc < 0 || gr < 0 || gc >= g.cols || gr >= g.rows) continue;
      fn(gr, gc, p[c][2]);
    }
  }
}

}  // namespace

void splatHeights(const cv::Mat& robot, const GridSpec& g, cv::Mat& height) {
  height.create(g.rows, g.cols, CV_32F);
  height = cv::Scalar::all(std::numeric_limits<float>::quiet_NaN());  // setTo() allocates
  forEachPointInGrid(robot, g, [&](int gr, int gc, float z) {
    float& h = height.at<float>(gr, gc);
    if (!(h >= z)) h = z;  // also replaces NaN
  });
}

void splatMeanHeights(const cv::Mat& robot, const GridSpec& g, cv::Mat& mean, cv::Mat& count) {
  mean.create(g.rows, g.cols, CV_32F);
  mean = cv::Scalar::all(0);  // setTo() allocates
  count.create(g.rows, g.cols, CV_32S);
  count = cv::Scalar::all(0);
  forEachPointInGrid(robot, g, [&](int gr, int gc, float z) {
    mean.at<float>(gr, gc) += z;
    ++count.at<int>(gr, gc);
  });
  for (int r = 0; r < g.rows; ++r) {
    float* m = mean.ptr<float>(r);
    const int* n = count.ptr<int>(r);
    for (int c = 0; c < g.cols; ++c) m[c] = n[c] ? m[c] / n[c] : std::numeric_limits<float>::quiet_NaN();
  }
}

void fillHoles(cv::Mat& height, int passes, int minNeighbours, cv::Mat& scratch) {
  for (int pass = 0; pass < passes; ++pass) {
    height.copyTo(scratch);
    bool changed = false;
    for (int r = 0; r < height.rows; ++r)
      for (int c = 0; c < height.cols; ++c) {
        if (std::isfinite(scratch.at<float>(r, c))) continue;
        std::array<float, 8> v{};
        int n = 0;
        for (int dr = -1; dr <= 1; ++dr)
          for (int dc = -1; dc <= 1; ++dc) {
            const int rr = r + dr, cc = c + dc;
            if ((dr || dc) && rr >= 0 && cc >= 0 && rr < height.rows && cc < height.cols &&
                std::isfinite(scratch.at<float>(rr, cc)))
              v[n++] = scratch.at<float>(rr, cc);
          }
        if (n < minNeighbours) continue;
        std::nth_element(v.begin(), v.begin() + n / 2, v.begin() + n);
        height.at<float>(r, c) = v[n / 2];
        changed = true;
      }
    if (!changed) break;
  }
}

std::optional<Layer> findTopLayer(const cv::Mat& height, double binMm, double windowMm, int minSupport,
                                  std::vector<int>& hist) {
  double zmin = std::numeric_limits<double>::max(), zmax = std::numeric_limits<double>::lowest();
  for (int r = 0; r < height.rows; ++r)
    for (const float* p = height.ptr<float>(r); p != height.ptr<float>(r) + height.cols; ++p)
      if (std::isfinite(*p)) {
        zmin = std::min<double>(zmin, *p);
        zmax = std::max<double>(zmax, *p);
      }
  if (zmin > zmax) return std::nullopt;
  const int bins = std::min(100000, static_cast<int>((zmax - zmin) / binMm) + 1);
  hist.assign(bins, 0);
  for (int r = 0; r < height.rows; ++r)
    for (const float* p = height.ptr<float>(r); p != height.ptr<float>(r) + height.cols; ++p)
      if (std::isfinite(*p)) ++hist[std::min(bins - 1, static_cast<int>((*p - zmin) / binMm))];
  const int w = std::max(1, static_cast<int>(std::lround(windowMm / binMm)));
  auto support = [&](int b) {
    int s = 0;
    for (int i = std::max(0, b - w); i <= std::min(bins - 1, b + w); ++i) s += hist[i];
    return s;
  };
  int b = bins - 1;
  while (b >= 0 && support(b) < minSupport) --b;
  if (b < 0) return std::nullopt;
  while (b > 0 && support(b - 1) > support(b)) --b;  // climb to the window's maximum
  Layer layer;
  const double lo = zmin + (b - w) * binMm, hi = zmin + (b + w + 1) * binMm;
  double sum = 0;
  for (int r = 0; r < height.rows; ++r)
    for (const float* p = height.ptr<float>(r); p != height.ptr<float>(r) + height.cols; ++p)
      if (*p >= lo && *p < hi) {
        sum += *p;
        ++layer.support;
      }
  layer.z = layer.support ? sum / layer.support : zmin + (b + 0.5) * binMm;
  return layer;
}

}  // namespace pv::extract
