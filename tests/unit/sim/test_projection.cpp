// The rendered geometry against cv::projectPoints with the calibration as written to and read
// back from stereo.yaml: a flat box top (no side faces, black floor, no blur or noise) must
// cover exactly the region projectPoints outlines, to a few hundredths of a pixel.
#include <gtest/gtest.h>

#include <filesystem>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "common/angles.h"
#include "config/calibration.h"
#include "tools/sim/simulator.h"

namespace pv::sim {
namespace {

constexpr double kGain = 200;

CellSimulator cleanSimulator() {
  SimulatorOptions o;
  o.render.blur = false;
  o.render.noise = false;
  o.render.vignetting = false;
  auto sim = CellSimulator::create(o);
  EXPECT_TRUE(sim) << sim.error().message;
  return std::move(*sim);
}

// A white, 0.01 mm thin plate lying on a black floor, seen by the ambient light only.
SimScene plate(cv::Point2d centre, double angleDeg, cv::Vec2d size) {
  SimScene s;
  SimBox b;
  b.solid.centre = centre;
  b.solid.angleRad = deg2rad(angleDeg);
  b.solid.size = cv::Vec3d(size[0], size[1], 0.01);
  b.solid.z0 = 500;
  b.material = Material::kMatte;
  b.albedo = 1.0f;
  s.boxes.push_back(b);
  s.floorAlbedo = 0;
  s.lighting.grayGain = kGain;
  s.lighting.onAmbientGain = kGain;
  s.lighting.projectorGain = 0;
  s.lighting.black = 0;
  return s;
}

struct Moments {
  double area, cx, cy, mu20, mu02, mu11;
};

Moments imageMoments(const cv::Mat& img) {
  const cv::Moments m = cv::moments(img, false);
  return {m.m00 / kGain, m.m10 / m.m00, m.m01 / m.m00, m.mu20 / m.m00, m.mu02 / m.m00, m.mu11 / m.m00};
}

// Moments of the outline that projectPoints draws, densely sampled so its curvature counts.
Moments outlineMoments(const SimScene& s, const cv::Matx33d& K, const cv::Mat& D, const cv::Matx44d& robotToCam) {
  const SolidBox& b = s.boxes[0].solid;
  std::vector<cv::Point3d> pts;
  const double c = std::cos(b.angleRad), sn = std::sin(b.angleRad);
  const double cx[4] = {-1, 1, 1, -1}, cy[4] = {-1, -1, 1, 1};
  constexpr int kSteps = 400;
  for (int e = 0; e < 4; ++e)
    for (int k = 0; k < kSteps; ++k) {
      const double a = double(k) / kSteps;
      const double lx = (cx[e] * (1 - a) + cx[(e + 1) % 4] * a) * b.size[0] / 2;
      const double ly = (cy[e] * (1 - a) + cy[(e + 1) % 4] * a) * b.size[1] / 2;
      const cv::Vec4d p = robotToCam * cv::Vec4d(b.centre.x + c * lx - sn * ly, b.centre.y + sn * lx + c * ly, b.top(), 1);
      pts.emplace_back(p[0], p[1], p[2]);
    }
  std::vector<cv::Point2d> img;
  cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cv::Mat(K), D, img);
  std::vector<cv::Point2f> contour(img.begin(), img.end());
  const cv::Moments m = cv::moments(contour);
  return {m.m00, m.m10 / m.m00, m.m01 / m.m00, m.mu20 / m.m00, m.mu02 / m.m00, m.mu11 / m.m00};
}

void expectSame(const Moments& got, const Moments& want, const std::string& what) {
  SCOPED_TRACE(what);
  EXPECT_NEAR(got.area, want.area, 2e-4 * want.area);
  EXPECT_NEAR(got.cx, want.cx, 0.02);
  EXPECT_NEAR(got.cy, want.cy, 0.02);
  // Second moments fix the outline's extent and orientation; 1e-3 relative ~ 0.05 px of size.
  EXPECT_NEAR(got.mu20, want.mu20, 1e-3 * want.mu20);
  EXPECT_NEAR(got.mu02, want.mu02, 1e-3 * want.mu02);
  EXPECT_NEAR(got.mu11, want.mu11, 1e-3 * (want.mu20 + want.mu02));
}

TEST(SimProjection, RenderedPlateMatchesProjectPointsInBothCameras) {
  const CellSimulator sim = cleanSimulator();
  const auto dir = std::filesystem::path(PV_BINARY_DIR) / "test_sim_projection";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  ASSERT_TRUE(saveCalibration(dir / "stereo.yaml", sim.calibration()));
  auto calib = loadCalibration(dir / "stereo.yaml");
  ASSERT_TRUE(calib) << calib.error().message;
  const cv::Matx44d robotToLeft = calib->cameraToRobot.inv();
  cv::Matx44d leftToRight = cv::Matx44d::eye();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) leftToRight(r, c) = calib->R(r, c);
    leftToRight(r, 3) = calib->T[r];
  }
  // Centre of the view, and out towards the corners where the distortion is strongest.
  const struct {
    cv::Point2d centre;
    double angle;
  } cases[] = {{{0, 0}, 17.0}, {{-520, 330}, -33.0}, {{480, -300}, 61.0}};
  for (const auto& c : cases) {
    const SimScene s = plate(c.centre, c.angle, {300, 200});
    const SceneBundle b = sim.render(s);
    const std::string where = "plate at " + std::to_string(c.centre.x) + "," + std::to_string(c.centre.y);
    expectSame(imageMoments(b.gray), outlineMoments(s, calib->K1, calib->D1, robotToLeft), where + " left");
    expectSame(imageMoments(b.right), outlineMoments(s, calib->K2, calib->D2, leftToRight * robotToLeft),
               where + " right");
  }
}

// The corner itself: edge lines fitted to the sub-pixel crossings of two sides (from the
// coverage along rows) meet where projectPoints puts the corner.
TEST(SimProjection, RenderedCornerLandsWhereProjectPointsSays) {
  const CellSimulator sim = cleanSimulator();
  const SimScene s = plate({-420, 250}, 25.0, {400, 300});
  const cv::Mat img = sim.render(s).gray;
  const StereoCalibration& calib = sim.calibration();
  const SolidBox& b = s.boxes[0].solid;
  const double c = std::cos(b.angleRad), sn = std::sin(b.angleRad);
  auto corner3d = [&](double sx, double sy) {
    const double lx = sx * b.size[0] / 2, ly = sy * b.size[1] / 2;
    return cv::Vec3d(b.centre.x + c * lx - sn * ly, b.centre.y + sn * lx + c * ly, b.top());
  };
  const cv::Matx44d robotToLeft = calib.cameraToRobot.inv();
  auto project = [&](const cv::Vec3d& p) {
    const cv::Vec4d q = robotToLeft * cv::Vec4d(p[0], p[1], p[2], 1);
    std::vector<cv::Point2d> out;
    cv::projectPoints(std::vector<cv::Point3d>{{q[0], q[1], q[2]}}, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0),
                      cv::Mat(calib.K1), calib.D1, out);
    return out[0];
  };
  // The corner of the plate with the smallest image y (its topmost point): both sides that
  // meet there run downwards, one to the left and one to the right.
  cv::Point2d best(0, 1e9);
  for (double sx : {-1.0, 1.0})
    for (double sy : {-1.0, 1.0}) {
      const cv::Point2d p = project(corner3d(sx, sy));
      if (p.y < best.y) best = p;
    }
  // For each row below the corner the plate covers one run of pixels; its leftmost and
  // rightmost sub-pixel boundaries follow from the partial coverage of the end pixels.
  std::vector<cv::Point2f> leftEdge, rightEdge;
  const int y0 = static_cast<int>(std::ceil(best.y)) + 10;
  for (int y = y0; y < y0 + 40; ++y) {
    const uchar* row = img.ptr<uchar>(y);
    int first = -1, last = -1;
    for (int x = 0; x < img.cols; ++x)
      if (row[x] > 0) {
        if (first < 0) first = x;
        last = x;
      }
    ASSERT_GE(first, 0);
    double sumLeft = 0, sumRight = 0;  // coverage of the end regions (up to 6 px each)
    for (int x = first; x < first + 6; ++x) sumLeft += row[x] / kGain;
    for (int x = last - 5; x <= last; ++x) sumRight += row[x] / kGain;
    leftEdge.emplace_back(static_cast<float>(first + 5.5 - sumLeft), static_cast<float>(y));
    rightEdge.emplace_back(static_cast<float>(last - 5.5 + sumRight), static_cast<float>(y));
  }
  cv::Vec4f l1, l2;
  cv::fitLine(leftEdge, l1, cv::DIST_L2, 0, 1e-6, 1e-6);
  cv::fitLine(rightEdge, l2, cv::DIST_L2, 0, 1e-6, 1e-6);
  // Intersection of p1 + a d1 and p2 + b d2.
  const cv::Point2d d1(l1[0], l1[1]), p1(l1[2], l1[3]), d2(l2[0], l2[1]), p2(l2[2], l2[3]);
  const double det = d1.x * (-d2.y) - d1.y * (-d2.x);
  const double a = ((p2.x - p1.x) * (-d2.y) - (p2.y - p1.y) * (-d2.x)) / det;
  const cv::Point2d corner = p1 + a * d1;
  EXPECT_NEAR(corner.x, best.x, 0.1);
  EXPECT_NEAR(corner.y, best.y, 0.1);
}

}  // namespace
}  // namespace pv::sim
