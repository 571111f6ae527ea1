#include "pipeline/match2d/shape_matcher.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "common/angles.h"
#include "pipeline/match2d/search_grid.h"
#include "pipeline/match2d/shape_kernel.h"

namespace pv::match2d {
namespace {

constexpr int kMaxLevels = 6;
constexpr int kMinTopSide = 12;       // template short side on the top level, pixels
constexpr int kMinTopFeatures = 16;
constexpr int kDefaultFeatures = 400;  // full resolution
constexpr double kCoarseSlack = 0.15;  // top-level threshold below minScore
constexpr double kMaxCoarseStep = 20;  // degrees
constexpr int kTopCodeTolerance = 0;
constexpr double kTopShare = 0.6;      // top-level threshold = kTopShare * minScore
constexpr int kExtraPlaces = 12;       // top-level places kept beyond 4 per wanted match

int featuresAt(int base, int level) { return std::max(24, base >> level); }

}  // namespace

Expected<ShapeMatcher> ShapeMatcher::create(const cv::Mat& templ, const cv::Mat& mask,
                                            const MatchParams& params) {
  if (auto ok = params.validate(); !ok) return std::unexpected(ok.error());
  if (templ.empty() || templ.type() != CV_8UC1)
    return fail(Errc::kInvalidArgument, "template: need a non-empty 8-bit mono image");
  if (templ.cols < 8 || templ.rows < 8)
    return fail(Errc::kInvalidArgument, "template: smaller than 8x8 pixels");
  if (!mask.empty() && (mask.size() != templ.size() || mask.type() != CV_8UC1))
    return fail(Errc::kInvalidArgument, "mask: must be 8-bit mono of the template's size");
  ShapeMatcher m;
  m.params_ = params;
  m.size_ = templ.size();
  m.centre_ = {(templ.cols - 1) / 2.0, (templ.rows - 1) / 2.0};
  m.rule_.codeTolerance = 1;
  const int base = params.maxFeatures > 0 ? params.maxFeatures : kDefaultFeatures;
  cv::Mat t = templ, mk;
  if (!mask.empty()) cv::threshold(mask, mk, 0, 255, cv::THRESH_BINARY);
  for (int l = 0; l <= kMaxLevels; ++l) {
    if (l > 0) {
      cv::pyrDown(t, t);
      if (!mk.empty()) {
        cv::pyrDown(mk, mk);
        cv::threshold(mk, mk, 127, 255, cv::THRESH_BINARY);
      }
    }
    if (std::min(t.cols, t.rows) < 6) break;
    Level lv;
    templateContour(t, mk, m.centre_ / (1 << l), static_cast<float>(params.minContrast),
                    featuresAt(base, l), lv.pts);
    if (l > 0 && static_cast<int>(lv.pts.size()) < kMinTopFeatures) break;
    for (const auto& p : lv.pts) lv.radius = std::max(lv.radius, std::hypot(p.x, p.y) * 1.0);
    m.levels_.push_back(std::move(lv));
  }
  if (m.levels_.empty() || m.levels_[0].pts.size() < static_cast<size_t>(kMinTopFeatures))
    return fail(Errc::kInvalidArgument,
                "template: fewer than 16 edge points reach the minimum contrast " +
                    std::to_string(params.minContrast) + " (lower --min-contrast?)");
  return m;
}

int ShapeMatcher::levelsFor(cv::Size image) const {
  const int maxL = static_cast<int>(levels_.size()) - 1;
  if (params_.pyramidLevels >= 0) return std::min(params_.pyramidLevels, maxL);
  return std::min(autoPyramidLevels(size_, image, params_.scaleMin, kMinTopSide), maxL);
}

double ShapeMatcher::angleStep(int level) const {
  // One pixel of travel at the farthest point: the dilation absorbs half a step.
  const double r = levels_[level].radius * params_.scaleMax;
  double step = rad2deg(1.0 / std::max(r, 1.0));
  if (level == 0 && params_.angleStep > 0) step = params_.angleStep;
  return std::min(step, kMaxCoarseStep);
}

double ShapeMatcher::scaleStep(int level) const {
  if (params_.scaleStep > 0) return params_.scaleStep * (1 << level);
  return 1.0 / std::max(levels_[level].radius, 1.0);
}

void ShapeMatcher::prepare(const cv::Mat& gray, int level, int top, ImageLevel& out) const {
  cv::Mat codes, dilated;
  contour::computeEdgeCodes(gray, static_cast<float>(params_.minContrast), true, out.gx, out.gy, codes);
  // The top level is searched on a coarse grid, so edges are widened by a pixel there; below,
  // the grid is fine and an exact hit keeps textured parts from scoring wrong poses high.
  contour::dilateCodes(codes, level == top ? 1 : 0, dilated);
  // On the top level a wider position tolerance meets dense texture; accepting only the exact
  // direction code there keeps background clutter from scoring like the part.
  contour::MatchRule rule = rule_;
  if (level == top) rule.codeTolerance = kTopCodeTolerance;
  contour::computeResponses(dilated, rule, out.responses);
  out.rows = gray.rows;
}

std::vector<Match> ShapeMatcher::coarse(const ImageLevel& img, int level) const {
  const auto& pts = levels_[level].pts;
  const int n = static_cast<int>(pts.size());
  const auto angles = gridSamples(params_.angleMin, params_.angleMax, angleStep(level), params_.fullCircle());
  const auto scales = gridSamples(params_.scaleMin, params_.scaleMax, scaleStep(level), false);
  const cv::Rect window(0, 0, img.responses.cols, img.rows);
  cv::Mat best(window.size(), CV_16U, cv::Scalar(0)), bestIdx(window.size(), CV_32S, cv::Scalar(0)), map;
  std::vector<contour::PlacedPoint> placed;
  const int nA = static_cast<int>(angles.size());
  for (size_t si = 0; si < scales.size(); ++si)
    for (int ai = 0; ai < nA; ++ai) {
      contour::placeTemplate(pts, -angles[ai], scales[si], placed);
      contour::similarityMap(img.responses, img.rows, placed, window, map);
      const int idx = static_cast<int>(si) * nA + ai;
      for (int y = 0; y < map.rows; ++y) {
        const auto* mp = map.ptr<std::uint16_t>(y);
        auto* bp = best.ptr<std::uint16_t>(y);
        int* ip = bestIdx.ptr<int>(y);
        for (int x = 0; x < map.cols; ++x)
          if (mp[x] > bp[x]) { bp[x] = mp[x]; ip[x] = idx; }
      }
    }
  // Exact codes on the top level score a true pose lower than the final measure does.
  const int needed = std::max(1, static_cast<int>(std::ceil(kTopShare * params_.minScore * n)));
  cv::Mat dil;
  cv::dilate(best, dil, cv::Mat());
  std::vector<Match> peaks;
  for (int y = 0; y < best.rows; ++y)
    for (int x = 0; x < best.cols; ++x) {
      const int v = best.at<std::uint16_t>(y, x);
      if (v < needed || v < dil.at<std::uint16_t>(y, x) || v == 0) continue;
      const int idx = bestIdx.at<int>(y, x);
      peaks.push_back({double(x), double(y), angles[idx % nA], scales[idx / nA], double(v) / n});
    }
  MatchParams p = params_;
  p.maxMatches = 4 * params_.maxMatches + kExtraPlaces;
  const auto places = suppressOverlaps(std::move(peaks), std::min(size_.width, size_.height) / double(1 << level), p);
  // The top level is small and forgiving, so a wrong pose can win at the right place (a
  // half-symmetric part, a scale range). Every place therefore goes down with its best few
  // poses that are clearly apart, and the finer levels decide.
  std::vector<Match> out;
  std::vector<std::vector<contour::PlacedPoint>> poses(scales.size() * angles.size());
  for (size_t si = 0; si < scales.size(); ++si)
    for (int ai = 0; ai < nA; ++ai) contour::placeTemplate(pts, -angles[ai], scales[si], poses[si * nA + ai]);
  for (const Match& place : places) {
    std::vector<Match> local;
    for (size_t i = 0; i < poses.size(); ++i) {
      int bestV = -1, bx = 0, by = 0;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int v = scorePoseEarly(img.responses, img.rows, poses[i], int(place.x) + dx, int(place.y) + dy, needed);
          if (v > bestV) { bestV = v; bx = dx; by = dy; }
        }
      if (bestV >= needed)
        local.push_back({place.x + bx, place.y + by, angles[i % nA], scales[i / nA], double(bestV) / n});
    }
    std::sort(local.begin(), local.end(), [](const Match& a, const Match& b) { return a.score > b.score; });
    const double step = angleStep(level);
    std::vector<Match> chosen;
    for (const Match& m : local) {
      const bool near = std::any_of(chosen.begin(), chosen.end(), [&](const Match& c) {
        return angleDiffDeg(c.angle, m.angle) <= 2.5 * step;
      });
      if (near) continue;
      chosen.push_back(m);
      if (chosen.size() >= 4) break;
    }
    out.insert(out.end(), chosen.begin(), chosen.end());
  }
  return out;
}

Match ShapeMatcher::refine(const std::vector<cv::Mat>& gray, int top, Match cand) const {
  const bool scaleRange = params_.scaleMax > params_.scaleMin;
  std::vector<contour::PlacedPoint> placed;
  ImageLevel img;
  int x = cvRound(cand.x), y = cvRound(cand.y);
  cv::Point off;
  for (int l = top - 1; l >= 0; --l) {
    x *= 2;
    y *= 2;
    // Only the neighbourhood of the candidate is needed below the top level.
    const int half = static_cast<int>(std::ceil(levels_[l].radius * params_.scaleMax)) + 8;
    const cv::Rect roi = cv::Rect(x - half, y - half, 2 * half + 1, 2 * half + 1) &
                         cv::Rect(0, 0, gray[l].cols, gray[l].rows);
    if (roi.width < 8 || roi.height < 8) return cand;
    prepare(gray[l](roi), l, top, img);
    off = roi.tl();
    const auto& pts = levels_[l].pts;
    const double step = 0.5 * angleStep(l), sstep = 0.5 * scaleStep(l);
    int best = -1, bx = x, by = y;
    Match bestPose = cand;
    for (int k = -4; k <= 4; ++k)
      for (int ks = scaleRange ? -2 : 0; ks <= (scaleRange ? 2 : 0); ++ks) {
        const double a = cand.angle + k * step;
        const double s = std::clamp(cand.scale + ks * sstep, params_.scaleMin, params_.scaleMax);
        contour::placeTemplate(pts, -a, s, placed);
        for (int dy = -2; dy <= 2; ++dy)
          for (int dx = -2; dx <= 2; ++dx) {
            const int v = scorePoseEarly(img.responses, img.rows, placed, x + dx - off.x,
                                         y + dy - off.y, best + 1);
            if (v > best) { best = v; bx = x + dx; by = y + dy; bestPose.angle = a; bestPose.scale = s; }
          }
      }
    cand = bestPose;
    cand.score = double(best) / pts.size();
    x = bx;
    y = by;
    // Exact hits score lower than the final measure; only a pose that lost most of its
    // points is given up here.
    if (cand.score < 0.5 * (params_.minScore - kCoarseSlack)) return cand;
  }
  if (top == 0) {  // no pyramid: the top level is the full image
    prepare(gray[0], 0, 0, img);
    off = {0, 0};
  }
  // Full resolution: least-squares fit of the contour to the edges.
  const auto& pts = levels_[0].pts;
  contour::FitParams fp;
  fp.searchPx = 2.0;
  fp.minMagnitude = static_cast<float>(params_.minContrast);
  fp.ignorePolarity = rule_.ignorePolarity;
  const contour::Pose2 start{double(x - off.x), double(y - off.y), -cand.angle};
  SimilarityFit fit;
  if (scaleRange) {
    fit = fitSimilarity(img.gx, img.gy, pts, start, cand.scale, fp);
  } else {
    const contour::FitResult f = contour::fitToEdges(img.gx, img.gy, pts, start, cand.scale, fp);
    fit.pose = f.pose;
    fit.scale = cand.scale;
    fit.inliers = f.inliers;
  }
  cand.x = x;
  cand.y = y;
  const bool sane = std::hypot(fit.pose.x - start.x, fit.pose.y - start.y) < 3.0 &&
                    std::abs(fit.pose.angleDeg - start.angleDeg) < 2 * angleStep(0) + 1.0 &&
                    std::abs(fit.scale - cand.scale) < 3 * scaleStep(0) &&
                    fit.inliers >= static_cast<int>(pts.size()) / 4;
  if (sane) {
    cand.x = fit.pose.x + off.x;
    cand.y = fit.pose.y + off.y;
    cand.angle = -fit.pose.angleDeg;
    cand.scale = std::clamp(fit.scale, params_.scaleMin, params_.scaleMax);
  } else {
    fp.iterations = 0;  // score the discrete pose as it is
    fit.inliers = contour::fitToEdges(img.gx, img.gy, pts, start, cand.scale, fp).inliers;
  }
  cand.score = double(fit.inliers) / pts.size();
  cand.angle = normalizeAngle(cand.angle, params_);
  return cand;
}

Expected<std::vector<Match>> ShapeMatcher::find(const cv::Mat& image) const {
  if (image.empty() || image.type() != CV_8UC1)
    return fail(Errc::kInvalidArgument, "image: need a non-empty 8-bit mono image");
  if (image.cols < size_.width || image.rows < size_.height)
    return fail(Errc::kInvalidArgument, "template (" + std::to_string(size_.width) + "x" +
                                            std::to_string(size_.height) +
                                            ") is larger than the image (" +
                                            std::to_string(image.cols) + "x" +
                                            std::to_string(image.rows) + ")");
  const int top = levelsFor(image.size());
  std::vector<cv::Mat> gray;
  buildPyramid(image, top, gray);
  ImageLevel topLevel;
  prepare(gray[top], top, top, topLevel);
  const auto cands = coarse(topLevel, top);
  std::vector<Match> out;
  for (const Match& c : cands) {
    const Match r = refine(gray, top, c);
    if (r.score >= params_.minScore) out.push_back(r);
  }
  return suppressOverlaps(std::move(out), std::min(size_.width, size_.height), params_);
}

}  // namespace pv::match2d
