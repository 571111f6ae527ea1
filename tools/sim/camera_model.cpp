#include "tools/sim/camera_model.h"

#include <cmath>

#include "common/angles.h"

namespace pv::sim {
namespace {

// Beyond this normalized radius (45 degrees off axis) the polynomial model is not used: the
// simulated lenses never see that far, and high-order terms could fold points back in.
constexpr double kMaxRadius2 = 1.0;

cv::Matx33d rotX(double a) {
  const double c = std::cos(a), s = std::sin(a);
  return {1, 0, 0, 0, c, -s, 0, s, c};
}
cv::Matx33d rotY(double a) {
  const double c = std::cos(a), s = std::sin(a);
  return {c, 0, s, 0, 1, 0, -s, 0, c};
}
cv::Matx33d rotZ(double a) {
  const double c = std::cos(a), s = std::sin(a);
  return {c, -s, 0, s, c, 0, 0, 0, 1};
}

// Camera axes of a camera looking straight down: image x = robot x, image y = robot -y.
const cv::Matx33d kLookDown(1, 0, 0, 0, -1, 0, 0, 0, -1);

}  // namespace

cv::Point2d distortNormalized(const cv::Point2d& p, const cv::Vec<double, 5>& d) {
  const double x = p.x, y = p.y, r2 = x * x + y * y;
  const double radial = 1 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
  return {x * radial + 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x),
          y * radial + d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y};
}

cv::Point2d undistortNormalized(const cv::Point2d& target, const cv::Vec<double, 5>& d) {
  cv::Point2d p = target;
  for (int it = 0; it < 30; ++it) {
    const double x = p.x, y = p.y, r2 = x * x + y * y;
    const double radial = 1 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
    const double dr = d[0] + 2 * d[1] * r2 + 3 * d[4] * r2 * r2;  // d radial / d r2
    const cv::Point2d f = distortNormalized(p, d) - target;
    const double a = radial + 2 * x * x * dr + 2 * d[2] * y + 6 * d[3] * x;
    const double b = 2 * x * y * dr + 2 * d[2] * x + 2 * d[3] * y;
    const double c = 2 * x * y * dr + 2 * d[2] * x + 2 * d[3] * y;
    const double e = radial + 2 * y * y * dr + 6 * d[2] * y + 2 * d[3] * x;
    const double det = a * e - b * c;
    if (std::abs(det) < 1e-12) break;
    const cv::Point2d step((e * f.x - b * f.y) / det, (a * f.y - c * f.x) / det);
    p -= step;
    if (std::abs(step.x) + std::abs(step.y) < 1e-15) break;
  }
  return p;
}

cv::Point2d CameraModel::project(const cv::Vec3d& robot, bool* inFront) const {
  const cv::Vec3d c = toCamera(robot);
  const bool front = c[2] > 1e-6 && (c[0] * c[0] + c[1] * c[1]) < kMaxRadius2 * c[2] * c[2];
  if (inFront) *inFront = front;
  if (!front) return {0, 0};
  const cv::Point2d q = distortNormalized({c[0] / c[2], c[1] / c[2]}, dist);
  return {K(0, 0) * q.x + K(0, 1) * q.y + K(0, 2), K(1, 1) * q.y + K(1, 2)};
}

cv::Vec3d CameraModel::rayThrough(double u, double v) const {
  const double yd = (v - K(1, 2)) / K(1, 1);
  const double xd = (u - K(0, 2) - K(0, 1) * yd) / K(0, 0);
  const cv::Point2d n = undistortNormalized({xd, yd}, dist);
  return camToRobot * cv::Vec3d(n.x, n.y, 1.0);
}

cv::Mat cornerRayMap(const CameraModel& cam) {
  cv::Mat map(cam.size.height + 1, cam.size.width + 1, CV_32FC2);
  for (int j = 0; j <= cam.size.height; ++j) {
    auto* row = map.ptr<cv::Vec2f>(j);
    const double yd = (j - 0.5 - cam.K(1, 2)) / cam.K(1, 1);
    for (int i = 0; i <= cam.size.width; ++i) {
      const double xd = (i - 0.5 - cam.K(0, 2) - cam.K(0, 1) * yd) / cam.K(0, 0);
      const cv::Point2d n = undistortNormalized({xd, yd}, cam.dist);
      row[i] = cv::Vec2f(static_cast<float>(n.x), static_cast<float>(n.y));
    }
  }
  return map;
}

Rig buildRig(const RigOptions& o) {
  Rig rig;
  const double scale = o.imageSize.width / 1280.0;
  const double f = o.focalPx * scale;
  const double w = o.imageSize.width, h = o.imageSize.height;
  const cv::Matx33d yaw = rotZ(deg2rad(o.rigYawDeg));
  const cv::Vec3d rigCentre = o.rigOffsetMm + cv::Vec3d(0, 0, o.heightMm);
  const double toe = deg2rad(o.toeInDeg);

  // Slightly different lenses and a small assembly error of the right camera, so that
  // nothing downstream can rely on an idealised, symmetric rig.
  rig.left.size = o.imageSize;
  rig.left.K = cv::Matx33d(f, 0, w / 2 + 3.2 * scale, 0, f * 1.0004, h / 2 - 2.9 * scale, 0, 0, 1);
  rig.left.dist = o.distLeft;
  rig.left.camToRobot = yaw * kLookDown * rotY(toe);
  rig.left.centre = rigCentre + yaw * cv::Vec3d(-o.baselineMm / 2, 0, 0);

  rig.right.size = o.imageSize;
  rig.right.K = cv::Matx33d(f * 1.0021, 0, w / 2 - 4.1 * scale, 0, f * 1.0018, h / 2 + 2.6 * scale, 0, 0, 1);
  rig.right.dist = o.distRight;
  rig.right.camToRobot = yaw * kLookDown * rotY(-toe) * rotX(deg2rad(0.15)) * rotZ(deg2rad(0.25));
  rig.right.centre = rigCentre + yaw * cv::Vec3d(o.baselineMm / 2, 0.8, -1.1);

  const double fp = (o.patternCells.width / 2.0) * o.heightMm / o.projectorHalfFovMm;
  rig.projector.size = o.patternCells;
  rig.projector.K = cv::Matx33d(fp, 0, (o.patternCells.width - 1) / 2.0, 0, fp, (o.patternCells.height - 1) / 2.0,
                                0, 0, 1);
  rig.projector.camToRobot = yaw * kLookDown;
  rig.projector.centre = rigCentre + yaw * o.projectorOffsetMm;

  StereoCalibration& c = rig.calibration;
  c.imageSize = o.imageSize;
  c.K1 = rig.left.K;
  c.K2 = rig.right.K;
  c.D1 = cv::Mat(1, 5, CV_64F);
  c.D2 = cv::Mat(1, 5, CV_64F);
  for (int i = 0; i < 5; ++i) {
    c.D1.at<double>(i) = rig.left.dist[i];
    c.D2.at<double>(i) = rig.right.dist[i];
  }
  c.R = rig.right.camToRobot.t() * rig.left.camToRobot;
  c.T = rig.right.camToRobot.t() * (rig.left.centre - rig.right.centre);
  const cv::Matx33d& Rl = rig.left.camToRobot;
  const cv::Vec3d& t = rig.left.centre;
  c.cameraToRobot = cv::Matx44d(Rl(0, 0), Rl(0, 1), Rl(0, 2), t[0], Rl(1, 0), Rl(1, 1), Rl(1, 2), t[1], Rl(2, 0),
                                Rl(2, 1), Rl(2, 2), t[2], 0, 0, 0, 1);
  return rig;
}

}  // namespace pv::sim
