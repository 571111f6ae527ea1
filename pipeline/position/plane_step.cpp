#include "pipeline/position/plane_step.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>

namespace pv::position {
namespace {

constexpr int kMaxOffsets = 81;  // 2 * rangePx / stepPx + 1 at most

bool bilinear8(const cv::Mat& m, float x, float y, float& v) {
  if (!(x >= 0 && y >= 0 && x < static_cast<float>(m.cols - 1) && y < static_cast<float>(m.rows - 1))) return false;
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const float fx = x - static_cast<float>(x0), fy = y - static_cast<float>(y0);
  const std::uint8_t* r0 = m.data + y0 * m.step[0] + x0;
  const std::uint8_t* r1 = r0 + m.step[0];
  const float top = r0[0] + fx * (r0[1] - r0[0]), bottom = r1[0] + fx * (r1[1] - r1[0]);
  v = top + fy * (bottom - top);
  return true;
}

// Sums of one part at one offset, for the normalized correlation of the two lines.
struct LineSums {
  double l = 0, r = 0, ll = 0, rr = 0, lr = 0;
  int n = 0;
  void add(double a, double b) {
    l += a;
    r += b;
    ll += a * a;
    rr += b * b;
    lr += a * b;
    ++n;
  }
  double varianceL() const { return ll / n - (l / n) * (l / n); }
  double varianceR() const { return rr / n - (r / n) * (r / n); }
  // Flat lines (both images saturated or black) correlate with nothing.
  bool textured() const { return varianceL() > 1 && varianceR() > 1; }
  double ncc() const {
    const double ml = l / n, mr = r / n;
    return textured() ? (lr / n - ml * mr) / std::sqrt(varianceL() * varianceR()) : 0.0;
  }
};

// The first step going outward in one part's correlation profile (see sideSteps).
// ensure(i) computes ncc[0..i] and valid[0..i] as far as they are not yet: the scan stops at
// the step, so the offsets beyond it are never sampled.
template <class Ensure>
double firstStep(const double* ncc, const bool* valid, int count, int n, const StepParams& p, Ensure&& ensure) {
  const int innerNeed = std::max(1, static_cast<int>(std::ceil(p.innerPx / p.stepPx)));
  const int outerNeed = std::max(1, static_cast<int>(std::ceil(p.outerPx / p.stepPx)));
  const int transition = std::max(1, static_cast<int>(std::lround(p.fallPx / p.stepPx)));
  int run = 0, lastOn = -1000;
  for (int i = 0; i < count; ++i) {
    ensure(i);
    if (!valid[i]) return std::numeric_limits<double>::quiet_NaN();
    if (ncc[i] >= p.onPlane) {
      ++run;
      lastOn = i;
      continue;
    }
    if (ncc[i] >= p.offPlane) {
      if (i - lastOn > transition) run = 0;
      continue;
    }
    // Below the plane's correlation: a step when an on-plane run ends at most a pixel before
    // and the plane does not come back right after (down a gap, the lines of the lower
    // surface correlate by chance now and then, never as on the plane).
    bool holds = run >= innerNeed && i - lastOn <= transition && i + outerNeed < count;
    if (holds) ensure(i + outerNeed);
    for (int k = 1; holds && k <= outerNeed; ++k) holds = valid[i + k] && ncc[i + k] < p.onPlane;
    if (holds) {
      const double t = (ncc[i - 1] - p.offPlane) / (ncc[i - 1] - ncc[i]);  // ncc[i - 1] >= offPlane
      return (i - 1 - n + t) * p.stepPx;
    }
    run = 0;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

// The end of the plane's run in one part's correlation profile (see sideStepLine); NaN
// without one. Offsets are computed on demand, as in firstStep.
template <class Ensure>
double runEnd(const double* ncc, const bool* valid, int count, int n, const StepParams& p, Ensure&& ensure) {
  const int innerNeed = std::max(1, static_cast<int>(std::ceil(p.innerPx / p.stepPx)));
  const int confirm = std::max(1, static_cast<int>(std::lround(kRunEndConfirmPx / p.stepPx)));
  int run = 0;
  for (int i = 0; i < count; ++i) {
    ensure(i);
    if (!valid[i]) return std::numeric_limits<double>::quiet_NaN();
    if (ncc[i] >= p.onPlane) {
      ++run;
      continue;
    }
    if (run >= innerNeed) {
      const int last = std::min(count - 1, i + confirm);
      ensure(last);
      for (int k = i; k <= last && valid[k]; ++k)
        if (ncc[k] < p.offPlane) {
          const double t = (ncc[i - 1] - p.onPlane) / (ncc[i - 1] - ncc[i]);  // ncc[i - 1] >= onPlane
          return (i - 1 - n + t) * p.stepPx;
        }
    }
    run = 0;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

// One sample's line of offsets in both images: its first point and the step per offset.
struct SampleLine {
  float lx, ly, ldx, ldy, rx, ry, rdx, rdy;
};
constexpr int kMaxPartSamples = 512;  // a longer part is sampled more sparsely

// Side k of a face: its line in the view and the projection of its points into both images.
class SideFrame {
 public:
  SideFrame(const DotPair& pair, const TopView& view, double z, const contour::Pose2& pose, double w, double h,
            int side, const StepParams& p)
      : pair_(pair), view_(view), z_(z) {
    // Side k's line: its centre, outward normal and direction along it.
    static constexpr double kOutX[4] = {1, 0, -1, 0}, kOutY[4] = {0, 1, 0, -1};
    const double a = pose.angleDeg * CV_PI / 180.0, c = std::cos(a), s = std::sin(a);
    ox_ = kOutX[side] * c - kOutY[side] * s;
    oy_ = kOutX[side] * s + kOutY[side] * c;
    tx_ = -oy_;
    ty_ = ox_;
    const double half = side % 2 == 0 ? w / 2 : h / 2, length = side % 2 == 0 ? h : w;
    cx_ = pose.x + half * ox_;
    cy_ = pose.y + half * oy_;
    usable_ = length * (1 - 2 * p.cornerShare);
    samples_ = std::max(kStepSegments, static_cast<int>(usable_ / p.spacingPx));
    // A view pixel is the robot point on the view's plane; the face's point is on the same
    // ray of the left camera at the face's height.
    C_ = pair.leftCam.centreInRobot;
    toFace_ = std::abs(view.z - C_.z) > 1e-9 ? (z - C_.z) / (view.z - C_.z) : 1.0;
  }

  // The sample lines of one part over outward offsets from..to, in `count` - 1 equal steps.
  // Projected at both ends and linear between them: over a few dozen pixels the plane's
  // homography and the lens distortion bend the line by far less than a hundredth of a pixel.
  int partLines(int part, double from, double to, int count, SampleLine* lines, int parts = kStepSegments) const {
    const int first = part * samples_ / parts, last = (part + 1) * samples_ / parts;
    const int m = std::min(kMaxPartSamples, last - first);
    const double steps = std::max(1, count - 1);
    for (int k = 0; k < m; ++k) {
      const double j = first + (k + 0.5) * (last - first) / m - 0.5;
      const double along = -usable_ / 2 + (j + 0.5) * usable_ / samples_;
      cv::Point2d l0, r0, l1, r1;
      project(along, from, l0, r0);
      project(along, to, l1, r1);
      const cv::Point2d dl = (l1 - l0) / steps, dr = (r1 - r0) / steps;
      lines[k] = {static_cast<float>(l0.x), static_cast<float>(l0.y), static_cast<float>(dl.x), static_cast<float>(dl.y),
                  static_cast<float>(r0.x), static_cast<float>(r0.y), static_cast<float>(dr.x), static_cast<float>(dr.y)};
    }
    return m;
  }

  // The sums of the m lines' samples at offset index i (only the samples inside both images).
  LineSums sums(const SampleLine* lines, int m, int i) const {
    LineSums out;
    for (int k = 0; k < m; ++k) {
      const SampleLine& L = lines[k];
      float vl, vr;
      if (bilinear8(pair_.left, L.lx + i * L.ldx, L.ly + i * L.ldy, vl) &&
          bilinear8(pair_.right, L.rx + i * L.rdx, L.ry + i * L.rdy, vr))
        out.add(vl, vr);
    }
    return out;
  }

  double usable() const { return usable_; }

 private:
  void project(double along, double off, cv::Point2d& pl, cv::Point2d& pr) const {
    const cv::Point2d q = view_.toRobot(cx_ + along * tx_ + off * ox_, cy_ + along * ty_ + off * oy_);
    const cv::Point3d P(C_.x + (q.x - C_.x) * toFace_, C_.y + (q.y - C_.y) * toFace_, z_);
    pl = projectToImage(pair_.leftCam, P);
    pr = projectToImage(pair_.rightCam, P);
  }

  const DotPair& pair_;
  const TopView& view_;
  double z_;
  double ox_, oy_, tx_, ty_, cx_, cy_, usable_, toFace_;
  int samples_;
  cv::Point3d C_;
};

// Whether a part's sums come from enough of its m samples.
bool enough(const LineSums& s, int m) { return 2 * s.n >= m && s.n >= 4; }

// Part `part` of `parts` of a side: its correlation profile over `count` offsets (-n to n
// steps), computed on demand, scanned by `scan` (firstStep or runEnd).
template <class Scan>
double scanPart(const SideFrame& frame, int part, int parts, int n, int count, const StepParams& p, Scan&& scan) {
  SampleLine lines[kMaxPartSamples];
  const int m = frame.partLines(part, -n * p.stepPx, n * p.stepPx, count, lines, parts);
  double ncc[kMaxOffsets];
  bool valid[kMaxOffsets];
  int computed = 0;
  auto ensure = [&](int upTo) {
    for (; computed <= upTo; ++computed) {
      const LineSums sums = frame.sums(lines, m, computed);
      valid[computed] = enough(sums, m);
      ncc[computed] = valid[computed] ? sums.ncc() : 0.0;
    }
  };
  return scan(ncc, valid, count, n, p, ensure);
}

}  // namespace

std::array<double, kStepSegments> sideSteps(const DotPair& pair, const TopView& view, double z,
                                            const contour::Pose2& pose, double w, double h, int side,
                                            const StepParams& p, int needed) {
  std::array<double, kStepSegments> out;
  out.fill(std::numeric_limits<double>::quiet_NaN());
  if (!pair.valid()) return out;
  const int n = std::min((kMaxOffsets - 1) / 2, static_cast<int>(std::lround(p.rangePx / p.stepPx)));
  const int count = 2 * n + 1;
  const SideFrame frame(pair, view, z, pose, w, h, side, p);
  int missing = 0;
  for (int part = 0; part < kStepSegments; ++part) {
    out[static_cast<size_t>(part)] = scanPart(frame, part, kStepSegments, n, count, p, [](auto&&... a) {
      return firstStep(std::forward<decltype(a)>(a)...);
    });
    if (!std::isfinite(out[static_cast<size_t>(part)]) && ++missing > kStepSegments - needed) break;
  }
  return out;
}

std::array<double, kStepSegments> sideCorrelation(const DotPair& pair, const TopView& view, double z,
                                                  const contour::Pose2& pose, double w, double h, int side,
                                                  double offsetPx, const StepParams& p) {
  std::array<double, kStepSegments> out;
  out.fill(std::numeric_limits<double>::quiet_NaN());
  if (!pair.valid()) return out;
  const SideFrame frame(pair, view, z, pose, w, h, side, p);
  for (int part = 0; part < kStepSegments; ++part) {
    SampleLine lines[kMaxPartSamples];
    const int m = frame.partLines(part, offsetPx, offsetPx, 1, lines);
    const LineSums sums = frame.sums(lines, m, 0);
    if (enough(sums, m) && sums.textured()) out[static_cast<size_t>(part)] = sums.ncc();
  }
  return out;
}

StepLine sideStepLine(const DotPair& pair, const TopView& view, double z, const contour::Pose2& pose, double w,
                      double h, int side, const StepParams& p) {
  StepLine out;
  if (!pair.valid()) return out;
  const int n = std::min((kMaxOffsets - 1) / 2, static_cast<int>(std::lround(p.rangePx / p.stepPx)));
  const int count = 2 * n + 1;
  const SideFrame frame(pair, view, z, pose, w, h, side, p);
  double along[kLineParts], at[kLineParts];
  int found = 0;
  for (int part = 0; part < kLineParts; ++part) {
    const double end = scanPart(frame, part, kLineParts, n, count, p, [](auto&&... a) {
      return runEnd(std::forward<decltype(a)>(a)...);
    });
    if (!std::isfinite(end)) continue;
    along[found] = (part + 0.5) * frame.usable() / kLineParts - frame.usable() / 2;
    at[found++] = end;
  }
  if (found < kLineMinInliers) return out;
  // The line through two run ends that most others lie on (ties: the least squared residual).
  bool best[kLineParts] = {};
  int bestCount = 0;
  double bestCost = 0;
  for (int a = 0; a < found; ++a)
    for (int b = a + 1; b < found; ++b) {
      const double slope = (at[b] - at[a]) / (along[b] - along[a]);
      int onLine = 0;
      double cost = 0;
      bool in[kLineParts];
      for (int i = 0; i < found; ++i) {
        const double r = at[i] - at[a] - slope * (along[i] - along[a]);
        in[i] = std::abs(r) <= kLineTolerancePx;
        if (in[i]) {
          ++onLine;
          cost += r * r;
        }
      }
      if (onLine > bestCount || (onLine == bestCount && cost < bestCost)) {
        bestCount = onLine;
        bestCost = cost;
        std::copy(in, in + found, best);
      }
    }
  if (bestCount < kLineMinInliers) return out;
  double ma = 0, mo = 0;
  for (int i = 0; i < found; ++i)
    if (best[i]) {
      ma += along[i];
      mo += at[i];
    }
  ma /= bestCount;
  mo /= bestCount;
  double saa = 0, sao = 0;
  for (int i = 0; i < found; ++i)
    if (best[i]) {
      saa += (along[i] - ma) * (along[i] - ma);
      sao += (along[i] - ma) * (at[i] - mo);
    }
  out.inliers = bestCount;
  out.slope = sao / saa;
  out.middle = mo - out.slope * ma;
  out.spread = saa;
  return out;
}

}  // namespace pv::position
