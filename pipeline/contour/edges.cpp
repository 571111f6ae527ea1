// Direction-coded edge image and its dilation (fast paths and their references).
#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "pipeline/contour/contour.h"

namespace pv::contour {
namespace {

constexpr float kTan22 = 0.41421356f;  // tan(22.5 degrees)
constexpr float kTan67 = 2.41421356f;  // tan(67.5 degrees)

inline float magSq(float gx, float gy) { return gx * gx + gy * gy; }

// Offsets of the two neighbours across an edge of the given code (the gradient line).
inline void acrossNeighbours(int code, int& ox, int& oy) {
  switch (code & 3) {
    case 0: ox = 1; oy = 0; break;
    case 1: ox = 1; oy = 1; break;
    case 2: ox = 0; oy = 1; break;
    default: ox = -1; oy = 1; break;
  }
}

float pixelAt(const cv::Mat& img, int y, int x) {
  return img.depth() == CV_8U ? static_cast<float>(img.at<std::uint8_t>(y, x))
                              : static_cast<float>(img.at<std::uint16_t>(y, x));
}

// 3x3 Sobel gradients with a replicated border, exact for 8- and 16-bit input (the same
// values as cv::Sobel(..., CV_32F, 1, 0 / 0, 1, 3, 1, 0, BORDER_REPLICATE)). cv::Sobel builds
// a filter engine on every call; this writes only into gx and gy.
template <class T>
void sobel3x3(const cv::Mat& gray, cv::Mat& gx, cv::Mat& gy) {
  const int rows = gray.rows, cols = gray.cols;
  gx.create(gray.size(), CV_32F);
  gy.create(gray.size(), CV_32F);
  for (int y = 0; y < rows; ++y) {
    const T* a = gray.ptr<T>(std::max(y - 1, 0));
    const T* b = gray.ptr<T>(y);
    const T* c = gray.ptr<T>(std::min(y + 1, rows - 1));
    float* ox = gx.ptr<float>(y);
    float* oy = gy.ptr<float>(y);
    auto at = [&](const T* row, int x) { return static_cast<float>(row[std::clamp(x, 0, cols - 1)]); };
    auto one = [&](int x) {
      ox[x] = (at(a, x + 1) + 2 * at(b, x + 1) + at(c, x + 1)) - (at(a, x - 1) + 2 * at(b, x - 1) + at(c, x - 1));
      oy[x] = (at(c, x - 1) + 2 * at(c, x) + at(c, x + 1)) - (at(a, x - 1) + 2 * at(a, x) + at(a, x + 1));
    };
    one(0);
    for (int x = 1; x < cols - 1; ++x) {  // interior: no clamping, vectorised by the compiler
      ox[x] = (static_cast<float>(a[x + 1]) + 2 * static_cast<float>(b[x + 1]) + static_cast<float>(c[x + 1])) -
              (static_cast<float>(a[x - 1]) + 2 * static_cast<float>(b[x - 1]) + static_cast<float>(c[x - 1]));
      oy[x] = (static_cast<float>(c[x - 1]) + 2 * static_cast<float>(c[x]) + static_cast<float>(c[x + 1])) -
              (static_cast<float>(a[x - 1]) + 2 * static_cast<float>(a[x]) + static_cast<float>(a[x + 1]));
    }
    if (cols > 1) one(cols - 1);
  }
}

}  // namespace

int directionCode(float gx, float gy) {
  const float ax = std::abs(gx), ay = std::abs(gy);
  if (ay <= ax * kTan22) return gx >= 0 ? 0 : 4;
  if (ay >= ax * kTan67) return gy >= 0 ? 2 : 6;
  if (gx > 0) return gy > 0 ? 1 : 7;
  return gy > 0 ? 3 : 5;
}

int directionCodeOfAngle(double deg) {
  const double r = deg * CV_PI / 180.0;
  return directionCode(static_cast<float>(std::cos(r)), static_cast<float>(std::sin(r)));
}

std::uint8_t MatchRule::accept(int code) const {
  std::uint8_t m = 0;
  const int tol = std::clamp(codeTolerance, 0, 3);
  for (int d = -tol; d <= tol; ++d) {
    m |= codeBit(code + d + 8);
    if (ignorePolarity) m |= codeBit(code + d + 12);
  }
  return m;
}

void sobelGradients(const cv::Mat& gray, cv::Mat& gx, cv::Mat& gy) {
  CV_Assert(gray.type() == CV_8UC1 || gray.type() == CV_16UC1);
  if (gray.depth() == CV_8U) sobel3x3<std::uint8_t>(gray, gx, gy);
  else sobel3x3<std::uint16_t>(gray, gx, gy);
}

void edgeCodesFromGradients(const cv::Mat& gx, const cv::Mat& gy, float minMagnitude, bool thin, cv::Mat& codes) {
  CV_Assert(gx.type() == CV_32FC1 && gy.type() == CV_32FC1 && gx.size() == gy.size());
  codes.create(gx.size(), CV_8UC1);
  codes = cv::Scalar::all(0);  // not setTo(): Mat::setTo allocates a scratch block per call
  const float thr = minMagnitude * minMagnitude;
  const int rows = gx.rows, cols = gx.cols;
  for (int y = 1; y < rows - 1; ++y) {
    const float* px = gx.ptr<float>(y);
    const float* py = gy.ptr<float>(y);
    std::uint8_t* out = codes.ptr<std::uint8_t>(y);
    for (int x = 1; x < cols - 1; ++x) {
      const float m = magSq(px[x], py[x]);
      if (m < thr || m == 0) continue;
      const int code = directionCode(px[x], py[x]);
      if (thin) {
        int ox, oy;
        acrossNeighbours(code, ox, oy);
        const float* ax = gx.ptr<float>(y + oy) + x + ox;
        const float* ay = gy.ptr<float>(y + oy) + x + ox;
        const float* bx = gx.ptr<float>(y - oy) + x - ox;
        const float* by = gy.ptr<float>(y - oy) + x - ox;
        if (!(m > magSq(*bx, *by) && m >= magSq(*ax, *ay))) continue;
      }
      out[x] = codeBit(code);
    }
  }
}

void computeEdgeCodes(const cv::Mat& gray, float minMagnitude, bool thin, cv::Mat& gx, cv::Mat& gy,
                      cv::Mat& codes) {
  sobelGradients(gray, gx, gy);
  edgeCodesFromGradients(gx, gy, minMagnitude, thin, codes);
}

void computeEdgeCodesRef(const cv::Mat& gray, float minMagnitude, bool thin, cv::Mat& gx, cv::Mat& gy,
                         cv::Mat& codes) {
  CV_Assert(gray.type() == CV_8UC1 || gray.type() == CV_16UC1);
  const int rows = gray.rows, cols = gray.cols;
  gx.create(gray.size(), CV_32F);
  gy.create(gray.size(), CV_32F);
  auto at = [&](int y, int x) {
    return pixelAt(gray, std::clamp(y, 0, rows - 1), std::clamp(x, 0, cols - 1));
  };
  for (int y = 0; y < rows; ++y)
    for (int x = 0; x < cols; ++x) {
      gx.at<float>(y, x) = (at(y - 1, x + 1) + 2 * at(y, x + 1) + at(y + 1, x + 1)) -
                           (at(y - 1, x - 1) + 2 * at(y, x - 1) + at(y + 1, x - 1));
      gy.at<float>(y, x) = (at(y + 1, x - 1) + 2 * at(y + 1, x) + at(y + 1, x + 1)) -
                           (at(y - 1, x - 1) + 2 * at(y - 1, x) + at(y - 1, x + 1));
    }
  codes = cv::Mat::zeros(gray.size(), CV_8UC1);
  const float thr = minMagnitude * minMagnitude;
  auto mag = [&](int y, int x) { return magSq(gx.at<float>(y, x), gy.at<float>(y, x)); };
  for (int y = 1; y < rows - 1; ++y)
    for (int x = 1; x < cols - 1; ++x) {
      const float m = mag(y, x);
      if (m < thr || m == 0) continue;
      const int code = directionCode(gx.at<float>(y, x), gy.at<float>(y, x));
      int ox, oy;
      acrossNeighbours(code, ox, oy);
      if (thin && !(m > mag(y - oy, x - ox) && m >= mag(y + oy, x + ox))) continue;
      codes.at<std::uint8_t>(y, x) = codeBit(code);
    }
}

void dilateCodes(const cv::Mat& codes, int radius, cv::Mat& out) {
  CV_Assert(codes.type() == CV_8UC1 && radius >= 0 && radius <= 32);
  CV_Assert(out.data != codes.data || radius == 0);
  const int rows = codes.rows, cols = codes.cols;
  out.create(codes.size(), CV_8UC1);
  if (radius == 0) {
    if (out.data != codes.data) codes.copyTo(out);
    return;
  }
  // Horizontal pass from the input: one OR of a shifted run per offset (vectorised).
  for (int y = 0; y < rows; ++y) {
    const std::uint8_t* __restrict s = codes.ptr<std::uint8_t>(y);
    std::uint8_t* __restrict o = out.ptr<std::uint8_t>(y);
    std::copy_n(s, cols, o);
    for (int k = 1; k <= radius; ++k) {
      for (int x = 0; x + k < cols; ++x) o[x] |= s[x + k];
      for (int x = k; x < cols; ++x) o[x] |= s[x - k];
    }
  }
  // Vertical pass in place, whole rows at a time. Top down, each row takes the `radius` rows
  // below it, which are still the horizontal result; bottom up, each row then takes the row
  // `radius` above it, which is still the top-down result and holds the rest of the window.
  auto orRow = [cols](std::uint8_t* __restrict o, const std::uint8_t* __restrict s) {
    for (int x = 0; x < cols; ++x) o[x] |= s[x];
  };
  for (int y = 0; y < rows; ++y)
    for (int k = 1; k <= radius && y + k < rows; ++k) orRow(out.ptr<std::uint8_t>(y), out.ptr<std::uint8_t>(y + k));
  for (int y = rows - 1; y >= 1; --y) orRow(out.ptr<std::uint8_t>(y), out.ptr<std::uint8_t>(std::max(0, y - radius)));
}

void dilateCodesRef(const cv::Mat& codes, int radius, cv::Mat& out) {
  CV_Assert(codes.type() == CV_8UC1 && radius >= 0);
  out = cv::Mat::zeros(codes.size(), CV_8UC1);
  for (int y = 0; y < codes.rows; ++y)
    for (int x = 0; x < codes.cols; ++x) {
      std::uint8_t v = 0;
      for (int j = -radius; j <= radius; ++j)
        for (int i = -radius; i <= radius; ++i) {
          const int yy = y + j, xx = x + i;
          if (yy >= 0 && yy < codes.rows && xx >= 0 && xx < codes.cols) v |= codes.at<std::uint8_t>(yy, xx);
        }
      out.at<std::uint8_t>(y, x) = v;
    }
}

}  // namespace pv::contour
