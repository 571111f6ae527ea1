// Sub-pixel, sub-degree refinement: least-squares fit of a contour template to image edges.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "pipeline/contour/contour.h"

namespace pv::contour {
namespace {

constexpr double kStepPx = 0.5;   // sampling step along the normal
constexpr int kMaxSteps = 32;     // searchPx is clamped to kMaxSteps * kStepPx
constexpr double kNearlyAsStrong = 0.5;

}  // namespace

double findEdge(const cv::Mat& gx, const cv::Mat& gy, double qx, double qy, double nx, double ny,
                const FitParams& p) {
  const int n = std::clamp(static_cast<int>(std::lround(p.searchPx / kStepPx)), 1, kMaxSteps);
  std::array<double, 2 * kMaxSteps + 1> prof{};
  int best = -1;
  for (int i = 0; i <= 2 * n; ++i) {
    const double t = (i - n) * kStepPx;
    double vx, vy;
    if (!bilinear2(gx, gy, qx + t * nx, qy + t * ny, vx, vy)) continue;
    double along = vx * nx + vy * ny;
    if (p.ignorePolarity) along = std::abs(along);
    const double mag = std::hypot(vx, vy);
    if (along < p.minMagnitude || along < 0.7071 * mag) continue;
    prof[i] = along;
    if (best < 0 || along > prof[best]) best = i;
  }
  if (best < 0) return std::numeric_limits<double>::quiet_NaN();
  // Of the local maxima nearly as strong as the strongest, the one nearest the prediction: a
  // parallel edge a few pixels away (a box's side face, a tape edge) must not win over it.
  int nearest = best;
  for (int i = 1; i < 2 * n; ++i)
    if (prof[i] >= kNearlyAsStrong * prof[best] && prof[i] >= prof[i - 1] && prof[i] >= prof[i + 1] &&
        std::abs(i - n) < std::abs(nearest - n))
      nearest = i;
  best = nearest;
  double off = 0;
  if (best > 0 && best < 2 * n && prof[best - 1] > 0 && prof[best + 1] > 0)
    off = parabolicPeak(prof[best - 1], prof[best], prof[best + 1]);
  return (best - n + off) * kStepPx;
}


FitResult fitToEdges(const cv::Mat& gx, const cv::Mat& gy, std::span<const ContourPoint> tmpl, Pose2 start,
                     double scale, const FitParams& params) {
  CV_Assert(gx.type() == CV_32FC1 && gy.type() == CV_32FC1 && gx.size() == gy.size());
  FitResult res;
  res.pose = start;
  Pose2& pose = res.pose;
  const int nParams = params.fitSize ? 5 : 3;
  auto visit = [&](auto&& fn) {
    const double a = pose.angleDeg * CV_PI / 180.0, c = std::cos(a), s = std::sin(a);
    for (const ContourPoint& p : tmpl) {
      const double px = scale * res.sizeX * p.x, py = scale * res.sizeY * p.y;
      const double ox = px * c - py * s, oy = px * s + py * c;  // offset from the reference point
      const double nx = p.nx * c - p.ny * s, ny = p.nx * s + p.ny * c;
      const double r = findEdge(gx, gy, pose.x + ox, pose.y + oy, nx, ny, params);
      if (!std::isfinite(r)) continue;
      // d(offset)/d(sizeX) = R (x, 0) scale, d/d(sizeY) = R (0, y) scale.
      const double jx = scale * p.x * (nx * c + ny * s), jy = scale * p.y * (-nx * s + ny * c);
      fn(r, cv::Vec<double, 5>(nx, ny, nx * -oy + ny * ox, jx, jy));
    }
  };
  for (int it = 0; it < params.iterations; ++it) {
    cv::Matx<double, 5, 5> A = cv::Matx<double, 5, 5>::zeros();
    cv::Vec<double, 5> b = cv::Vec<double, 5>::all(0);
    int used = 0;
    visit([&](double r, const cv::Vec<double, 5>& J) {
      const double w = std::abs(r) <= params.huberPx ? 1.0 : params.huberPx / std::abs(r);
      for (int i = 0; i < nParams; ++i) {
        b[i] += w * r * J[i];
        for (int k = 0; k < nParams; ++k) A(i, k) += w * J[i] * J[k];
      }
      ++used;
    });
    if (used < nParams) break;
    for (int i = nParams; i < 5; ++i) A(i, i) = 1;  // unused parameters stay put
    cv::Vec<double, 5> d;
    if (!cv::solve(A, b, d, cv::DECOMP_CHOLESKY)) break;
    pose.x += d[0];
    pose.y += d[1];
    pose.angleDeg += d[2] * 180.0 / CV_PI;
    res.sizeX += d[3];
    res.sizeY += d[4];
    if (std::abs(d[0]) + std::abs(d[1]) < 1e-3 && std::abs(d[2]) < 1e-5 && std::abs(d[3]) + std::abs(d[4]) < 1e-6) break;
  }
  double ss = 0;
  visit([&](double r, const cv::Vec<double, 5>&) {
    if (std::abs(r) > 1.0) return;
    ++res.inliers;
    ss += r * r;
  });
  res.rmsPx = res.inliers ? std::sqrt(ss / res.inliers) : 0;
  return res;
}

}  // namespace pv::contour
