#include "pipeline/extract/silhouette.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "common/grown_view.h"

namespace pv::extract {
namespace {

constexpr int kNmsCells = 2;  // a coarse maximum must be the best within +-2 cells
// A silhouette whose outline lies on the layer boundary almost all round is a box standing
// alone on its layer. Projector shadows and the gaps beside it eat into such a blob along a
// side, so it needs this much less of its face inside the layer.
constexpr double kAloneBoundary = 0.95;
constexpr double kAloneInsideSlack = 0.05;

}  // namespace

double insideFraction(const cv::Mat& mask, double c, double r, double angleDeg, double w, double h) {
  const double a = angleDeg * CV_PI / 180.0, cs = std::cos(a), sn = std::sin(a);
  const int nx = std::max(1, static_cast<int>(std::floor(w))), ny = std::max(1, static_cast<int>(std::floor(h)));
  int in = 0;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double x = (i + 0.5) * w / nx - w / 2, y = (j + 0.5) * h / ny - h / 2;
      const int cc = contour::roundHalfAway(c + x * cs - y * sn);
      const int rr = contour::roundHalfAway(r + x * sn + y * cs);
      if (cc >= 0 && rr >= 0 && cc < mask.cols && rr < mask.rows && mask.at<std::uint8_t>(rr, cc)) ++in;
    }
  return static_cast<double>(in) / (nx * ny);
}

void rectangleCorners(double c, double r, double angleDeg, double w, double h, cv::Point2f out[4]) {
  const double a = angleDeg * CV_PI / 180.0, cs = std::cos(a), sn = std::sin(a);
  const double xs[4] = {-w / 2, w / 2, w / 2, -w / 2}, ys[4] = {-h / 2, -h / 2, h / 2, h / 2};
  for (int i = 0; i < 4; ++i)
    out[i] = cv::Point2f(static_cast<float>(c + xs[i] * cs - ys[i] * sn), static_cast<float>(r + xs[i] * sn + ys[i] * cs));
}

// Sutherland-Hodgman: a clipped by the half-planes of b's edges (both convex). Replaces
// cv::intersectConvexConvex, which allocates its output polygon on every call; a convex
// quadrilateral clipped four times has at most 8 vertices.
double overlapArea(const cv::Point2f a[4], const cv::Point2f b[4]) {
  std::array<cv::Point2d, 12> poly[2];
  for (int i = 0; i < 4; ++i) poly[0][static_cast<size_t>(i)] = a[i];
  double orient = 0;
  for (int i = 0; i < 4; ++i)
    orient += static_cast<double>(b[i].x) * b[(i + 1) % 4].y - static_cast<double>(b[(i + 1) % 4].x) * b[i].y;
  if (orient == 0) return 0.0;
  const double sign = orient > 0 ? 1 : -1;
  int n = 4, cur = 0;
  for (int e = 0; e < 4 && n > 0; ++e) {
    const cv::Point2d p(b[e]), q(b[(e + 1) % 4]);
    auto side = [&](const cv::Point2d& v) { return sign * ((q.x - p.x) * (v.y - p.y) - (q.y - p.y) * (v.x - p.x)); };
    const auto& in = poly[cur];
    auto& out = poly[1 - cur];
    int m = 0;
    for (int i = 0; i < n; ++i) {
      const cv::Point2d &s0 = in[static_cast<size_t>(i)], &s1 = in[static_cast<size_t>((i + 1) % n)];
      const double d0 = side(s0), d1 = side(s1);
      if (d0 >= 0) out[static_cast<size_t>(m++)] = s0;
      if ((d0 >= 0) != (d1 >= 0)) out[static_cast<size_t>(m++)] = s0 + (d0 / (d0 - d1)) * (s1 - s0);
    }
    n = m;
    cur = 1 - cur;
  }
  double area = 0;
  const auto& r = poly[cur];
  for (int i = 0; i < n; ++i) {
    const cv::Point2d &u = r[static_cast<size_t>(i)], &v = r[static_cast<size_t>((i + 1) % n)];
    area += u.x * v.y - v.x * u.y;
  }
  return std::abs(area) / 2;
}

void SilhouetteSearch::configure(const std::vector<SilhouetteModel>& models, double coarseStepDeg, double fineStepDeg,
                                 const std::vector<double>& scales) {
  models_ = models;
  coarseStep_ = coarseStepDeg;
  fineStep_ = fineStepDeg;
  scales_ = scales.empty() ? std::vector<double>{1.0} : scales;
  outlines_.clear();
  for (const SilhouetteModel& m : models_) {
    Outline o;
    contour::rectangleTemplate(m.lengthCells, m.widthCells, 1.0, 0.75, o.points);
    for (auto& p : o.points) {  // the layer is the bright side of the mask: gradient points inward
      p.nx = -p.nx;
      p.ny = -p.ny;
      p.code = contour::directionCode(p.nx, p.ny);
    }
    outlines_.push_back(std::move(o));
  }
}

// Lane `l` of `lanes`: its share of the coarse codes, in order, over `box` of the mask; per cell
// the best S and the first code that reached it.
void SilhouetteSearch::coarseLane(int l, int lanes, int maskRows, cv::Rect box) {
  Lane& lane = lanes_[static_cast<size_t>(l)];
  // Views of grow-only buffers, filled with operator= (Mat::setTo allocates per call).
  cv::Mat best = grownView(lane.best, box.size(), CV_32F), bestAngle = grownView(lane.bestAngle, box.size(), CV_32S);
  cv::Mat map = grownView(lane.map, box.size(), CV_16UC1);
  best = cv::Scalar::all(0);
  bestAngle = cv::Scalar::all(-1);
  const size_t first = coarseCodes_.size() * static_cast<size_t>(l) / static_cast<size_t>(lanes);
  const size_t last = coarseCodes_.size() * static_cast<size_t>(l + 1) / static_cast<size_t>(lanes);
  for (size_t j = first; j < last; ++j) {
    const Code& cc = coarseCodes_[j];
    const size_t m = static_cast<size_t>(cc.model);
    const double k = static_cast<double>(outlines_[m].points.size());
    contour::placeTemplate(outlines_[m].points, cc.angle * models_[m].periodDeg / angleCount_[m], 1.0, lane.placed);
    contour::similarityMap(responses_, maskRows, lane.placed, box, map, extents_);
    for (int r = 0; r < box.height; ++r) {
      const std::uint16_t* s = map.ptr<std::uint16_t>(r);
      float* b = best.ptr<float>(r);
      int* ba = bestAngle.ptr<int>(r);
      for (int c = 0; c < box.width; ++c) {
        const float v = static_cast<float>(s[c] / k);
        if (v > b[c]) {
          b[c] = v;
          ba[c] = cc.code;
        }
      }
    }
  }
}

class SilhouetteSearch::CoarseLoop : public cv::ParallelLoopBody {
 public:
  CoarseLoop(SilhouetteSearch& search, int maskRows, cv::Rect box) : search_(search), maskRows_(maskRows), box_(box) {}
  void operator()(const cv::Range& r) const override {
    const int lanes = static_cast<int>(search_.lanes_.size());
    for (int l = r.start; l < r.end; ++l) search_.coarseLane(l, lanes, maskRows_, box_);
  }

 private:
  SilhouetteSearch& search_;
  int maskRows_;
  cv::Rect box_;
};

void SilhouetteSearch::search(const cv::Mat& mask, double minBoundary, double minInside, std::vector<Hypothesis>& out) {
  out.clear();
  const cv::Rect box = cv::boundingRect(mask);
  if (box.area() == 0 || models_.empty()) return;
  contour::computeEdgeCodes(mask, 100.0f, false, gx_, gy_, codes_);
  contour::dilateCodes(codes_, 1, dilated_);
  contour::computeResponses(dilated_, rule_, responses_, &extents_);
  // Coarse: every rotation at the nominal size; per cell the best (model, angle) code, the
  // first one in code order where several are best. The codes are split in order among the
  // lanes, each with its own maps; the lanes' maps are merged in order, so the result is the
  // same for any number of threads.
  std::vector<int>& angleCount = angleCount_;
  angleCount.assign(models_.size(), 0);
  coarseCodes_.clear();
  for (size_t m = 0, code = 0; m < models_.size(); ++m) {
    const int n = std::max(1, static_cast<int>(std::lround(models_[m].periodDeg / coarseStep_)));
    angleCount[m] = n;
    for (int i = 0; i < n; ++i, ++code)
      if (enabled_.empty() || enabled_[m]) coarseCodes_.push_back({static_cast<int>(m), i, static_cast<int>(code)});
  }
  const int lanes = std::clamp(std::min(cv::getNumThreads(), kMaxLanes), 1, std::max(1, static_cast<int>(coarseCodes_.size())));
  lanes_.resize(static_cast<size_t>(lanes));
  const CoarseLoop loop(*this, mask.rows, box);
  if (lanes > 1)
    cv::parallel_for_(cv::Range(0, lanes), loop, lanes);
  else
    loop(cv::Range(0, 1));
  cv::Mat best = lanes_[0].best(cv::Rect(cv::Point(), box.size()));
  cv::Mat bestAngle = lanes_[0].bestAngle(cv::Rect(cv::Point(), box.size()));
  for (size_t l = 1; l < lanes_.size(); ++l)
    for (int r = 0; r < box.height; ++r) {
      float* b = best.ptr<float>(r);
      int* ba = bestAngle.ptr<int>(r);
      const float* lb = lanes_[l].best.ptr<float>(r);
      const int* la = lanes_[l].bestAngle.ptr<int>(r);
      for (int c = 0; c < box.width; ++c)
        if (lb[c] > b[c]) {
          b[c] = lb[c];
          ba[c] = la[c];
        }
    }
  // Local maxima of the coarse map, each refined over sizes, fine angles and +-1 cell.
  const float floorScore = static_cast<float>(minBoundary);
  for (int r = 0; r < box.height; ++r)
    for (int c = 0; c < box.width; ++c) {
      const float v = best.at<float>(r, c);
      if (v < floorScore) continue;
      bool isMax = true;
      for (int dr = -kNmsCells; dr <= kNmsCells && isMax; ++dr)
        for (int dc = -kNmsCells; dc <= kNmsCells && isMax; ++dc) {
          const int rr = r + dr, cc = c + dc;
          if ((!dr && !dc) || rr < 0 || cc < 0 || rr >= box.height || cc >= box.width) continue;
          const float u = best.at<float>(rr, cc);
          // Plateaus keep their first cell in scan order only.
          if (u > v || (u == v && (dr < 0 || (dr == 0 && dc < 0)))) isMax = false;
        }
      if (!isMax) continue;
      int idx = bestAngle.at<int>(r, c);
      size_t m = 0;
      while (idx >= angleCount[m]) idx -= angleCount[m++];
      const double coarseAngle = idx * models_[m].periodDeg / angleCount[m];
      Hypothesis h;
      h.model = static_cast<int>(m);
      // The dilated boundary makes the score flat over a small range of poses: take the centre
      // of the plateau of the best score rather than its first sample.
      double sc = 0, sr = 0, sa = 0, ss = 0;
      int ties = 0;
      for (double s : scales_)
        for (double da = -coarseStep_ / 2; da <= coarseStep_ / 2 + 1e-9; da += fineStep_ / 2) {
          contour::placeTemplate(outlines_[m].points, coarseAngle + da, s, placed_);
          const double k = static_cast<double>(placed_.size());
          contour::similarityMap(responses_, mask.rows, placed_, cv::Rect(box.x + c - 1, box.y + r - 1, 3, 3), cells_,
                                 extents_);
          for (int dr = -1; dr <= 1; ++dr)
            for (int dc = -1; dc <= 1; ++dc) {
              const double score = cells_.at<std::uint16_t>(dr + 1, dc + 1) / k;
              if (score > h.boundary + 1e-9) {
                h.boundary = score;
                sc = sr = sa = ss = 0;
                ties = 0;
              }
              if (score >= h.boundary - 1e-9) {
                sc += box.x + c + dc;
                sr += box.y + r + dr;
                sa += coarseAngle + da;
                ss += s;
                ++ties;
              }
            }
        }
      if (ties == 0) continue;
      h.c = sc / ties;
      h.r = sr / ties;
      h.angleDeg = sa / ties;
      h.scale = ss / ties;
      if (h.boundary < minBoundary) continue;
      const SilhouetteModel& sm = models_[m];
      h.inside = insideFraction(mask, h.c, h.r, h.angleDeg, sm.lengthCells * h.scale, sm.widthCells * h.scale);
      if (h.inside >= minInside || (h.boundary >= kAloneBoundary && h.inside >= minInside - kAloneInsideSlack))
        out.push_back(h);
    }
}

}  // namespace pv::extract
