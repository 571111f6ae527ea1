#include "pipeline/position/top_view.h"

#include <algorithm>

#include <opencv2/calib3d.hpp>

namespace pv::position {
namespace {

// OpenCV's projection model (cv::projectPoints with zero rvec/tvec) for a camera-frame point:
// radial k1..k6, tangential p1 p2, thin prism s1..s4. cv::projectPoints allocates its scratch
// matrices on every call; this runs per candidate and per lattice point, so it must not.
// Sensor tilt (14 coefficients with a non-zero tau) is left to OpenCV.
cv::Point2d projectCamPoint(const CameraModel& cam, const cv::Point3d& p) {
  double k[14] = {};
  const int n = static_cast<int>(std::min<size_t>(cam.D.total(), 14));
  for (int i = 0; i < n; ++i) k[i] = cam.D.depth() == CV_32F ? cam.D.ptr<float>()[i] : cam.D.ptr<double>()[i];
  if (k[12] != 0 || k[13] != 0) {
    std::vector<cv::Point3d> obj{p};
    std::vector<cv::Point2d> img;
    cv::projectPoints(obj, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cam.K, cam.D, img);
    return img[0];
  }
  const double iz = p.z != 0 ? 1.0 / p.z : 1.0, x = p.x * iz, y = p.y * iz;
  const double r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
  const double radial = (1 + k[0] * r2 + k[1] * r4 + k[4] * r6) / (1 + k[5] * r2 + k[6] * r4 + k[7] * r6);
  const double xd = x * radial + 2 * k[2] * x * y + k[3] * (r2 + 2 * x * x) + k[8] * r2 + k[9] * r4;
  const double yd = y * radial + k[2] * (r2 + 2 * y * y) + 2 * k[3] * x * y + k[10] * r2 + k[11] * r4;
  return {cam.K(0, 0) * xd + cam.K(0, 2), cam.K(1, 1) * yd + cam.K(1, 2)};
}

}  // namespace

void topViewMaps(const TopView& view, const CameraModel& cam, int step, cv::Mat& mapx, cv::Mat& mapy,
                 std::vector<cv::Point3d>& obj, std::vector<cv::Point2d>& img) {
  const int gw = (view.size.width - 1) / step + 2, gh = (view.size.height - 1) / step + 2;
  obj.resize(static_cast<size_t>(gw) * gh);
  const cv::Matx44d& T = cam.robotToCam;
  for (int gj = 0; gj < gh; ++gj)
    for (int gi = 0; gi < gw; ++gi) {
      const cv::Point2d p = view.toRobot(gi * step, gj * step);
      const cv::Vec4d c = T * cv::Vec4d(p.x, p.y, view.z, 1.0);
      obj[gj * gw + gi] = cv::Point3d(c[0], c[1], c[2]);
    }
  img.resize(obj.size());
  for (size_t k = 0; k < obj.size(); ++k) img[k] = projectCamPoint(cam, obj[k]);
  mapx.create(view.size, CV_32F);
  mapy.create(view.size, CV_32F);
  // Bilinear between the projected grid points: per row, the grid's column of points
  // interpolated to the row first, then a linear run between each pair of them.
  for (int j = 0; j < view.size.height; ++j) {
    const int gj = j / step;
    const double fy = static_cast<double>(j - gj * step) / step;
    float* mx = mapx.ptr<float>(j);
    float* my = mapy.ptr<float>(j);
    const cv::Point2d* upper = &img[static_cast<size_t>(gj) * gw];
    const cv::Point2d* lower = upper + gw;
    cv::Point2d left = upper[0] + fy * (lower[0] - upper[0]);
    for (int gi = 0; gi * step < view.size.width; ++gi) {
      const cv::Point2d right = upper[gi + 1] + fy * (lower[gi + 1] - upper[gi + 1]);
      const cv::Point2d d = (right - left) / step;
      const int i0 = gi * step, i1 = std::min(view.size.width, i0 + step);
      for (int i = i0; i < i1; ++i) {
        const double f = i - i0;
        mx[i] = static_cast<float>(left.x + f * d.x);
        my[i] = static_cast<float>(left.y + f * d.y);
      }
      left = right;
    }
  }
}

cv::Point2d projectToImage(const CameraModel& cam, const cv::Point3d& robot) {
  const cv::Vec4d c = cam.robotToCam * cv::Vec4d(robot.x, robot.y, robot.z, 1.0);
  return projectCamPoint(cam, cv::Point3d(c[0], c[1], c[2]));
}

}  // namespace pv::position
