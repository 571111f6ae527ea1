#include "pipeline/match2d/shape_kernel.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include <opencv2/imgproc.hpp>

namespace pv::match2d {

void templateContour(const cv::Mat& templ, const cv::Mat& mask, cv::Point2d centre,
                     float minContrast, int maxPoints, std::vector<contour::ContourPoint>& out) {
  out.clear();
  cv::Mat gx, gy, codes;
  contour::computeEdgeCodes(templ, minContrast, true, gx, gy, codes);
  cv::Mat inside(templ.size(), CV_8U, cv::Scalar(255));
  if (!mask.empty()) cv::threshold(mask, inside, 0, 255, cv::THRESH_BINARY);
  // Points near the mask border would meet the edge between the part and whatever surrounds
  // it in the image, which the template does not show: keep them away from it.
  cv::erode(inside, inside, cv::Mat(), cv::Point(-1, -1), mask.empty() ? 1 : 3, cv::BORDER_CONSTANT, 0);
  struct Cand { float mag; int x, y; };
  std::vector<Cand> cands;
  for (int y = 0; y < templ.rows; ++y)
    for (int x = 0; x < templ.cols; ++x)
      if (codes.at<uchar>(y, x) && inside.at<uchar>(y, x))
        cands.push_back({std::hypot(gx.at<float>(y, x), gy.at<float>(y, x)), x, y});
  if (cands.empty() || maxPoints <= 0) return;
  // Strongest first, then thin out with a minimum spacing so that points cover the whole
  // outline instead of crowding on its highest-contrast part; the spacing grows until the
  // count fits.
  std::stable_sort(cands.begin(), cands.end(), [](const Cand& a, const Cand& b) { return a.mag > b.mag; });
  double spacing = 0.0;
  std::vector<cv::Point> kept;
  for (;;) {
    out.clear();
    kept.clear();
    const double d2 = spacing * spacing;
    const int cell = std::max(1, static_cast<int>(std::ceil(spacing)));
    const int gw = templ.cols / cell + 1, gh = templ.rows / cell + 1;
    std::vector<std::vector<int>> grid(static_cast<size_t>(gw) * gh);
    for (const Cand& c : cands) {
      const int cx = c.x / cell, cy = c.y / cell;
      bool close = false;
      for (int gy2 = std::max(0, cy - 1); gy2 <= std::min(gh - 1, cy + 1) && !close; ++gy2)
        for (int gx2 = std::max(0, cx - 1); gx2 <= std::min(gw - 1, cx + 1) && !close; ++gx2)
          for (int idx : grid[static_cast<size_t>(gy2) * gw + gx2]) {
            const double dx = kept[idx].x - c.x, dy = kept[idx].y - c.y;
            if (dx * dx + dy * dy < d2) { close = true; break; }
          }
      if (close) continue;
      grid[static_cast<size_t>(cy) * gw + cx].push_back(static_cast<int>(kept.size()));
      kept.push_back({c.x, c.y});
      const float gxv = gx.at<float>(c.y, c.x), gyv = gy.at<float>(c.y, c.x);
      contour::ContourPoint p;
      p.x = static_cast<float>(c.x - centre.x);
      p.y = static_cast<float>(c.y - centre.y);
      p.nx = gxv / c.mag;
      p.ny = gyv / c.mag;
      p.code = contour::directionCode(gxv, gyv);
      out.push_back(p);
    }
    if (static_cast<int>(out.size()) <= maxPoints) break;
    spacing = spacing < 1.0 ? 1.5 : spacing * 1.15;
  }
  // Scoring gives up early when the first points miss: put them in an order that samples
  // the whole outline from the start rather than strongest-first.
  std::mt19937 rng(12345);
  std::shuffle(out.begin(), out.end(), rng);
}

int scorePoseEarly(const cv::Mat& responses, int imageRows, std::span<const contour::PlacedPoint> pts,
                   int x, int y, int needed) {
  const int cols = responses.cols;
  const int n = static_cast<int>(pts.size());
  int s = 0;
  for (int k = 0; k < n; ++k) {
    if (s + (n - k) < needed) return s;
    const contour::PlacedPoint& p = pts[k];
    const int xx = x + p.dx, yy = y + p.dy;
    if (xx < 0 || yy < 0 || xx >= cols || yy >= imageRows) continue;
    s += responses.ptr<uchar>((p.code & 7) * imageRows + yy)[xx];
  }
  return s;
}

SimilarityFit fitSimilarity(const cv::Mat& gx, const cv::Mat& gy, std::span<const contour::ContourPoint> tmpl,
                            contour::Pose2 start, double scale, const contour::FitParams& params) {
  SimilarityFit res;
  res.pose = start;
  res.scale = scale;
  auto visit = [&](auto&& fn) {
    const double a = res.pose.angleDeg * CV_PI / 180.0, c = std::cos(a), s = std::sin(a);
    for (const contour::ContourPoint& p : tmpl) {
      const double ux = p.x * c - p.y * s, uy = p.x * s + p.y * c;  // rotated, unscaled
      const double ox = res.scale * ux, oy = res.scale * uy;
      const double nx = p.nx * c - p.ny * s, ny = p.nx * s + p.ny * c;
      const double r = contour::findEdge(gx, gy, res.pose.x + ox, res.pose.y + oy, nx, ny, params);
      if (std::isfinite(r)) fn(r, cv::Vec4d(nx, ny, nx * -oy + ny * ox, nx * ux + ny * uy));
    }
  };
  for (int it = 0; it < params.iterations; ++it) {
    cv::Matx44d A = cv::Matx44d::zeros();
    cv::Vec4d b(0, 0, 0, 0);
    int used = 0;
    visit([&](double r, const cv::Vec4d& J) {
      const double w = std::abs(r) <= params.huberPx ? 1.0 : params.huberPx / std::abs(r);
      A += w * (J * J.t());
      b += w * r * J;
      ++used;
    });
    if (used < 4) break;
    cv::Vec4d d;
    if (!cv::solve(A, b, d, cv::DECOMP_CHOLESKY)) break;
    res.pose.x += d[0];
    res.pose.y += d[1];
    res.pose.angleDeg += d[2] * 180.0 / CV_PI;
    res.scale += d[3];
    if (std::abs(d[0]) + std::abs(d[1]) < 1e-3 && std::abs(d[2]) < 1e-5 && std::abs(d[3]) < 1e-5) break;
  }
  double ss = 0;
  visit([&](double r, const cv::Vec4d&) {
    if (std::abs(r) > 1.0) return;
    ++res.inliers;
    ss += r * r;
  });
  res.rmsPx = res.inliers ? std::sqrt(ss / res.inliers) : 0;
  return res;
}

}  // namespace pv::match2d
