#include "pipeline/match2d/ncc_matcher.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "common/angles.h"
#include "pipeline/match2d/search_grid.h"

namespace pv::match2d {
namespace {

constexpr int kMaxLevels = 6;
constexpr int kMinTopSide = 12;       // template short side on the top level, pixels
constexpr double kCoarseSlack = 0.25;  // top-level threshold below minScore (blur, grid)
constexpr double kMaxCoarseStep = 20;  // degrees

// Correlation map with the degenerate values of flat patches (NaN, inf) sent to -1.
void sanitize(cv::Mat& r) {
  cv::patchNaNs(r, -1.0);
  cv::threshold(r, r, 1.0, 1.0, cv::THRESH_TRUNC);
  cv::max(r, -1.0, r);
}

}  // namespace

Expected<NccMatcher> NccMatcher::create(const cv::Mat& templ, const cv::Mat& mask,
                                        const MatchParams& params) {
  if (auto ok = params.validate(); !ok) return std::unexpected(ok.error());
  if (templ.empty() || templ.type() != CV_8UC1)
    return fail(Errc::kInvalidArgument, "template: need a non-empty 8-bit mono image");
  if (templ.cols < 4 || templ.rows < 4)
    return fail(Errc::kInvalidArgument, "template: smaller than 4x4 pixels");
  if (!mask.empty() && (mask.size() != templ.size() || mask.type() != CV_8UC1))
    return fail(Errc::kInvalidArgument, "mask: must be 8-bit mono of the template's size");
  NccMatcher m;
  m.params_ = params;
  cv::Mat bin(templ.size(), CV_8U, cv::Scalar(255));
  if (!mask.empty()) cv::threshold(mask, bin, 0, 255, cv::THRESH_BINARY);
  if (cv::countNonZero(bin) < 16)
    return fail(Errc::kInvalidArgument, "mask: fewer than 16 template pixels are selected");
  buildPyramid(templ, kMaxLevels, m.templ_);
  m.mask_.resize(m.templ_.size());
  m.mask_[0] = bin;
  for (size_t l = 1; l < m.mask_.size(); ++l) {
    cv::pyrDown(m.mask_[l - 1], m.mask_[l]);
    cv::threshold(m.mask_[l], m.mask_[l], 127, 255, cv::THRESH_BINARY);
  }
  m.centre_ = {(templ.cols - 1) / 2.0, (templ.rows - 1) / 2.0};
  const double radius = 0.5 * std::hypot(templ.cols, templ.rows) *
                        0.5 * (params.scaleMin + params.scaleMax);
  m.angleStep_ = params.angleStep > 0 ? params.angleStep
                                      : std::clamp(rad2deg(2.0 / radius), 0.25, 2.0);
  m.scaleStep_ = params.scaleStep > 0 ? params.scaleStep : 1.5 / radius;
  return m;
}

Expected<void> NccMatcher::checkImage(const cv::Mat& image) const {
  if (image.empty() || image.type() != CV_8UC1)
    return fail(Errc::kInvalidArgument, "image: need a non-empty 8-bit mono image");
  if (image.cols < templ_[0].cols || image.rows < templ_[0].rows)
    return fail(Errc::kInvalidArgument, "template (" + std::to_string(templ_[0].cols) + "x" +
                                            std::to_string(templ_[0].rows) +
                                            ") is larger than the image (" +
                                            std::to_string(image.cols) + "x" +
                                            std::to_string(image.rows) + ")");
  return {};
}

int NccMatcher::levelsFor(cv::Size image) const {
  const int maxL = static_cast<int>(templ_.size()) - 1;
  if (params_.pyramidLevels >= 0) return std::min(params_.pyramidLevels, maxL);
  return std::min(autoPyramidLevels(templ_[0].size(), image, params_.scaleMin, kMinTopSide),
                  maxL);
}

NccMatcher::Eval NccMatcher::evalAt(const NccImage& img, int level, cv::Size canvas,
                                    double angle, double scale, cv::Point2d centre, int radius,
                                    bool subPixel) const {
  Eval out;
  const double f = 1.0 / (1 << level);
  cv::Mat t, m;
  warpTemplate(templ_[level], mask_[level], centre_ * f, angle, scale, canvas, t, m);
  NccProbe probe;
  makeProbe(t, m, probe);
  if (probe.count < 8) return out;
  const cv::Point2d cc((canvas.width - 1) / 2.0, (canvas.height - 1) / 2.0);
  const cv::Point tl(cvRound(centre.x - cc.x) - img.offset.x, cvRound(centre.y - cc.y) - img.offset.y);
  cv::Rect win(tl.x - radius, tl.y - radius, 2 * radius + 1, 2 * radius + 1);
  win &= cv::Rect(0, 0, img.f32.cols - canvas.width + 1, img.f32.rows - canvas.height + 1);
  if (win.empty()) return out;
  cv::Mat r;
  nccWindow(img, probe, win.tl(), win.size(), r);
  double best;
  cv::Point loc;
  cv::minMaxLoc(r, nullptr, &best, nullptr, &loc);
  cv::Point2d sub(loc);
  if (subPixel) {
    const float f0 = r.at<float>(loc);
    if (loc.x > 0 && loc.x + 1 < r.cols)
      sub.x += parabolaPeak(r.at<float>(loc.y, loc.x - 1), f0, r.at<float>(loc.y, loc.x + 1));
    if (loc.y > 0 && loc.y + 1 < r.rows)
      sub.y += parabolaPeak(r.at<float>(loc.y - 1, loc.x), f0, r.at<float>(loc.y + 1, loc.x));
  }
  out.score = best;
  out.pos = cv::Point2d(win.x + img.offset.x, win.y + img.offset.y) + sub + cc;
  return out;
}

std::vector<Match> NccMatcher::coarseCandidates(const cv::Mat& img, int level, cv::Size canvas,
                                                const std::vector<double>& angles,
                                                const std::vector<double>& scales,
                                                double threshold, int maxCount) const {
  const double f = 1.0 / (1 << level);
  cv::Mat best(img.rows - canvas.height + 1, img.cols - canvas.width + 1, CV_32F,
               cv::Scalar(-2));
  cv::Mat bestIdx(best.size(), CV_32S, cv::Scalar(0));
  cv::Mat t, m, r;
  const int nAngles = static_cast<int>(angles.size());
  for (size_t si = 0; si < scales.size(); ++si) {
    for (int ai = 0; ai < nAngles; ++ai) {
      warpTemplate(templ_[level], mask_[level], centre_ * f, angles[ai], scales[si], canvas, t, m);
      cv::matchTemplate(img, t, r, cv::TM_CCOEFF_NORMED, m);
      sanitize(r);
      const int idx = static_cast<int>(si) * nAngles + ai;
      for (int y = 0; y < r.rows; ++y) {
        const float* rp = r.ptr<float>(y);
        float* bp = best.ptr<float>(y);
        int* ip = bestIdx.ptr<int>(y);
        for (int x = 0; x < r.cols; ++x)
          if (rp[x] > bp[x]) { bp[x] = rp[x]; ip[x] = idx; }
      }
    }
  }
  cv::Mat dil;
  cv::dilate(best, dil, cv::Mat());
  const cv::Point2d cc((canvas.width - 1) / 2.0, (canvas.height - 1) / 2.0);
  std::vector<Match> peaks;
  for (int y = 0; y < best.rows; ++y)
    for (int x = 0; x < best.cols; ++x) {
      const float v = best.at<float>(y, x);
      if (v < threshold || v < dil.at<float>(y, x)) continue;
      const int idx = bestIdx.at<int>(y, x);
      peaks.push_back({x + cc.x, y + cc.y, angles[idx % nAngles], scales[idx / nAngles], v});
    }
  MatchParams p = params_;
  p.maxMatches = maxCount;
  const double minDim = std::min(templ_[level].cols, templ_[level].rows);
  return suppressOverlaps(std::move(peaks), minDim, p);
}

// Only the neighbourhood of a candidate is prepared for the direct kernel on each level.
void NccMatcher::prepareAround(const cv::Mat& gray, cv::Size canvas, cv::Point2d centre, NccImage& out) const {
  constexpr int kMargin = 12;  // window radius plus the drift of the full-resolution refinement
  const cv::Rect want(cvRound(centre.x) - canvas.width / 2 - kMargin, cvRound(centre.y) - canvas.height / 2 - kMargin,
                      canvas.width + 2 * kMargin, canvas.height + 2 * kMargin);
  const cv::Rect roi = want & cv::Rect(0, 0, gray.cols, gray.rows);
  prepareNccImage(gray(roi), out);
  out.offset = roi.tl();
}

Match NccMatcher::refine(const std::vector<cv::Mat>& pyr, int top, Match cand) const {
  NccImage img;
  const bool scaleRange = params_.scaleMax > params_.scaleMin;
  auto clampScale = [&](double s) { return std::clamp(s, params_.scaleMin, params_.scaleMax); };
  cv::Point2d pos(cand.x, cand.y);
  for (int l = top - 1; l >= 0; --l) {
    pos *= 2.0;
    const cv::Size canvas = rotationCanvas(templ_[l].size(), params_.scaleMax, pyr[l].size());
    prepareAround(pyr[l], canvas, pos, img);
    const double step = std::min(angleStep_ * (1 << l), kMaxCoarseStep);
    const double sstep = scaleStep_ * (1 << l);
    Eval best;
    Match bestPose = cand;
    for (int k = -2; k <= 2; ++k)
      for (int ks = scaleRange ? -1 : 0; ks <= (scaleRange ? 1 : 0); ++ks) {
        const double a = cand.angle + k * step, s = clampScale(cand.scale + ks * sstep);
        const Eval e = evalAt(img, l, canvas, a, s, pos, 2, false);
        if (e.score > best.score) { best = e; bestPose.angle = a; bestPose.scale = s; }
      }
    if (best.score < -1) {  // the pose left the image on the way down
      cand.score = -2;
      return cand;
    }
    cand = bestPose;
    pos = best.pos;
    cand.score = best.score;
  }
  // Full resolution: bracket halving in angle (and scale), then parabolas, then sub-pixel.
  const cv::Size canvas = rotationCanvas(templ_[0].size(), params_.scaleMax, pyr[0].size());
  if (img.f32.empty()) prepareAround(pyr[0], canvas, pos, img);
  auto score = [&](double a, double s) { return evalAt(img, 0, canvas, a, s, pos, 2, false); };
  Eval centreEval = score(cand.angle, cand.scale);
  double delta = angleStep_ / 2, fm = -2, fp = -2;
  for (int it = 0; it < 3; ++it, delta /= 2) {
    const Eval em = score(cand.angle - delta, cand.scale), ep = score(cand.angle + delta, cand.scale);
    fm = em.score; fp = ep.score;
    if (em.score > centreEval.score && em.score >= ep.score) {
      cand.angle -= delta; centreEval = em; pos = em.pos; fm = -2;
    } else if (ep.score > centreEval.score) {
      cand.angle += delta; centreEval = ep; pos = ep.pos; fp = -2;
    }
  }
  delta *= 2;
  if (fm > -2 && fp > -2) cand.angle += delta * parabolaPeak(fm, centreEval.score, fp);
  if (scaleRange) {
    const double ds = scaleStep_ / 2;
    const double sm = score(cand.angle, clampScale(cand.scale - ds)).score;
    const double sp = score(cand.angle, clampScale(cand.scale + ds)).score;
    cand.scale = clampScale(cand.scale + ds * parabolaPeak(sm, centreEval.score, sp));
  }
  const Eval fin = evalAt(img, 0, canvas, cand.angle, cand.scale, pos, 2, true);
  cand.x = fin.pos.x;
  cand.y = fin.pos.y;
  cand.score = std::max(fin.score, centreEval.score);
  cand.angle = normalizeAngle(cand.angle, params_);
  return cand;
}

Expected<std::vector<Match>> NccMatcher::find(const cv::Mat& image) const {
  if (auto ok = checkImage(image); !ok) return std::unexpected(ok.error());
  const int top = levelsFor(image.size());
  std::vector<cv::Mat> pyr;
  buildPyramid(image, top, pyr);
  const double step = std::min(angleStep_ * (1 << top), kMaxCoarseStep);
  const auto angles = gridSamples(params_.angleMin, params_.angleMax, step, params_.fullCircle());
  const auto scales = gridSamples(params_.scaleMin, params_.scaleMax, scaleStep_ * (1 << top), false);
  const cv::Size canvas = rotationCanvas(templ_[top].size(), params_.scaleMax, pyr[top].size());
  const double thr = top > 0 ? params_.minScore - kCoarseSlack : params_.minScore - 0.1;
  auto cands = coarseCandidates(pyr[top], top, canvas, angles, scales, thr,
                                2 * params_.maxMatches + 4);
  std::vector<Match> out;
  for (Match& c : cands) {
    Match r = refine(pyr, top, c);
    if (r.score >= params_.minScore) out.push_back(r);
  }
  return suppressOverlaps(std::move(out), std::min(templ_[0].cols, templ_[0].rows), params_);
}

Expected<std::vector<Match>> NccMatcher::findExhaustive(const cv::Mat& image) const {
  if (auto ok = checkImage(image); !ok) return std::unexpected(ok.error());
  const auto angles = gridSamples(params_.angleMin, params_.angleMax, angleStep_, params_.fullCircle());
  const auto scales = gridSamples(params_.scaleMin, params_.scaleMax, scaleStep_, false);
  const cv::Size canvas = rotationCanvas(templ_[0].size(), params_.scaleMax, image.size());
  auto cands = coarseCandidates(image, 0, canvas, angles, scales, params_.minScore,
                                params_.maxMatches);
  NccImage prepared;
  prepareNccImage(image, prepared);
  std::vector<Match> out;
  for (Match c : cands) {
    const cv::Point2d pos(c.x, c.y);
    const double f0 = c.score;
    const double fm = evalAt(prepared, 0, canvas, c.angle - angleStep_, c.scale, pos, 1, false).score;
    const double fp = evalAt(prepared, 0, canvas, c.angle + angleStep_, c.scale, pos, 1, false).score;
    const double a = c.angle + angleStep_ * parabolaPeak(fm, f0, fp);
    const Eval fin = evalAt(prepared, 0, canvas, a, c.scale, pos, 1, true);
    out.push_back({fin.pos.x, fin.pos.y, normalizeAngle(a, params_), c.scale, std::max(f0, fin.score)});
  }
  return out;
}

double NccMatcher::scoreAt(const NccImage& image, const Match& pose, int radius) const {
  const cv::Size canvas = rotationCanvas(templ_[0].size(), pose.scale, image.f32.size());
  return evalAt(image, 0, canvas, pose.angle, pose.scale, {pose.x, pose.y}, radius, false).score;
}

}  // namespace pv::match2d
