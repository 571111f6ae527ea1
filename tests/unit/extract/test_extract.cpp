#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "common/angles.h"
#include "pipeline/extract/extract.h"
#include "pipeline/extract/silhouette.h"

namespace pv {
namespace {

struct Box {
  double x, y, rz, top;  // centre, rotation, top-face height
};

struct Cloud {
  double spacing = 7;      // mm between samples, like a 320-wide range image at 2.5 m
  double noiseMm = 2;
  double holeRatio = 0.03;
  bool pallet = true;      // EUR pallet deck with its board gaps at z 144
  std::vector<Box> boxes;
  double boxL = 400, boxW = 300;
  unsigned seed = 1;
};

bool insideBox(const Box& b, double l, double w, double x, double y) {
  const double a = deg2rad(b.rz), dx = x - b.x, dy = y - b.y;
  const double u = dx * std::cos(a) + dy * std::sin(a), v = -dx * std::sin(a) + dy * std::cos(a);
  return std::abs(u) <= l / 2 && std::abs(v) <= w / 2;
}

bool onDeck(double x, double y) {
  if (std::abs(x) > 600 || std::abs(y) > 400) return false;
  // Five boards across y: 145, 100, 145, 100, 145 mm with equal gaps.
  const double boards[5][2] = {{-400, -255}, {-214, -114}, {-72.5, 72.5}, {114, 214}, {255, 400}};
  for (const auto& b : boards)
    if (y >= b[0] && y <= b[1]) return true;
  return false;
}

// Robot-frame points sampled on a regular XY lattice over the cell, as the range image sees it.
cv::Mat makeCloud(const Cloud& c, cv::Point2d& lo, cv::Point2d& hi) {
  cv::RNG rng(c.seed);
  const int n = static_cast<int>(1800 / c.spacing);
  cv::Mat pts(n, n, CV_32FC3);
  lo = {1e9, 1e9};
  hi = {-1e9, -1e9};
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int r = 0; r < n; ++r)
    for (int k = 0; k < n; ++k) {
      const double x = -900 + k * c.spacing + rng.uniform(-1.0, 1.0), y = -900 + r * c.spacing + rng.uniform(-1.0, 1.0);
      double z = 0;
      if (c.pallet && onDeck(x, y)) z = 144;
      for (const Box& b : c.boxes)
        if (insideBox(b, c.boxL, c.boxW, x, y)) z = std::max(z, b.top);
      if (rng.uniform(0.0, 1.0) < c.holeRatio) {
        pts.at<cv::Vec3f>(r, k) = cv::Vec3f(nan, nan, nan);
        continue;
      }
      z += rng.gaussian(c.noiseMm);
      pts.at<cv::Vec3f>(r, k) = cv::Vec3f(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
      lo = {std::min(lo.x, x), std::min(lo.y, y)};
      hi = {std::max(hi.x, x), std::max(hi.y, y)};
    }
  return pts;
}

ExtractStage makeStage(double l, double w, double h, const ExtractParams& params = {}) {
  ModelConfig m;
  m.name = "box";
  m.sizeMm = cv::Vec3d(l, w, h);
  auto s = ExtractStage::create(StereoCalibration{}, {m}, params);
  EXPECT_TRUE(s.has_value());
  return std::move(*s);
}

// Every box has a candidate within 15 mm and 4 degrees (box symmetry 180).
void expectFound(const std::vector<Candidate>& cands, const std::vector<Box>& boxes) {
  for (const Box& b : boxes) {
    bool found = false;
    for (const Candidate& c : cands)
      if (std::hypot(c.x - b.x, c.y - b.y) < 15 && angleDiffDeg(c.rz, b.rz, 180) < 4) found = true;
    EXPECT_TRUE(found) << "box at " << b.x << ", " << b.y << ", " << b.rz;
  }
}

// The candidates of a 400x300x200 stage for the cloud; every box must be among them.
std::vector<Candidate> extractAllOf(const Cloud& c) {
  cv::Point2d lo, hi;
  const cv::Mat pts = makeCloud(c, lo, hi);
  ExtractStage stage = makeStage(400, 300, 200);
  std::vector<Candidate> cands;
  EXPECT_TRUE(stage.extractFromRobotPoints(pts, lo, hi, cands));
  expectFound(cands, c.boxes);
  return cands;
}

TEST(HeightMap, TopLayerIgnoresSparseOutliersAbove) {
  cv::Mat h(50, 50, CV_32F, cv::Scalar(100));
  h(cv::Rect(10, 10, 20, 20)).setTo(400);
  h.at<float>(0, 0) = 900;  // spikes above the layer
  h.at<float>(1, 0) = 905;
  std::vector<int> hist;
  const auto layer = extract::findTopLayer(h, 5, 15, 100, hist);
  ASSERT_TRUE(layer);
  EXPECT_NEAR(layer->z, 400, 1e-3);
  EXPECT_EQ(layer->support, 400);
}

TEST(HeightMap, FillHolesClosesSampleGapsOnly) {
  cv::Mat h(20, 20, CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  h(cv::Rect(0, 0, 10, 20)).setTo(5);
  h.at<float>(5, 5) = std::numeric_limits<float>::quiet_NaN();
  cv::Mat scratch;
  extract::fillHoles(h, 1, 3, scratch);
  EXPECT_FLOAT_EQ(h.at<float>(5, 5), 5);
  EXPECT_TRUE(std::isnan(h.at<float>(5, 15)));
}

TEST(Extract, SeparatesTouchingBoxesOfOneLayer) {
  Cloud c;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 2; ++j) c.boxes.push_back({-400.0 + i * 400, -150.0 + j * 300, 0, 344});
  cv::Point2d lo, hi;
  const cv::Mat pts = makeCloud(c, lo, hi);
  ExtractStage stage = makeStage(400, 300, 200);
  std::vector<Candidate> cands;
  ASSERT_TRUE(stage.extractFromRobotPoints(pts, lo, hi, cands));
  ASSERT_TRUE(stage.layerZ());
  EXPECT_NEAR(*stage.layerZ(), 344, 3);
  // 3x2 boxes of 400x300 could also start as 300x400 at a corner: the range image alone cannot
  // tell, so both are candidates and positioning decides. The middle boxes have no boundary
  // of their own: they become candidates once their neighbours are confirmed.
  std::vector<Box> corners, middle;
  for (const Box& b : c.boxes) (b.x == 0 ? middle : corners).push_back(b);
  expectFound(cands, corners);
  std::vector<Candidate> found, rest;
  for (const Box& b : corners) found.push_back(Candidate{0, b.x, b.y, b.top, b.rz});
  ASSERT_TRUE(stage.extractResidual(found, rest));
  expectFound(rest, middle);
  for (const auto& k : rest) EXPECT_LT(std::abs(k.x), 60);
  for (const auto& k : cands) EXPECT_NEAR(k.z, 344, 3);
}

TEST(Extract, FindsRotatedBoxesWithGapsAndHoles) {
  Cloud c;
  c.holeRatio = 0.15;
  c.noiseMm = 4;
  c.boxes = {{-300, -180, 7, 344}, {120, -170, -5, 344}, {-250, 200, 88, 344}, {250, 180, 33, 344}};
  extractAllOf(c);
}

TEST(Extract, PartialTopLayerYieldsOnlyItsBoxes) {
  Cloud c;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 2; ++j) c.boxes.push_back({-400.0 + i * 400, -150.0 + j * 300, 0, 344});
  const std::vector<Box> top = {{-400, -150, 90, 544}, {300, 100, 10, 544}};
  c.boxes.insert(c.boxes.end(), top.begin(), top.end());
  cv::Point2d lo, hi;
  const cv::Mat pts = makeCloud(c, lo, hi);
  ExtractStage stage = makeStage(400, 300, 200);
  std::vector<Candidate> cands;
  ASSERT_TRUE(stage.extractFromRobotPoints(pts, lo, hi, cands));
  EXPECT_NEAR(*stage.layerZ(), 544, 3);
  expectFound(cands, top);
  for (const auto& k : cands) EXPECT_NEAR(k.z, 544, 5);
}

// A box alone on its layer whose blob the range image shows two cells short across its width,
// its corners cut (a projector shadow along a side, the gaps beside it): less than min_score
// (0.9) of the silhouette is inside it, but its outline lies on the layer boundary all round.
// It is kept.
TEST(Silhouette, ABoxAloneWithAShrunkenBlobIsKept) {
  extract::SilhouetteSearch search;
  search.configure({extract::SilhouetteModel{30, 20, 180}}, 4, 2, {0.98, 1.0, 1.02});
  cv::Mat mask(80, 90, CV_8U, cv::Scalar(0));
  cv::rectangle(mask, cv::Rect(31, 31, 29, 18), cv::Scalar(255), cv::FILLED);
  for (const cv::Point corner : {cv::Point(31, 31), cv::Point(59, 31), cv::Point(31, 48), cv::Point(59, 48)})
    mask.at<std::uint8_t>(corner) = 0;
  std::vector<extract::Hypothesis> hyps;
  search.search(mask, 0.3, 0.9, hyps);
  ASSERT_FALSE(hyps.empty());
  const auto best = *std::max_element(hyps.begin(), hyps.end(), [](const auto& a, const auto& b) { return a.boundary < b.boundary; });
  EXPECT_GE(best.boundary, 0.95);
  EXPECT_LT(best.inside, 0.9);
  EXPECT_NEAR(best.c, 45.0, 1.0);
  EXPECT_NEAR(best.r, 39.5, 1.0);
}

// The coarse search's rotations are shared among threads: its hypotheses are the same,
// bit for bit, on any number of them (ties between rotations included).
TEST(Silhouette, TheSameHypothesesOnAnyNumberOfThreads) {
  extract::SilhouetteSearch search;
  search.configure({extract::SilhouetteModel{30, 20, 180}, extract::SilhouetteModel{20, 15, 180}}, 4, 2,
                   {0.98, 1.0, 1.02});
  cv::Mat mask(120, 140, CV_8U, cv::Scalar(0));
  cv::rectangle(mask, cv::Rect(10, 10, 30, 20), cv::Scalar(255), cv::FILLED);
  cv::rectangle(mask, cv::Rect(40, 10, 30, 20), cv::Scalar(255), cv::FILLED);  // touching the first
  cv::rectangle(mask, cv::Rect(12, 34, 20, 15), cv::Scalar(255), cv::FILLED);
  const cv::Point2f centre(95, 75);
  cv::Point2f corners[4];
  cv::RotatedRect(centre, cv::Size2f(30, 20), 23).points(corners);
  std::vector<cv::Point> poly(corners, corners + 4);
  cv::fillConvexPoly(mask, poly, cv::Scalar(255));
  const int threads = cv::getNumThreads();
  std::vector<std::vector<extract::Hypothesis>> runs;
  const int counts[] = {2, 3, 1};  // (1 last: with OpenCV's TBB, raising a limit of 1 is refused)
  for (int n : counts) {
    cv::setNumThreads(n);
    runs.emplace_back();
    search.search(mask, 0.3, 0.6, runs.back());
  }
  cv::setNumThreads(threads);
  ASSERT_GE(runs[0].size(), 4u);
  for (size_t k = 1; k < runs.size(); ++k) {
    ASSERT_EQ(runs[k].size(), runs[0].size()) << "threads " << counts[k] << " against " << counts[0];
    for (size_t i = 0; i < runs[0].size(); ++i) {
      const extract::Hypothesis &a = runs[0][i], &b = runs[k][i];
      EXPECT_EQ(a.model, b.model);
      EXPECT_EQ(a.c, b.c);
      EXPECT_EQ(a.r, b.r);
      EXPECT_EQ(a.angleDeg, b.angleDeg);
      EXPECT_EQ(a.scale, b.scale);
      EXPECT_EQ(a.boundary, b.boundary);
      EXPECT_EQ(a.inside, b.inside);
    }
  }
}

TEST(Extract, EmptyPalletGivesNoCandidate) {
  Cloud c;
  cv::Point2d lo, hi;
  const cv::Mat pts = makeCloud(c, lo, hi);
  ExtractStage stage = makeStage(400, 300, 200);
  std::vector<Candidate> cands;
  ASSERT_TRUE(stage.extractFromRobotPoints(pts, lo, hi, cands));
  EXPECT_TRUE(cands.empty()) << cands.size() << " candidates, first at " << cands[0].x << ", " << cands[0].y;
}

TEST(Extract, CandidateHeightIsTheSurfaceNotItsNoisiestPoint) {
  // 2 mm of range noise and several points per 10 mm cell: the highest point of a cell lies
  // above the surface by about the noise; the face's height must not.
  Cloud c;
  c.boxes = {{-300, 0, 0, 644}, {250, 50, 15, 644}};
  for (const Candidate& k : extractAllOf(c))
    if (!k.alternative) {
      EXPECT_NEAR(k.z, 644, 0.5) << k.x << ", " << k.y;
    }
}

TEST(Extract, ALayerBelowTheMinimumHeightIsNoLayer) {
  Cloud c;
  c.boxes = {{0, 0, 0, 344}};  // one box on the pallet deck
  cv::Point2d lo, hi;
  const cv::Mat pts = makeCloud(c, lo, hi);
  std::vector<Candidate> cands;
  ExtractParams params;
  params.minLayerZMm = 300;
  ExtractStage above = makeStage(400, 300, 200, params);
  ASSERT_TRUE(above.extractFromRobotPoints(pts, lo, hi, cands));
  expectFound(cands, c.boxes);
  // The same cell without the box: its deck at 144 mm is below the minimum, nothing is a layer.
  c.boxes.clear();
  const cv::Mat deck = makeCloud(c, lo, hi);
  ASSERT_TRUE(above.extractFromRobotPoints(deck, lo, hi, cands));
  EXPECT_TRUE(cands.empty());
  EXPECT_FALSE(above.layerZ().has_value());
}

TEST(Extract, RejectsPointsOfTheWrongType) {
  ExtractStage stage = makeStage(400, 300, 200);
  std::vector<Candidate> cands;
  RangeImage range;
  range.points = cv::Mat::zeros(4, 4, CV_32FC1);
  EXPECT_FALSE(stage.extract(range, cands));
}

}  // namespace
}  // namespace pv
