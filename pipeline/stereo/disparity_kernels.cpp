#include "pipeline/stereo/disparity_kernels.h"

#include <cmath>
#include <cstdlib>
#include <limits>

#include <opencv2/calib3d.hpp>

namespace pv {

void toEightBit(const cv::Mat& src, double fullScale, cv::Mat& dst) {
  CV_Assert(dst.size() == src.size() && dst.type() == CV_8UC1);
  if (src.depth() == CV_8U) {
    src.copyTo(dst);
    return;
  }
  src.convertTo(dst, CV_8U, 255.0 / fullScale);
}

void leftRightCheck(cv::Mat& left16, const cv::Mat& right16, int maxDiff16, int invalid16, int rightKnownEnd) {
  CV_Assert(left16.type() == CV_16SC1 && right16.type() == CV_16SC1 && left16.size() == right16.size());
  const int w = left16.cols;
  for (int y = 0; y < left16.rows; ++y) {
    short* l = left16.ptr<short>(y);
    const short* r = right16.ptr<short>(y);
    for (int x = 0; x < w; ++x) {
      const int d = l[x];
      if (d == invalid16) continue;
      // Nearest right pixel of the match: x - d/16, rounded.
      const int xr = x - ((d + 8) >> 4);
      if (xr >= rightKnownEnd && xr < w) continue;
      if (xr < 0 || xr >= w || r[xr] == invalid16 || std::abs(r[xr] - d) > maxDiff16) l[x] = static_cast<short>(invalid16);
    }
  }
}

void leftRightCheckReference(cv::Mat& left16, const cv::Mat& right16, int maxDiff16, int invalid16,
                             int rightKnownEnd) {
  cv::Mat out = left16.clone();
  for (int y = 0; y < left16.rows; ++y)
    for (int x = 0; x < left16.cols; ++x) {
      const short d = left16.at<short>(y, x);
      if (d == invalid16) continue;
      const int xr = x - static_cast<int>(std::floor(d / 16.0 + 0.5));
      bool ok = xr >= 0 && xr < left16.cols;
      if (ok && xr >= rightKnownEnd) continue;
      if (ok) {
        const short dr = right16.at<short>(y, xr);
        ok = dr != invalid16 && std::abs(dr - d) <= maxDiff16;
      }
      if (!ok) out.at<short>(y, x) = static_cast<short>(invalid16);
    }
  out.copyTo(left16);
}

void maskOutsideField(cv::Mat& disp16, const cv::Mat& leftInside, const cv::Mat& rightInside, int invalid16) {
  CV_Assert(disp16.type() == CV_16SC1 && leftInside.type() == CV_8UC1 && rightInside.type() == CV_8UC1 &&
            leftInside.size() == disp16.size() && rightInside.size() == disp16.size());
  const int w = disp16.cols;
  for (int y = 0; y < disp16.rows; ++y) {
    short* d = disp16.ptr<short>(y);
    const uint8_t* l = leftInside.ptr<uint8_t>(y);
    const uint8_t* r = rightInside.ptr<uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      if (d[x] == invalid16) continue;
      const int xr = x - ((d[x] + 8) >> 4);
      if (!l[x] || xr < 0 || xr >= w || !r[xr]) d[x] = static_cast<short>(invalid16);
    }
  }
}

size_t disparityToFloat(const cv::Mat& src16, int minValid16, float offset, cv::Mat& dst) {
  CV_Assert(src16.type() == CV_16SC1 && dst.type() == CV_32FC1 && dst.size() == src16.size());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  size_t valid = 0;
  for (int y = 0; y < src16.rows; ++y) {
    const short* s = src16.ptr<short>(y);
    float* d = dst.ptr<float>(y);
    for (int x = 0; x < src16.cols; ++x) {
      const bool ok = s[x] >= minValid16;
      d[x] = ok ? s[x] * (1.0f / 16) + offset : nan;
      valid += ok;
    }
  }
  return valid;
}

size_t countFinite(const cv::Mat& f32) {
  CV_Assert(f32.type() == CV_32FC1);
  size_t n = 0;
  for (int y = 0; y < f32.rows; ++y) {
    const float* p = f32.ptr<float>(y);
    for (int x = 0; x < f32.cols; ++x) n += !std::isnan(p[x]);
  }
  return n;
}

void disparityToPoints(const cv::Mat& disp, const PointsGeometry& g, cv::Mat& points) {
  CV_Assert(disp.type() == CV_32FC1 && points.type() == CV_32FC3 && points.size() == disp.size());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const cv::Matx33f M(g.rectToRaw);
  // Per cell: Z = fB/d and the raw-frame point = Z * M (u', v', 1) with u' = (u-cx)/fx, so
  // M * (u', v', 1) is linear in u along a row: start + u * step.
  const float fb = static_cast<float>(g.fx * g.baselineMm);
  const cv::Vec3f stepU = cv::Vec3f(M(0, 0), M(1, 0), M(2, 0)) * static_cast<float>(1 / g.fx);
  for (int v = 0; v < disp.rows; ++v) {
    const float* d = disp.ptr<float>(v);
    cv::Vec3f* p = points.ptr<cv::Vec3f>(v);
    const cv::Vec3f rowStart =
        M * cv::Vec3f(static_cast<float>(-g.cx / g.fx), static_cast<float>((v - g.cy) / g.fy), 1.0f);
    for (int u = 0; u < disp.cols; ++u) {
      if (!(d[u] > 0)) {
        p[u] = cv::Vec3f(nan, nan, nan);
        continue;
      }
      const float z = fb / d[u];
      p[u] = (rowStart + stepU * static_cast<float>(u)) * z;
    }
  }
}

void disparityToPointsReference(const cv::Mat& disp, const PointsGeometry& g, cv::Mat& points) {
  // Q of cv::stereoRectify for equal principal points, with the grid's own fy.
  cv::Mat Q = (cv::Mat_<double>(4, 4) << 1, 0, 0, -g.cx, 0, g.fx / g.fy, 0, -g.cy * g.fx / g.fy, 0, 0, 0, g.fx,
               0, 0, 1 / g.baselineMm, 0);
  cv::Mat xyz;
  cv::reprojectImageTo3D(disp, xyz, Q, false, CV_32F);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < disp.rows; ++v)
    for (int u = 0; u < disp.cols; ++u) {
      const float d = disp.at<float>(v, u);
      if (!(d > 0)) {
        points.at<cv::Vec3f>(v, u) = cv::Vec3f(nan, nan, nan);
        continue;
      }
      const cv::Vec3d r = g.rectToRaw * cv::Vec3d(xyz.at<cv::Vec3f>(v, u));
      points.at<cv::Vec3f>(v, u) = cv::Vec3f(r);
    }
}

}  // namespace pv
