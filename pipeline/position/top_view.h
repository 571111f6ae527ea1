#pragma once
// Metric top view of a horizontal robot plane seen by the raw (distorted) left camera: the
// remap that undistorts the gray image and applies the homography of the plane z = h, so that
// a box top at that height appears as an exact rectangle of the model's size.

#include <vector>

#include <opencv2/core.hpp>

namespace pv::position {

// Pixel (i, j) of the view is the robot point (x0 + i * pxMm, y0 + j * pxMm, z): the view's
// x axis is robot x, its row axis robot y, so an equation (2) angle in it is a robot rz.
struct TopView {
  double x0 = 0, y0 = 0, pxMm = 1, z = 0;
  cv::Size size;
  cv::Point2d toRobot(double i, double j) const { return {x0 + i * pxMm, y0 + j * pxMm}; }
  cv::Point2d toPixel(double x, double y) const { return {(x - x0) / pxMm, (y - y0) / pxMm}; }
};

// The left camera as the positioning sees it.
struct CameraModel {
  cv::Matx33d K;
  cv::Mat D;                  // distortion, any OpenCV model
  cv::Matx44d robotToCam;     // inverse of camera_to_robot
  cv::Point3d centreInRobot;  // optical centre, robot frame
};

// Remap tables (CV_32F) from the view into the raw image: exact projection (with distortion)
// on a lattice every `step` pixels, bilinear in between (the error is far below 0.01 px for
// lens distortion). `obj`/`img` are scratch, reused.
void topViewMaps(const TopView& view, const CameraModel& cam, int step, cv::Mat& mapx, cv::Mat& mapy,
                 std::vector<cv::Point3d>& obj, std::vector<cv::Point2d>& img);

// Raw image pixel of a robot point.
cv::Point2d projectToImage(const CameraModel& cam, const cv::Point3d& robot);

}  // namespace pv::position
