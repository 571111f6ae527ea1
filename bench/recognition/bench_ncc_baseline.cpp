// The plain OpenCV peer of the recognition: normalized cross-correlation (matchTemplate,
// TM_CCOEFF_NORMED) of each model's top-face appearance rotated in 2-degree steps over the
// whole gray image, no range image. Prints, per scene, its time next to pickvision's detect
// (same process, same images) and the ratio. Usage:
//   bench_ncc_baseline CELL.yaml SCENE_DIR...
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "common/angles.h"
#include "pipeline/detector.h"
#include "pipeline/scene_bundle.h"

namespace {

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// The top face as the camera sees it at one fixed distance (the baseline knows no range):
// a uniform face with a dark border of 4 % on a mid-gray ground, rotated by `deg`.
cv::Mat faceTemplate(double lengthPx, double widthPx, double deg) {
  const int side = static_cast<int>(std::ceil(std::hypot(lengthPx, widthPx))) + 4;
  cv::Mat t(side, side, CV_8U, cv::Scalar(90));
  const cv::RotatedRect r(cv::Point2f(side / 2.0f, side / 2.0f), cv::Size2f(static_cast<float>(lengthPx), static_cast<float>(widthPx)),
                          static_cast<float>(deg));
  cv::Point2f p[4];
  r.points(p);
  std::vector<cv::Point> poly(p, p + 4);
  cv::fillConvexPoly(t, poly, cv::Scalar(60));
  const cv::RotatedRect inner(r.center, r.size * 0.96f, r.angle);
  inner.points(p);
  poly.assign(p, p + 4);
  cv::fillConvexPoly(t, poly, cv::Scalar(170));
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: bench_ncc_baseline CELL.yaml SCENE_DIR...\n");
    return 2;
  }
  auto loaded = pv::loadDetector(argv[1]);
  if (!loaded) {
    std::fprintf(stderr, "%s\n", loaded.error().describe().c_str());
    return 2;
  }
  // One scale for the whole cell, as a 2-D matcher has: the middle of the stack heights.
  const double camZ = loaded->calib.cameraToRobot(2, 3);
  const double distance = camZ - 450.0;
  const double f = loaded->calib.K1(0, 0);
  std::printf("| scene | NCC baseline ms | detect ms | ratio |\n|---|---|---|---|\n");
  double sumBase = 0, sumDet = 0;
  int n = 0;
  for (int i = 2; i < argc; ++i) {
    auto bundle = pv::loadSceneBundle(argv[i]);
    if (!bundle) {
      std::fprintf(stderr, "%s\n", bundle.error().describe().c_str());
      return 1;
    }
    auto t0 = std::chrono::steady_clock::now();
    auto det = loaded->detector->detect(bundle->left, bundle->right, bundle->gray);
    const double detMs = msSince(t0);
    if (!det) {
      std::fprintf(stderr, "%s\n", det.error().describe().c_str());
      return 1;
    }
    t0 = std::chrono::steady_clock::now();
    cv::Mat result;
    int peaks = 0;
    for (const auto& m : loaded->cell.models) {
      const double l = m.sizeMm[0] * f / distance, w = m.sizeMm[1] * f / distance;
      for (double a = 0; a < m.symmetryDeg(); a += 2.0) {
        const cv::Mat t = faceTemplate(l, w, a);
        cv::matchTemplate(bundle->gray, t, result, cv::TM_CCOEFF_NORMED);
        double mx;
        cv::minMaxLoc(result, nullptr, &mx);
        peaks += mx > 0.5;
      }
    }
    const double baseMs = msSince(t0);
    std::printf("| %s | %.0f | %.1f | %.0fx |\n", argv[i], baseMs, detMs, baseMs / detMs);
    std::fflush(stdout);
    sumBase += baseMs;
    sumDet += detMs;
    ++n;
    (void)peaks;
  }
  if (n) std::printf("\nmean: NCC baseline %.0f ms, detect %.1f ms, ratio %.0fx over %d scenes\n", sumBase / n, sumDet / n,
                     sumBase / sumDet, n);
  return 0;
}
