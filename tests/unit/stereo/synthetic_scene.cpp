#include "tests/unit/stereo/synthetic_scene.h"

#include <cmath>
#include <random>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace pv::synth {
namespace {

// Nearest surface along C + t * d (d.z > 0): box tops first, the floor otherwise.
cv::Vec3d hit(const Scene& s, const cv::Vec3d& c, const cv::Vec3d& d) {
  double bestT = (s.floorZ - c[2]) / d[2];
  for (const auto& b : s.boxes) {
    const double t = (b.z - c[2]) / d[2];
    if (t <= 0 || t >= bestT) continue;
    const cv::Vec3d p = c + t * d;
    if (b.xy.contains(cv::Point2d(p[0], p[1]))) bestT = t;
  }
  return c + bestT * d;
}

// Per-pixel (supersampled) ray directions of one camera in its own frame.
cv::Mat rays(const cv::Matx33d& K, const cv::Mat& D, cv::Size size, int ss) {
  std::vector<cv::Point2f> px;
  px.reserve(static_cast<size_t>(size.area()) * ss * ss);
  for (int y = 0; y < size.height; ++y)
    for (int sy = 0; sy < ss; ++sy)
      for (int x = 0; x < size.width; ++x)
        for (int sx = 0; sx < ss; ++sx)
          px.emplace_back(static_cast<float>(x - 0.5 + (sx + 0.5) / ss), static_cast<float>(y - 0.5 + (sy + 0.5) / ss));
  cv::Mat norm;
  cv::undistortPoints(px, norm, cv::Mat(K), D);
  return norm.reshape(2, size.height * ss);  // rows: y*ss+sy, cols: x*ss+sx
}

}  // namespace

StereoCalibration makeRig(const RigOptions& o) {
  StereoCalibration c;
  c.imageSize = o.size;
  const double cx = (o.size.width - 1) / 2.0, cy = (o.size.height - 1) / 2.0;
  c.K1 = cv::Matx33d(o.focalPx, 0, cx + 7.5, 0, o.focalPx * 1.001, cy - 4.25, 0, 0, 1);
  c.K2 = cv::Matx33d(o.focalPx * 0.998, 0, cx - 5.5, 0, o.focalPx * 0.999, cy + 3.0, 0, 0, 1);
  if (o.distortion) {
    c.D1 = (cv::Mat_<double>(1, 5) << -0.12, 0.08, 0.0007, -0.0005, 0);
    c.D2 = (cv::Mat_<double>(1, 5) << -0.10, 0.06, -0.0004, 0.0006, 0);
  }
  // Right camera at +x, yawed toward the left optical axis, with a little roll/pitch.
  const double a = o.convergeDeg * CV_PI / 180;  // R^T z = (-sin a, 0, cos a): looks toward -x
  cv::Mat rvec = (cv::Mat_<double>(3, 1) << 0.004, a, 0.003), Rm;
  cv::Rodrigues(rvec, Rm);
  c.R = cv::Matx33d(Rm);
  const cv::Vec3d centre(o.baselineMm, 2.0, -1.5);
  c.T = -(c.R * centre);
  return c;
}

Pair render(const StereoCalibration& calib, const Scene& scene, const RenderOptions& o) {
  const int ss = std::max(1, o.supersample);
  const cv::Size size = calib.imageSize;
  // Projector pattern: random binary cells, sampled bilinearly (soft dots).
  const int n = static_cast<int>(std::ceil(1.4 / o.dotRad));
  cv::Mat pattern(n, n, CV_32F);
  std::mt19937_64 rng(o.seed);
  std::bernoulli_distribution dot(0.5);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) pattern.at<float>(y, x) = dot(rng) ? 1.f : 0.f;
  const cv::Vec3d projector = -(calib.R.t() * calib.T) * 0.5;  // midway between the centres
  std::normal_distribution<double> noise(0, o.noise);
  Pair out;
  for (int cam = 0; cam < 2; ++cam) {
    const cv::Matx33d& K = cam == 0 ? calib.K1 : calib.K2;
    const cv::Mat& D = cam == 0 ? calib.D1 : calib.D2;
    const cv::Matx33d toLeft = cam == 0 ? cv::Matx33d::eye() : calib.R.t();
    const cv::Vec3d centre = cam == 0 ? cv::Vec3d() : -(calib.R.t() * calib.T);
    const cv::Mat r = rays(K, D, size, ss);
    cv::Mat img(size, CV_32F);
    for (int y = 0; y < size.height; ++y)
      for (int x = 0; x < size.width; ++x) {
        double sum = 0;
        for (int sy = 0; sy < ss; ++sy)
          for (int sx = 0; sx < ss; ++sx) {
            const cv::Vec2f q = r.at<cv::Vec2f>(y * ss + sy, x * ss + sx);
            const cv::Vec3d d = toLeft * cv::Vec3d(q[0], q[1], 1);
            const cv::Vec3d p = hit(scene, centre, d) - projector;
            const double u = (p[0] / p[2] + 0.7) / o.dotRad, v = (p[1] / p[2] + 0.7) / o.dotRad;
            const int iu = static_cast<int>(std::floor(u)), iv = static_cast<int>(std::floor(v));
            if (iu < 0 || iv < 0 || iu + 1 >= n || iv + 1 >= n) continue;
            const double fu = u - iu, fv = v - iv;
            sum += (1 - fv) * ((1 - fu) * pattern.at<float>(iv, iu) + fu * pattern.at<float>(iv, iu + 1)) +
                   fv * ((1 - fu) * pattern.at<float>(iv + 1, iu) + fu * pattern.at<float>(iv + 1, iu + 1));
          }
        img.at<float>(y, x) = static_cast<float>(40 + 170 * sum / (ss * ss) + noise(rng));
      }
    cv::Mat& dst = cam == 0 ? out.left : out.right;
    if (o.sixteenBit)
      img.convertTo(dst, CV_16U, 16.0);  // 12-bit range
    else
      img.convertTo(dst, CV_8U);
  }
  return out;
}

Hit trace(const StereoCalibration& calib, const Scene& scene, const cv::Vec3d& ray, double margin) {
  Hit h;
  h.point = hit(scene, cv::Vec3d(), ray);
  for (size_t i = 0; i < scene.boxes.size(); ++i) {
    const auto& b = scene.boxes[i];
    if (std::abs(b.z - h.point[2]) > 1e-6 || !b.xy.contains(cv::Point2d(h.point[0], h.point[1]))) continue;
    h.box = static_cast<int>(i);
    h.edgeDist = std::min({h.point[0] - b.xy.x, b.xy.x + b.xy.width - h.point[0], h.point[1] - b.xy.y,
                           b.xy.y + b.xy.height - h.point[1]});
  }
  std::vector<cv::Point3d> obj{cv::Point3d(h.point)};
  std::vector<cv::Point2d> img;
  cv::Mat rvec;
  cv::Rodrigues(cv::Mat(calib.R), rvec);
  cv::projectPoints(obj, rvec, cv::Mat(calib.T), cv::Mat(calib.K2), calib.D2, img);
  const cv::Vec3d inRight = calib.R * h.point + calib.T;
  h.seenByRight = inRight[2] > 0 && img[0].x >= margin && img[0].y >= margin &&
                  img[0].x <= calib.imageSize.width - 1 - margin && img[0].y <= calib.imageSize.height - 1 - margin;
  return h;
}

}  // namespace pv::synth
