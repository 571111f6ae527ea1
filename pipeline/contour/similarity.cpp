// Contour templates and the similarity S(dx, dy, dtheta) of the seed paper (equations (1), (2)).
#include <algorithm>
#include <cmath>

#include <opencv2/core.hpp>

#include "pipeline/contour/contour.h"

namespace pv::contour {

void rectangleTemplate(double w, double h, double spacing, double cornerGap, std::vector<ContourPoint>& out) {
  out.clear();
  CV_Assert(w > 0 && h > 0 && spacing > 0);
  // One side from corner a to corner b with outward normal n: evenly spaced points, keeping
  // `cornerGap` free at both ends.
  auto side = [&](double ax, double ay, double bx, double by, float nx, float ny) {
    const double len = std::hypot(bx - ax, by - ay);
    const double usable = len - 2 * cornerGap;
    if (usable <= 0) return;
    const int n = std::max(1, static_cast<int>(std::floor(usable / spacing)) + 1);
    const double step = n > 1 ? usable / (n - 1) : 0;
    for (int i = 0; i < n; ++i) {
      const double t = (n > 1 ? cornerGap + i * step : len / 2) / len;
      ContourPoint p;
      p.x = static_cast<float>(ax + t * (bx - ax));
      p.y = static_cast<float>(ay + t * (by - ay));
      p.nx = nx;
      p.ny = ny;
      p.code = directionCode(nx, ny);
      out.push_back(p);
    }
  };
  const double hw = w / 2, hh = h / 2;
  side(-hw, -hh, hw, -hh, 0, -1);  // top edge of the image, normal up
  side(hw, -hh, hw, hh, 1, 0);
  side(hw, hh, -hw, hh, 0, 1);
  side(-hw, hh, -hw, -hh, -1, 0);
}

void placeTemplate(std::span<const ContourPoint> tmpl, double angleDeg, double scale, std::vector<PlacedPoint>& out) {
  out.resize(tmpl.size());
  const double a = angleDeg * CV_PI / 180.0, c = std::cos(a), s = std::sin(a);
  for (size_t k = 0; k < tmpl.size(); ++k) {
    const ContourPoint& p = tmpl[k];
    const double x = scale * p.x, y = scale * p.y;
    out[k].dx = roundHalfAway(x * c - y * s);
    out[k].dy = roundHalfAway(x * s + y * c);
    out[k].code = directionCode(static_cast<float>(p.nx * c - p.ny * s), static_cast<float>(p.nx * s + p.ny * c));
  }
}

void computeResponses(const cv::Mat& dilated, const MatchRule& rule, cv::Mat& responses, std::vector<int>* extents) {
  CV_Assert(dilated.type() == CV_8UC1);
  const int rows = dilated.rows, cols = dilated.cols;
  responses.create(rows * kDirections, cols, CV_8UC1);
  if (extents) extents->resize(2 * static_cast<size_t>(rows) * kDirections);
  for (int c = 0; c < kDirections; ++c) {
    const std::uint8_t m = rule.accept(c);
    for (int y = 0; y < rows; ++y) {
      const std::uint8_t* s = dilated.ptr<std::uint8_t>(y);
      std::uint8_t* o = responses.ptr<std::uint8_t>(c * rows + y);
      for (int x = 0; x < cols; ++x) o[x] = (s[x] & m) != 0;
      if (!extents) continue;
      int first = 0, end = cols;
      while (first < cols && !o[first]) ++first;
      while (end > first && !o[end - 1]) --end;
      int* e = extents->data() + 2 * (static_cast<size_t>(c) * rows + y);
      e[0] = first;
      e[1] = end;
    }
  }
}

int similarityRef(const cv::Mat& dilated, const MatchRule& rule, std::span<const PlacedPoint> pts, int x, int y) {
  std::uint8_t accept[kDirections];
  for (int c = 0; c < kDirections; ++c) accept[c] = rule.accept(c);
  int s = 0;
  for (const PlacedPoint& p : pts) {
    const int xx = x + p.dx, yy = y + p.dy;
    if (xx < 0 || yy < 0 || xx >= dilated.cols || yy >= dilated.rows) continue;
    if (dilated.at<std::uint8_t>(yy, xx) & accept[p.code & 7]) ++s;
  }
  return s;
}

namespace {

// A map at most this wide (the positioning's search windows) is summed kNarrowMap columns at
// a time: a point whose run lies inside its plane row adds it with a fixed trip count, which
// the compiler turns into a few vector adds; only runs at the image border are clipped.
constexpr int kNarrowMap = kNarrowMapColumns;
// A narrow map's runs are summed in bytes, 16 columns to a vector add and no widening, and the
// byte sums go to the map's 16-bit ones every this many points, before a byte can overflow.
constexpr int kByteRun = 255;

// Rows of a narrow map summed at once: each point adds its run to every row of the block in
// turn, down its plane (one pointer step per row), before the next point.
constexpr int kNarrowRows = 32;

void narrowSimilarityMap(const cv::Mat& responses, int imageRows, std::span<const PlacedPoint> pts, cv::Rect window,
                         cv::Mat& out, std::span<const int> extents) {
  const int cols = responses.cols;
  const size_t step = responses.step[0];
  alignas(16) std::uint8_t part[kNarrowRows][kNarrowMap];
  for (int r0 = 0; r0 < window.height; r0 += kNarrowRows) {
    const int rows = std::min(kNarrowRows, window.height - r0);
    std::fill_n(&part[0][0], kNarrowRows * kNarrowMap, std::uint8_t{0});
    auto flush = [&] {
      for (int r = 0; r < rows; ++r) {
        std::uint16_t* o = out.ptr<std::uint16_t>(r0 + r);
        for (int c = 0; c < window.width; ++c) o[c] = static_cast<std::uint16_t>(o[c] + part[r][c]);
      }
      std::fill_n(&part[0][0], kNarrowRows * kNarrowMap, std::uint8_t{0});
    };
    int inPart = 0;
    for (const PlacedPoint& p : pts) {
      // The block's rows whose plane row lies in the image.
      const int y0 = window.y + r0 + p.dy;
      const int ra = std::max(0, -y0), rb = std::min(rows, imageRows - y0);
      if (ra >= rb) continue;
      const int x0 = window.x + p.dx;
      const int plane = (p.code & 7) * imageRows + y0;  // of the block's first row
      const std::uint8_t* src = responses.ptr<std::uint8_t>(plane + ra);  // row r at src + (r - ra) * step
      if (x0 >= 0 && x0 + kNarrowMap <= cols) {
        for (int r = ra; r < rb; ++r) {
          if (!extents.empty() && (x0 + window.width <= extents[2 * static_cast<size_t>(plane + r)] ||
                                   x0 >= extents[2 * static_cast<size_t>(plane + r) + 1]))
            continue;  // no one in the run
          const std::uint8_t* run = src + static_cast<size_t>(r - ra) * step + x0;
          for (int c = 0; c < kNarrowMap; ++c) part[r][c] = static_cast<std::uint8_t>(part[r][c] + run[c]);
        }
      } else {
        const int c0 = std::max(0, -x0), c1 = std::min(window.width, cols - x0);
        for (int r = ra; r < rb; ++r) {
          const std::uint8_t* row = src + static_cast<size_t>(r - ra) * step;
          for (int c = c0; c < c1; ++c) part[r][c] = static_cast<std::uint8_t>(part[r][c] + row[x0 + c]);
        }
      }
      if (++inPart == kByteRun) {
        flush();
        inPart = 0;
      }
    }
    if (inPart > 0) flush();
  }
}

}  // namespace

void similarityMap(const cv::Mat& responses, int imageRows, std::span<const PlacedPoint> pts, cv::Rect window,
                   cv::Mat& out, std::span<const int> extents) {
  CV_Assert(responses.type() == CV_8UC1 && responses.rows == imageRows * kDirections && pts.size() <= 65535);
  CV_Assert(extents.empty() || extents.size() == 2 * static_cast<size_t>(responses.rows));
  out.create(window.height, window.width, CV_16UC1);
  out = cv::Scalar::all(0);  // not setTo(): Mat::setTo allocates a scratch block per call
  const int cols = responses.cols;
  if (window.width <= kNarrowMap) {
    narrowSimilarityMap(responses, imageRows, pts, window, out, extents);
    return;
  }
  // Row of the map outer, points inner: the accumulator row stays in L1 while each point adds
  // a contiguous run of its response plane (the linemod "linearised response" idea).
  for (int r = 0; r < window.height; ++r) {
    std::uint16_t* acc = out.ptr<std::uint16_t>(r);
    for (const PlacedPoint& p : pts) {
      const int y = window.y + r + p.dy;
      if (y < 0 || y >= imageRows) continue;
      const int x0 = window.x + p.dx;
      const int plane = (p.code & 7) * imageRows + y;
      int lo = 0, hi = cols;  // the columns of the plane row that may hold ones
      if (!extents.empty()) {
        lo = extents[2 * static_cast<size_t>(plane)];
        hi = extents[2 * static_cast<size_t>(plane) + 1];
      }
      const int c0 = std::max(0, lo - x0), c1 = std::min(window.width, hi - x0);
      if (c0 >= c1) continue;
      const std::uint8_t* src = responses.ptr<std::uint8_t>(plane);
      for (int c = c0; c < c1; ++c) acc[c] = static_cast<std::uint16_t>(acc[c] + src[x0 + c]);
    }
  }
}

void similarityMapRef(const cv::Mat& dilated, const MatchRule& rule, std::span<const PlacedPoint> pts,
                      cv::Rect window, cv::Mat& out) {
  out = cv::Mat::zeros(window.height, window.width, CV_16UC1);
  for (int r = 0; r < window.height; ++r)
    for (int c = 0; c < window.width; ++c)
      out.at<std::uint16_t>(r, c) =
          static_cast<std::uint16_t>(similarityRef(dilated, rule, pts, window.x + c, window.y + r));
}

double parabolicPeak(double fm, double f0, double fp) {
  const double den = fm - 2 * f0 + fp;
  if (den >= 0) return 0;  // not a strict maximum (flat or a trough)
  return std::clamp(0.5 * (fm - fp) / den, -0.5, 0.5);
}

}  // namespace pv::contour
