#include "pipeline/position/top_view.h"

#include <opencv2/calib3d.hpp>

namespace pv::position {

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
  cv::projectPoints(obj, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cam.K, cam.D, img);
  mapx.create(view.size, CV_32F);
  mapy.create(view.size, CV_32F);
  for (int j = 0; j < view.size.height; ++j) {
    const int gj = j / step;
    const double fy = static_cast<double>(j - gj * step) / step;
    float* mx = mapx.ptr<float>(j);
    float* my = mapy.ptr<float>(j);
    for (int i = 0; i < view.size.width; ++i) {
      const int gi = i / step;
      const double fx = static_cast<double>(i - gi * step) / step;
      const cv::Point2d& a = img[gj * gw + gi];
      const cv::Point2d& b = img[gj * gw + gi + 1];
      const cv::Point2d& c = img[(gj + 1) * gw + gi];
      const cv::Point2d& d = img[(gj + 1) * gw + gi + 1];
      const cv::Point2d top = a + fx * (b - a), bottom = c + fx * (d - c);
      const cv::Point2d q = top + fy * (bottom - top);
      mx[i] = static_cast<float>(q.x);
      my[i] = static_cast<float>(q.y);
    }
  }
}

cv::Point2d projectToImage(const CameraModel& cam, const cv::Point3d& robot) {
  const cv::Vec4d c = cam.robotToCam * cv::Vec4d(robot.x, robot.y, robot.z, 1.0);
  std::vector<cv::Point3d> obj{cv::Point3d(c[0], c[1], c[2])};
  std::vector<cv::Point2d> img;
  cv::projectPoints(obj, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cam.K, cam.D, img);
  return img[0];
}

}  // namespace pv::position
