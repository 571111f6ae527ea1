// Teaching of the 2-D sorting job: a model from an image region, and the offline scale
// optimization of the seed (§2.2).
#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "pipeline/match2d/search_grid.h"
#include "pipeline/match2d/sort2d_job.h"

namespace pv::match2d {
namespace {

struct Split {
  int threshold;
  bool bright;
};

Split splitFor(const cv::Mat& gray, const SegmentationParams& seg) {
  const HistogramSplit h = histogramThreshold(gray);
  return {seg.threshold >= 0 ? seg.threshold : h.threshold,
          seg.object == "auto" ? h.objectBright : seg.object == "bright"};
}

}  // namespace

Expected<TaughtModel> teachFromImage(const cv::Mat& gray, cv::Rect roi, const SegmentationParams& seg) {
  if (gray.empty() || gray.type() != CV_8UC1)
    return fail(Errc::kInvalidArgument, "teach: need a non-empty 8-bit mono image");
  if (roi.width < 8 || roi.height < 8 || (roi & cv::Rect(0, 0, gray.cols, gray.rows)) != roi)
    return fail(Errc::kInvalidArgument, "teach: --roi must be at least 8x8 and inside the " +
                                            std::to_string(gray.cols) + "x" + std::to_string(gray.rows) + " image");
  TaughtModel out;
  out.templ = gray(roi).clone();
  // The threshold comes from the whole image (its histogram has both peaks); the part is the
  // largest region of the region of interest.
  const Split s = splitFor(gray, seg);
  const auto blobs = segmentParts(out.templ, s.threshold, s.bright, std::min(seg.minArea, roi.area() / 20),
                                  roi.area(), seg.openRadius, nullptr);
  out.cog = {(roi.width - 1) / 2.0, (roi.height - 1) / 2.0};
  if (blobs.empty()) return out;
  cv::Mat bin;
  segmentParts(out.templ, s.threshold, s.bright, blobs.front().area, blobs.front().area, seg.openRadius, &bin);
  out.cog = blobs.front().centroid;
  const cv::Mat k = cv::getStructuringElement(cv::MORPH_ELLIPSE, {7, 7});
  cv::dilate(bin, out.mask, k);
  return out;
}

Expected<ScaleOptimization> optimizeScale(const cv::Mat& templ, const cv::Mat& mask,
                                          const std::vector<cv::Mat>& samples,
                                          const SegmentationParams& seg, double scaleMin,
                                          double scaleMax, double step, double angleStep) {
  if (!(scaleMin > 0) || !(scaleMax > scaleMin) || !(step > 0))
    return fail(Errc::kInvalidArgument, "scale optimization: need 0 < scale-min < scale-max and step > 0");
  ScaleOptimization out;
  out.scales = gridSamples(scaleMin, scaleMax, step, false);
  std::vector<NccMatcher> matchers;
  for (double s : out.scales) {
    MatchParams p;
    p.scaleMin = p.scaleMax = s;
    p.angleStep = angleStep;
    p.minScore = -1;
    auto m = NccMatcher::create(templ, mask, p);
    if (!m) return std::unexpected(m.error());
    matchers.push_back(std::move(*m));
  }
  out.meanScore.assign(out.scales.size(), 0.0);
  int used = 0;
  for (const cv::Mat& img : samples) {
    if (img.empty() || img.type() != CV_8UC1) continue;
    const Split sp = splitFor(img, seg);
    const auto blobs = segmentParts(img, sp.threshold, sp.bright, seg.minArea, seg.maxArea, seg.openRadius);
    if (blobs.empty()) continue;
    const cv::Point2d c = blobs.front().centroid;
    std::vector<double> score(out.scales.size(), -1.0);
    for (size_t i = 0; i < matchers.size(); ++i) {
      const cv::Size canvas = rotationCanvas(templ.size(), out.scales[i], {1 << 20, 1 << 20});
      const int hw = canvas.width / 2 + 6, hh = canvas.height / 2 + 6;
      const cv::Rect want(cvRound(c.x) - hw, cvRound(c.y) - hh, 2 * hw + 1, 2 * hh + 1);
      const cv::Rect have = want & cv::Rect(0, 0, img.cols, img.rows);
      cv::Mat crop;
      cv::copyMakeBorder(img(have), crop, have.y - want.y, want.br().y - have.br().y, have.x - want.x,
                         want.br().x - have.br().x, cv::BORDER_REPLICATE);
      auto found = matchers[i].find(crop);
      if (found && !found->empty()) score[i] = found->front().score;
    }
    const size_t best = static_cast<size_t>(std::max_element(score.begin(), score.end()) - score.begin());
    if (score[best] <= 0) continue;
    double s = out.scales[best];
    if (best > 0 && best + 1 < score.size()) {
      const double h = out.scales[best + 1] - out.scales[best];
      s += h * parabolaPeak(score[best - 1], score[best], score[best + 1]);
    }
    out.perImage.push_back(s);
    for (size_t i = 0; i < score.size(); ++i) out.meanScore[i] += score[i];
    ++used;
  }
  if (used == 0)
    return fail(Errc::kInvalidArgument, "scale optimization: no part could be segmented in the samples");
  for (double& v : out.meanScore) v /= used;
  double sum = 0;
  for (double v : out.perImage) sum += v;
  out.scale = sum / out.perImage.size();
  return out;
}

}  // namespace pv::match2d
