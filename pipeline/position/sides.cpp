#include "pipeline/position/sides.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace pv::position {
namespace {

constexpr double kOutX[4] = {1, 0, -1, 0}, kOutY[4] = {0, 1, 0, -1};

// Side k of the rectangle in the image: its centre, outward normal o, direction t along it,
// expected gradient direction e and the usable length between the corners.
struct SideGeometry {
  double cx, cy, ox, oy, tx, ty, ex, ey, usable;
  int samples;
  SideGeometry(const contour::Pose2& pose, double w, double h, int side, const CaliperParams& p) {
    const double a = pose.angleDeg * CV_PI / 180.0, c = std::cos(a), s = std::sin(a);
    ox = kOutX[side] * c - kOutY[side] * s;
    oy = kOutX[side] * s + kOutY[side] * c;
    tx = -oy;
    ty = ox;
    const double half = side % 2 == 0 ? w / 2 : h / 2, length = side % 2 == 0 ? h : w;
    cx = pose.x + half * ox;
    cy = pose.y + half * oy;
    // The gradient points towards the brighter side: inward for a bright face.
    ex = p.brightFace ? -ox : ox;
    ey = p.brightFace ? -oy : oy;
    usable = length * (1 - 2 * p.cornerShare);
    samples = std::max(2, static_cast<int>(usable / p.spacingPx));
  }
  double along(int j) const { return -usable / 2 + (j + 0.5) * usable / samples; }
  // Gradient across the side at (along, offset); 0 where it is weak or turned away.
  double edge(const cv::Mat& gx, const cv::Mat& gy, double along, double t, const CaliperParams& p) const {
    const double x = cx + along * tx + t * ox, y = cy + along * ty + t * oy;
    double vx, vy;
    if (!contour::bilinear2(gx, gy, x, y, vx, vy)) return 0;
    double g = vx * ex + vy * ey;
    if (p.ignorePolarity) g = std::abs(g);
    if (g < p.minMagnitude || g * g < 0.5 * (vx * vx + vy * vy)) return 0;
    return g;
  }
};

// prof[i] += the edge of samples first..last-1 of side g at offset (i - n) * stepPx, i <= 2n.
void addSpan(const SideGeometry& g, const cv::Mat& gx, const cv::Mat& gy, int first, int last, int n,
             const CaliperParams& p, double* prof) {
  for (int j = first; j < last; ++j)
    for (int i = 0; i <= 2 * n; ++i) prof[i] += g.edge(gx, gy, g.along(j), (i - n) * p.stepPx, p);
}

}  // namespace

void sideProfile(const cv::Mat& gx, const cv::Mat& gy, const contour::Pose2& pose, double w, double h, int side,
                 const CaliperParams& p, std::vector<double>& profile, std::vector<double>& hits) {
  const int n = std::max(1, static_cast<int>(std::lround(p.rangePx / p.stepPx)));
  profile.assign(2 * n + 1, 0.0);
  hits.assign(2 * n + 1, 0.0);
  const SideGeometry g(pose, w, h, side, p);
  for (int j = 0; j < g.samples; ++j) {
    const double along = g.along(j);
    for (int i = 0; i <= 2 * n; ++i) {
      const double e = g.edge(gx, gy, along, (i - n) * p.stepPx, p);
      profile[i] += e;
      hits[i] += e > 0 ? 1.0 : 0.0;
    }
  }
  for (double& v : profile) v /= g.samples;
  for (double& v : hits) v /= g.samples;
}

double sideSupport(const cv::Mat& gx, const cv::Mat& gy, const contour::Pose2& pose, double w, double h, int side,
                   double offset, const CaliperParams& p) {
  const SideGeometry g(pose, w, h, side, p);
  int hits = 0;
  for (int j = 0; j < g.samples; ++j) {
    const double along = g.along(j);
    for (double t = -1.0; t <= 1.0 + 1e-9; t += p.stepPx)
      if (g.edge(gx, gy, along, offset + t, p) > 0) {
        ++hits;
        break;
      }
  }
  return static_cast<double>(hits) / g.samples;
}

void profilePeaks(const std::vector<double>& profile, const std::vector<double>& hits, const CaliperParams& p,
                  SidePeaks& out) {
  out.offsets.clear();
  out.strengths.clear();
  const int last = static_cast<int>(profile.size()) - 1, n = last / 2;
  // Only maxima inside the range are peaks: a profile still rising at its end is an edge
  // beyond the range. A plateau counts once, at its first sample.
  for (int i = 1; i < last; ++i) {
    if (!(profile[i] > 0 && profile[i] > profile[i - 1] && profile[i] >= profile[i + 1]) || hits[i] < p.minHits)
      continue;
    // The parabola through samples 1 px apart: between the pixels the bilinear profile is
    // piecewise linear, and a finer spacing biases the vertex by up to a quarter pixel.
    const int k = std::max(1, static_cast<int>(std::lround(1.0 / p.stepPx)));
    const double off = i - k >= 0 && i + k <= last && profile[i] >= profile[i - k] && profile[i] >= profile[i + k]
                           ? k * contour::parabolicPeak(profile[i - k], profile[i], profile[i + k])
                           : contour::parabolicPeak(profile[i - 1], profile[i], profile[i + 1]);
    out.offsets.push_back((i - n + off) * p.stepPx);
    out.strengths.push_back(profile[i]);
  }
}

namespace {

CaliperResult measureOnce(const cv::Mat& gx, const cv::Mat& gy, const contour::Pose2& pose, double w, double h,
                          const CaliperParams& p, std::vector<double>& profile, std::vector<double>& hits,
                          std::array<SidePeaks, 4>& peaks) {
  for (int k = 0; k < 4; ++k) {
    sideProfile(gx, gy, pose, w, h, k, p, profile, hits);
    profilePeaks(profile, hits, p, peaks[k]);
  }
  CaliperResult r;
  r.pose = pose;
  r.width = w;
  r.height = h;
  const double a = pose.angleDeg * CV_PI / 180.0, c = std::cos(a), s = std::sin(a);
  for (int axis = 0; axis < 2; ++axis) {
    const SidePeaks &pa = peaks[axis], &pb = peaks[axis + 2];
    const double nominal = axis == 0 ? w : h;
    const double tol = p.sizeTolerance * nominal + 1.0;
    // The innermost plausible pair: lowest sum of ranks, then the strongest.
    int bi = -1, bj = -1;
    for (size_t i = 0; i < pa.offsets.size(); ++i)
      for (size_t j = 0; j < pb.offsets.size(); ++j) {
        const double change = pa.offsets[i] + pb.offsets[j];
        if (change > tol || change < -tol - p.shrinkPx) continue;
        const bool better = bi < 0 || i + j < static_cast<size_t>(bi + bj) ||
                            (i + j == static_cast<size_t>(bi + bj) &&
                             pa.strengths[i] + pb.strengths[j] > pa.strengths[bi] + pb.strengths[bj]);
        if (better) {
          bi = static_cast<int>(i);
          bj = static_cast<int>(j);
        }
      }
    if (bi < 0) continue;
    const double da = pa.offsets[bi], db = pb.offsets[bj];
    const double shift = (da - db) / 2;  // along side `axis`'s outward normal
    const double lox = kOutX[axis], loy = kOutY[axis];
    r.pose.x += shift * (lox * c - loy * s);
    r.pose.y += shift * (lox * s + loy * c);
    (axis == 0 ? r.width : r.height) = nominal + da + db;
    r.measured[axis] = true;
  }
  // Support along the measured lines, in the frame of the measured face.
  for (int k = 0; k < 4; ++k) r.support[k] = sideSupport(gx, gy, r.pose, r.width, r.height, k, 0.0, p);
  return r;
}

constexpr double kTurnStepDeg = 1.0;
constexpr int kTurnSteps = 3;
constexpr int kExtraTurnSteps = 3;

// Sharpness of the measured sides at a trial angle. Each sample along a side votes for the
// offsets across the side where its edge has a local maximum (sub-sample, shared between the
// two nearest offsets); per side of a measured axis, the most votes at one offset within
// +-kSharpRangePx of the side's line, as a share of its samples, summed. At the right angle a
// straight edge has its maxima at one offset along the whole side; turned, they spread over
// several. Every maximum's vote is the same, strong or weak: summed magnitudes let the strong
// edge of a neighbour a few pixels beside the face win the angle by lining up along part of a
// side, and a side's strong edge against a dark gap keeps its summed profile near its top over
// a degree or more (capped or not), which leaves the angle to the shorter sides.
constexpr double kSharpRangePx = 1;
constexpr int kMaxSharpOffsets = 61;  // 2 * kSharpRangePx / stepPx + 1 at most (stepPx >= 1/30)
// With `inner`, only offsets up to kInnerReachPx outward count (see measureRectangle).
constexpr double kInnerReachPx = 0.5;
double sharpness(const cv::Mat& gx, const cv::Mat& gy, const CaliperResult& r, double angleDeg,
                 const CaliperParams& p, bool inner) {
  contour::Pose2 pose = r.pose;
  pose.angleDeg = angleDeg;
  const int n = std::min((kMaxSharpOffsets - 1) / 2, static_cast<int>(std::lround(kSharpRangePx / p.stepPx)));
  const int last = inner ? n + static_cast<int>(std::lround(kInnerReachPx / p.stepPx)) : 2 * n;
  // The edge one step beyond either end of the range: a maximum at an end is told from a slope.
  const int m = n + 1;
  std::array<double, kMaxSharpOffsets> votes{};
  std::array<double, kMaxSharpOffsets + 2> e{};
  double sum = 0;
  for (int k = 0; k < 4; ++k) {
    if (!r.measured[k % 2]) continue;
    const SideGeometry g(pose, r.width, r.height, k, p);
    votes.fill(0.0);
    for (int j = 0; j < g.samples; ++j) {
      const double along = g.along(j);
      for (int i = 0; i <= 2 * m; ++i) e[i] = g.edge(gx, gy, along, (i - m) * p.stepPx, p);
      for (int i = 1; i < 2 * m; ++i) {
        if (!(e[i] > 0 && e[i] > e[i - 1] && e[i] >= e[i + 1])) continue;
        const double at = i - 1 + contour::parabolicPeak(e[i - 1], e[i], e[i + 1]);  // index into votes
        const int b = static_cast<int>(std::floor(at));
        const double f = at - b;
        if (b >= 0 && b <= 2 * n) votes[b] += 1 - f;
        if (b + 1 >= 0 && b + 1 <= 2 * n) votes[b + 1] += f;
      }
    }
    sum += *std::max_element(votes.begin(), votes.begin() + last + 1) / g.samples;
  }
  return sum;
}

// The angle of the sharpest sides: a coarse scan of kTurnSteps x kTurnStepDeg either way,
// continued up to kExtraTurnSteps further while the sharpest lies at its end (the similarity
// search may end a few degrees off where a side shows little edge), then the step halved
// twice around the best, a parabola through the last three.
double sharpestAngle(const cv::Mat& gx, const cv::Mat& gy, const CaliperResult& r, const CaliperParams& p,
                     bool inner) {
  double step = kTurnStepDeg, centre = r.pose.angleDeg, bestValue = -1;
  int lo = -kTurnSteps, hi = kTurnSteps, best = 0;
  auto trial = [&](int i) {
    const double v = sharpness(gx, gy, r, centre + i * step, p, inner);
    if (v <= bestValue) return false;
    bestValue = v;
    best = i;
    return true;
  };
  for (int i = lo; i <= hi; ++i) trial(i);
  for (bool better = true; better;) {
    if (best == lo && lo > -kTurnSteps - kExtraTurnSteps)
      better = trial(--lo);
    else if (best == hi && hi < kTurnSteps + kExtraTurnSteps)
      better = trial(++hi);
    else
      better = false;
  }
  centre += best * step;
  for (int round = 0; round < 2; ++round) {
    step /= 2;
    const double fm = sharpness(gx, gy, r, centre - step, p, inner), f0 = sharpness(gx, gy, r, centre, p, inner),
                 fp = sharpness(gx, gy, r, centre + step, p, inner);
    if (fm > f0 && fm >= fp) centre -= step;
    else if (fp > f0) centre += step;
    else return centre + step * contour::parabolicPeak(fm, f0, fp);
  }
  return centre;
}

// Peak offset (sub-pixel) of one half of side k (half 0: along < 0) within +-kHalfRangePx of
// the side's line; NaN without a clear peak.
constexpr double kHalfRangePx = 2;
double halfPeak(const cv::Mat& gx, const cv::Mat& gy, const contour::Pose2& pose, double w, double h, int side,
                int half, const CaliperParams& p) {
  const SideGeometry g(pose, w, h, side, p);
  const int n = static_cast<int>(std::lround(kHalfRangePx / p.stepPx));
  std::array<double, 64> prof{};  // 2 * kHalfRangePx / stepPx + 1 samples
  const int count = 2 * n + 1;
  addSpan(g, gx, gy, half ? g.samples / 2 : 0, half ? g.samples : g.samples / 2, n, p, prof.data());
  int best = 0;
  for (int i = 1; i < count; ++i)
    if (prof[i] > prof[best]) best = i;
  if (best == 0 || best == count - 1 || prof[best] <= 0) return std::numeric_limits<double>::quiet_NaN();
  return (best - n + contour::parabolicPeak(prof[best - 1], prof[best], prof[best + 1])) * p.stepPx;
}

// Rotation (degrees) that best aligns the measured sides with their edges: each side's tilt
// from the offsets of its two halves, the mean over the sides of the measured axes.
double sideRotationDeg(const cv::Mat& gx, const cv::Mat& gy, const CaliperResult& r, const CaliperParams& p) {
  double sum = 0, weight = 0;
  for (int k = 0; k < 4; ++k) {
    if (!r.measured[k % 2]) continue;
    const double d0 = halfPeak(gx, gy, r.pose, r.width, r.height, k, 0, p);
    const double d1 = halfPeak(gx, gy, r.pose, r.width, r.height, k, 1, p);
    if (!std::isfinite(d0) || !std::isfinite(d1)) continue;
    const SideGeometry g(r.pose, r.width, r.height, k, p);
    // The offset grows along the side by -sin(rotation) per unit of length.
    const double len = g.usable / 2;
    sum += -std::atan2(d1 - d0, len) * len;
    weight += len;
  }
  return weight > 0 ? sum / weight * 180.0 / CV_PI : 0.0;
}

constexpr double kMinRotationDeg = 0.02;
constexpr double kNearRangePx = 8;
constexpr int kTurnPasses = 2;
constexpr double kRescanStepDeg = 0.5;  // trial angles of remeasureTurned ...
constexpr int kRescanSteps = 10;        // ... this many steps either way
constexpr double kRescanBelowSupport = 0.9;  // faces whose weakest side has less support are checked
constexpr double kRescanGain = 1.2;     // how much sharper the face must be measured there
constexpr double kRescanRangePx = 6, kRescanSampleStepPx = 1, kRescanSpacingPx = 4;  // the scan's sampling

}  // namespace

void CaliperScratch::reserve(const CaliperParams& params) {
  const size_t samples = 2 * static_cast<size_t>(std::max(1L, std::lround(params.rangePx / params.stepPx))) + 1;
  profile.reserve(samples);
  hits.reserve(samples);
  for (auto* set : {&peaks, &again, &last})
    for (SidePeaks& s : *set) {
      s.offsets.reserve(samples);  // at most one peak per sample
      s.strengths.reserve(samples);
    }
}

CaliperResult measureAtAngle(const cv::Mat& gx, const cv::Mat& gy, const contour::Pose2& pose, double w, double h,
                             const CaliperParams& p, CaliperScratch& sc) {
  return measureOnce(gx, gy, pose, w, h, p, sc.profile, sc.hits, sc.peaks);
}

CaliperResult measureRectangle(const cv::Mat& gx, const cv::Mat& gy, const contour::Pose2& pose, double w, double h,
                               const CaliperParams& p, CaliperScratch& sc) {
  std::vector<double>&profile = sc.profile, &hits = sc.hits;
  std::array<SidePeaks, 4>& peaks = sc.peaks;
  CaliperResult r = measureOnce(gx, gy, pose, w, h, p, profile, hits, peaks);
  if (!r.measured[0] && !r.measured[1]) return r;
  // The angle of the similarity search is good to a degree or two: a side of 300 px then
  // leans across its edge by several pixels. Turned to where the sides are sharpest,
  // measured again. Measured once, the sides lie within a few pixels of their edges: the
  // later measurements search kNearRangePx either way at most. A turn past the first scan
  // started from sides measured far off their angle: turned from the new measurement once more.
  CaliperParams near = p;
  near.rangePx = std::min(p.rangePx, kNearRangePx);
  auto measureTurned = [&](double turn, std::array<SidePeaks, 4>& into) {
    contour::Pose2 at = r.pose;
    at.angleDeg += turn;
    return measureOnce(gx, gy, at, w, h, near, profile, hits, into);
  };
  bool turned = false;
  for (int pass = 0; pass < kTurnPasses; ++pass) {
    const double turn = sharpestAngle(gx, gy, r, p, false) - r.pose.angleDeg;
    if (std::abs(turn) < kMinRotationDeg) break;
    const CaliperResult t = measureTurned(turn, sc.again);
    if (t.measured[0] + t.measured[1] < r.measured[0] + r.measured[1]) break;
    r = t;
    std::swap(peaks, sc.again);  // vector by vector: no allocation
    turned = true;
    if (std::abs(turn) < kTurnSteps * kTurnStepDeg) break;
  }
  // Measured on both axes, each side lies on the innermost edge that fits the face. Beside a
  // box turned against its neighbours, the dark core of the wedge of gap between them has a
  // flank of the same polarity a pixel or two outside the side, straight, parallel to the
  // neighbour and often of more contrast: the sharpness above may follow it along part of the
  // side. Turned once more to where the sides are sharpest on and inside their lines.
  if (r.measured[0] && r.measured[1]) {
    const double turn = sharpestAngle(gx, gy, r, p, true) - r.pose.angleDeg;
    if (std::abs(turn) >= kMinRotationDeg) {
      const CaliperResult t = measureTurned(turn, sc.again);
      if (t.measured[0] && t.measured[1]) {
        r = t;
        std::swap(peaks, sc.again);
        turned = true;
      }
    }
  }
  if (!turned) return r;
  // Close to the edges now: the two halves of each side give the last tenths of a degree.
  const double fine = sideRotationDeg(gx, gy, r, p);
  if (std::abs(fine) >= kMinRotationDeg && std::abs(fine) < kTurnStepDeg) {
    const CaliperResult t = measureTurned(fine, sc.last);
    if (t.measured[0] + t.measured[1] >= r.measured[0] + r.measured[1]) {
      std::swap(peaks, sc.last);
      return t;
    }
  }
  return r;
}

bool remeasureTurned(const cv::Mat& gx, const cv::Mat& gy, double w, double h, const CaliperParams& p,
                     CaliperScratch& sc, CaliperResult& r) {
  // A face measured on neither axis (its sides' edges, at its angle, pair nowhere at the
  // model's size) is measured anew too: a trial must pair at least one axis.
  const int axes = std::max(1, r.measured[0] + r.measured[1]);
  const double weakest = *std::min_element(r.support.begin(), r.support.end());
  if (weakest >= kRescanBelowSupport) return false;
  CaliperParams near = p;
  near.rangePx = std::min(p.rangePx, kNearRangePx);
  // The scan samples coarser: it only has to tell the sharpest angle.
  CaliperParams scan = near;
  scan.rangePx = std::min(p.rangePx, kRescanRangePx);
  scan.stepPx = std::max(p.stepPx, kRescanSampleStepPx);
  scan.spacingPx = std::max(p.spacingPx, kRescanSpacingPx);
  const contour::Pose2 from = r.pose;
  // The measurement at `turn` from r's angle, and its sharpness; -1 with fewer axes measured.
  auto trial = [&](double turn, const CaliperParams& q, CaliperResult& t) {
    contour::Pose2 at = from;
    at.angleDeg += turn;
    t = measureOnce(gx, gy, at, w, h, q, sc.profile, sc.hits, sc.again);
    return t.measured[0] + t.measured[1] < axes ? -1.0 : sharpness(gx, gy, t, t.pose.angleDeg, q, true);
  };
  const double now = sharpness(gx, gy, r, r.pose.angleDeg, scan, true);
  double best = now * kRescanGain, bestTurn = 0;
  CaliperResult t;
  for (int k = -kRescanSteps; k <= kRescanSteps; ++k) {
    if (k == 0) continue;
    const double v = trial(k * kRescanStepDeg, scan, t);
    if (v > best) {
      best = v;
      bestTurn = k * kRescanStepDeg;
    }
  }
  if (bestTurn == 0) return false;
  double turn = bestTurn;
  for (const double d : {-kRescanStepDeg / 2, kRescanStepDeg / 2}) {
    const double v = trial(bestTurn + d, scan, t);
    if (v > best) {
      best = v;
      turn = bestTurn + d;
    }
  }
  // Turned onto a neighbour's edges or print, part of a side loses its edge: the new face must
  // have no side with less support than the weakest of r.
  auto holds = [&](const CaliperResult& c) { return *std::min_element(c.support.begin(), c.support.end()) >= weakest; };
  if (trial(turn, near, t) < 0 || !holds(t)) return false;
  r = t;
  std::swap(sc.peaks, sc.again);
  // Close to the edges now: the two halves of each side give the last tenths of a degree.
  const double fine = sideRotationDeg(gx, gy, r, p);
  if (std::abs(fine) >= kMinRotationDeg && std::abs(fine) < kRescanStepDeg && trial(turn + fine, near, t) >= 0 &&
      holds(t)) {
    r = t;
    std::swap(sc.peaks, sc.again);
  }
  return true;
}

}  // namespace pv::position
