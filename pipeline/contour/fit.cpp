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

inline bool bilinear(const cv::Mat& m, double x, double y, double& v) {
  if (!(x >= 0 && y >= 0 && x < m.cols - 1 && y < m.rows - 1)) return false;
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const double fx = x - x0, fy = y - y0;
  const float* r0 = m.ptr<float>(y0) + x0;
  const float* r1 = m.ptr<float>(y0 + 1) + x0;
  v = (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
  return true;
}

// Signed distance along (nx, ny) from (qx, qy) to the strongest edge of the expected
// direction within the search range; NaN when there is none.
double findEdge(const cv::Mat& gx, const cv::Mat& gy, double qx, double qy, double nx, double ny,
                const FitParams& p) {
  const int n = std::clamp(static_cast<int>(std::lround(p.searchPx / kStepPx)), 1, kMaxSteps);
  std::array<double, 2 * kMaxSteps + 1> prof{};
  int best = -1;
  for (int i = 0; i <= 2 * n; ++i) {
    const double t = (i - n) * kStepPx;
    double vx, vy;
    if (!bilinear(gx, qx + t * nx, qy + t * ny, vx) || !bilinear(gy, qx + t * nx, qy + t * ny, vy)) continue;
    double along = vx * nx + vy * ny;
    if (p.ignorePolarity) along = std::abs(along);
    const double mag = std::hypot(vx, vy);
    if (along < p.minMagnitude || along < 0.7071 * mag) continue;
    prof[i] = along;
    if (best < 0 || along > prof[best]) best = i;
  }
  if (best < 0) return std::numeric_limits<double>::quiet_NaN();
  double off = 0;
  if (best > 0 && best < 2 * n && prof[best - 1] > 0 && prof[best + 1] > 0)
    off = parabolicPeak(prof[best - 1], prof[best], prof[best + 1]);
  return (best - n + off) * kStepPx;
}

}  // namespace

FitResult fitToEdges(const cv::Mat& gx, const cv::Mat& gy, std::span<const ContourPoint> tmpl, Pose2 start,
                     double scale, const FitParams& params) {
  CV_Assert(gx.type() == CV_32FC1 && gy.type() == CV_32FC1 && gx.size() == gy.size());
  FitResult res;
  res.pose = start;
  Pose2& pose = res.pose;
  auto visit = [&](auto&& fn) {
    const double a = pose.angleDeg * CV_PI / 180.0, c = std::cos(a), s = std::sin(a);
    for (const ContourPoint& p : tmpl) {
      const double px = scale * p.x, py = scale * p.y;
      const double ox = px * c - py * s, oy = px * s + py * c;  // offset from the reference point
      const double nx = p.nx * c - p.ny * s, ny = p.nx * s + p.ny * c;
      const double r = findEdge(gx, gy, pose.x + ox, pose.y + oy, nx, ny, params);
      if (std::isfinite(r)) fn(r, nx, ny, nx * -oy + ny * ox);
    }
  };
  for (int it = 0; it < params.iterations; ++it) {
    cv::Matx33d A = cv::Matx33d::zeros();
    cv::Vec3d b(0, 0, 0);
    int used = 0;
    visit([&](double r, double j0, double j1, double j2) {
      const double w = std::abs(r) <= params.huberPx ? 1.0 : params.huberPx / std::abs(r);
      const cv::Vec3d J(j0, j1, j2);
      A += w * (J * J.t());
      b += w * r * J;
      ++used;
    });
    if (used < 3) break;
    cv::Vec3d d;
    if (!cv::solve(A, b, d, cv::DECOMP_CHOLESKY)) break;
    pose.x += d[0];
    pose.y += d[1];
    pose.angleDeg += d[2] * 180.0 / CV_PI;
    if (std::abs(d[0]) + std::abs(d[1]) < 1e-3 && std::abs(d[2]) < 1e-5) break;
  }
  double ss = 0;
  visit([&](double r, double, double, double) {
    if (std::abs(r) > 1.0) return;
    ++res.inliers;
    ss += r * r;
  });
  res.rmsPx = res.inliers ? std::sqrt(ss / res.inliers) : 0;
  return res;
}

}  // namespace pv::contour
