// Accuracy of the 2-D matchers on real image content (opencv-doc samples) warped by known
// sub-pixel similarity transforms, with noise and occlusion; kernels against their references.
#include <gtest/gtest.h>

#include <random>

#include <opencv2/imgproc.hpp>

#include "common/angles.h"
#include "pipeline/match2d/ncc_kernel.h"
#include "pipeline/match2d/ncc_matcher.h"
#include "pipeline/match2d/search_grid.h"
#include "pipeline/match2d/segmentation.h"
#include "pipeline/match2d/shape_kernel.h"
#include "pipeline/match2d/shape_matcher.h"
#include "tests/unit/match2d/synth.h"

namespace pv::match2d {
namespace {

class Match2dTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const cv::Mat box = test::loadGray("box.png");
    if (box.empty()) GTEST_SKIP() << "opencv-doc sample data not installed (" << test::kOpenCvData << ")";
    cv::resize(box, templ_, {}, 0.5, 0.5, cv::INTER_AREA);  // 162 x 112
  }
  // One instance of the template on a textured 640 x 512 background.
  cv::Mat scene(const Match& truth, double noise, unsigned seed) const {
    cv::Mat s = test::background({640, 512});
    test::paste(s, templ_, {}, truth);
    if (noise > 0) test::addNoise(s, noise, seed);
    return s;
  }
  std::vector<Match> randomPoses(int n, unsigned seed, double scaleLo = 1, double scaleHi = 1) const {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> ux(150, 490), uy(150, 362), ua(0, 360), us(scaleLo, scaleHi);
    std::vector<Match> out;
    for (int i = 0; i < n; ++i) out.push_back({ux(rng), uy(rng), ua(rng), scaleLo == scaleHi ? scaleLo : us(rng), 1});
    return out;
  }
  // A quarter of each instance hidden by a flat patch: the pose stays within 0.3 px and 0.3
  // degrees, and the score shows the hidden part (below `maxScore`).
  template <class Matcher>
  void expectOccludedPosesKept(const Matcher& m, const std::vector<Match>& poses, unsigned seed, double maxScore) const {
    for (const Match& t : poses) {
      cv::Mat img = scene(t, 3.0, seed);
      test::occlude(img, t, templ_.size(), 0.25, 128);
      auto found = m.find(img);
      ASSERT_TRUE(found);
      ASSERT_FALSE(found->empty());
      EXPECT_LE(std::hypot(found->front().x - t.x, found->front().y - t.y), 0.3);
      EXPECT_LE(angleDiffDeg(found->front().angle, t.angle), 0.3);
      EXPECT_LT(found->front().score, maxScore);
    }
  }
  cv::Mat templ_;
};

struct Errors {
  double px = 0, deg = 0, maxPx = 0, maxDeg = 0;
  int n = 0;
  void add(const Match& m, const Match& t) {
    const double d = std::hypot(m.x - t.x, m.y - t.y), a = angleDiffDeg(m.angle, t.angle);
    px += d;
    deg += a;
    maxPx = std::max(maxPx, d);
    maxDeg = std::max(maxDeg, a);
    ++n;
  }
};

TEST_F(Match2dTest, NccKernelAgreesWithMatchTemplate) {
  cv::Mat img = scene({320.4, 250.7, 33.0, 1.0, 1}, 3.0, 1);
  cv::Mat t, m;
  warpTemplate(templ_, {}, {80.5, 55.5}, 33.0, 1.0, rotationCanvas(templ_.size(), 1.0, img.size()), t, m);
  cv::Mat ref;
  const cv::Rect roi(200, 120, t.cols + 6, t.rows + 5);
  cv::matchTemplate(img(roi), t, ref, cv::TM_CCOEFF_NORMED, m);
  NccProbe probe;
  makeProbe(t, m, probe);
  NccImage prepared;
  prepareNccImage(img, prepared);
  cv::Mat fast;
  nccWindow(prepared, probe, roi.tl(), ref.size(), fast);
  ASSERT_EQ(fast.size(), ref.size());
  for (int y = 0; y < ref.rows; ++y)
    for (int x = 0; x < ref.cols; ++x) EXPECT_NEAR(fast.at<float>(y, x), ref.at<float>(y, x), 2e-3) << x << "," << y;
}

TEST_F(Match2dTest, EarlyTerminationNeverChangesAWinningScore) {
  cv::Mat img = scene({300, 260, 20.0, 1.0, 1}, 2.0, 2);
  cv::Mat gx, gy, codes, dil, resp;
  contour::computeEdgeCodes(img, 20, true, gx, gy, codes);
  contour::dilateCodes(codes, 1, dil);
  contour::MatchRule rule;
  contour::computeResponses(dil, rule, resp);
  std::vector<contour::ContourPoint> pts;
  templateContour(templ_, {}, {80.5, 55.5}, 20, 200, pts);
  ASSERT_GT(pts.size(), 100u);
  std::vector<contour::PlacedPoint> placed;
  contour::placeTemplate(pts, -20.0, 1.0, placed);
  for (int y = 250; y < 270; y += 3)
    for (int x = 290; x < 310; x += 3) {
      const int full = contour::similarityRef(dil, rule, placed, x, y);
      for (int needed : {0, full / 2, full, full + 1}) {
        const int early = scorePoseEarly(resp, img.rows, placed, x, y, needed);
        if (needed <= full) EXPECT_EQ(early, full);  // a pose that reaches `needed` is scored exactly
        else EXPECT_LT(early, needed);
      }
    }
}

TEST_F(Match2dTest, ShapeRecoversSubPixelPosesWithNoise) {
  MatchParams p;
  p.minScore = 0.7;
  auto m = ShapeMatcher::create(templ_, {}, p);
  ASSERT_TRUE(m) << m.error().message;
  Errors e;
  for (const Match& t : randomPoses(10, 11)) {
    auto found = m->find(scene(t, 5.0, static_cast<unsigned>(t.x)));
    ASSERT_TRUE(found);
    ASSERT_EQ(found->size(), 1u);
    e.add(found->front(), t);
    EXPECT_GT(found->front().score, 0.9);
  }
  EXPECT_LE(e.px / e.n, 0.1);
  EXPECT_LE(e.deg / e.n, 0.1);
  EXPECT_LE(e.maxPx, 0.25);
  EXPECT_LE(e.maxDeg, 0.25);
}

TEST_F(Match2dTest, ShapeFindsTheScaleInARange) {
  MatchParams p;
  p.minScore = 0.7;
  p.scaleMin = 0.8;
  p.scaleMax = 1.25;
  auto m = ShapeMatcher::create(templ_, {}, p);
  ASSERT_TRUE(m);
  Errors e;
  double scaleErr = 0;
  const auto poses = randomPoses(3, 12, 0.85, 1.2);
  for (const Match& t : poses) {
    auto found = m->find(scene(t, 3.0, 5));
    ASSERT_TRUE(found);
    ASSERT_FALSE(found->empty());
    e.add(found->front(), t);
    scaleErr += std::abs(found->front().scale - t.scale);
  }
  EXPECT_LE(e.px / e.n, 0.15);
  EXPECT_LE(e.deg / e.n, 0.15);
  EXPECT_LE(scaleErr / e.n, 0.003);
}

TEST_F(Match2dTest, ShapeToleratesPartialOcclusion) {
  MatchParams p;
  p.minScore = 0.6;
  auto m = ShapeMatcher::create(templ_, {}, p);
  ASSERT_TRUE(m);
  expectOccludedPosesKept(*m, randomPoses(4, 13), 9, 0.97);
}

TEST_F(Match2dTest, NccRecoversSubPixelPosesWithNoise) {
  MatchParams p;
  p.minScore = 0.7;
  auto m = NccMatcher::create(templ_, {}, p);
  ASSERT_TRUE(m);
  Errors e;
  for (const Match& t : randomPoses(4, 14)) {
    auto found = m->find(scene(t, 5.0, 3));
    ASSERT_TRUE(found);
    ASSERT_EQ(found->size(), 1u);
    e.add(found->front(), t);
  }
  EXPECT_LE(e.px / e.n, 0.15);
  EXPECT_LE(e.deg / e.n, 0.2);
}

TEST_F(Match2dTest, NccToleratesPartialOcclusion) {
  MatchParams p;
  p.minScore = 0.5;
  auto m = NccMatcher::create(templ_, {}, p);
  ASSERT_TRUE(m);
  expectOccludedPosesKept(*m, randomPoses(3, 15), 10, 0.95);
}

TEST_F(Match2dTest, NccPyramidAgreesWithThePlainSweep) {
  cv::Mat small;
  cv::resize(templ_, small, {}, 0.5, 0.5, cv::INTER_AREA);  // 81 x 56 keeps the sweep short
  MatchParams p;
  p.minScore = 0.7;
  p.angleStep = 4;
  auto m = NccMatcher::create(small, {}, p);
  ASSERT_TRUE(m);
  cv::Mat img = test::background({320, 256});
  const Match t{150.3, 120.8, 131.0, 1.0, 1};
  test::paste(img, small, {}, t);
  auto a = m->find(img), b = m->findExhaustive(img);
  ASSERT_TRUE(a && b);
  ASSERT_FALSE(a->empty());
  ASSERT_FALSE(b->empty());
  EXPECT_LE(std::hypot(a->front().x - b->front().x, a->front().y - b->front().y), 0.3);
  EXPECT_LE(angleDiffDeg(a->front().angle, b->front().angle), 1.0);
  EXPECT_NEAR(a->front().score, b->front().score, 0.03);
}

TEST_F(Match2dTest, SeveralMatchesAreReportedOnceEach) {
  cv::Mat img = test::background({640, 512});
  const Match t1{180.2, 160.7, 10.0, 1.0, 1}, t2{450.6, 340.1, 200.0, 1.0, 1};
  test::paste(img, templ_, {}, t1);
  test::paste(img, templ_, {}, t2);
  for (bool shape : {true, false}) {
    MatchParams p;
    p.minScore = 0.7;
    p.maxMatches = 5;
    std::vector<Match> found;
    if (shape) found = ShapeMatcher::create(templ_, {}, p)->find(img).value();
    else found = NccMatcher::create(templ_, {}, p)->find(img).value();
    ASSERT_EQ(found.size(), 2u) << (shape ? "shape" : "ncc");
    const bool firstIsT1 = std::hypot(found[0].x - t1.x, found[0].y - t1.y) < 1;
    const Match& a = firstIsT1 ? found[0] : found[1];
    const Match& b = firstIsT1 ? found[1] : found[0];
    EXPECT_LE(std::hypot(a.x - t1.x, a.y - t1.y), 0.5);
    EXPECT_LE(std::hypot(b.x - t2.x, b.y - t2.y), 0.5);
    EXPECT_GE(found[0].score, found[1].score);
    p.maxMatches = 1;
    if (shape) {
      EXPECT_EQ(ShapeMatcher::create(templ_, {}, p)->find(img)->size(), 1u);
    }
  }
}

TEST_F(Match2dTest, AngleRangeLimitsTheSearch) {
  MatchParams p;
  p.minScore = 0.7;
  p.angleMin = -20;
  p.angleMax = 20;
  auto m = ShapeMatcher::create(templ_, {}, p);
  ASSERT_TRUE(m);
  auto inside = m->find(scene({320.5, 256.5, -12.5, 1.0, 1}, 2, 4));
  ASSERT_TRUE(inside);
  ASSERT_EQ(inside->size(), 1u);
  EXPECT_NEAR(inside->front().angle, -12.5, 0.2);
  auto outside = m->find(scene({320.5, 256.5, 100.0, 1.0, 1}, 2, 4));
  ASSERT_TRUE(outside);
  EXPECT_TRUE(outside->empty());
}

TEST_F(Match2dTest, MaskLimitsTheModel) {
  // Only the left half of the template is the model; the right half is covered in the image.
  cv::Mat mask = cv::Mat::zeros(templ_.size(), CV_8U);
  mask(cv::Rect(0, 0, templ_.cols / 2, templ_.rows)).setTo(255);
  const Match t{300.4, 240.6, 70.0, 1.0, 1};
  cv::Mat img = test::background({640, 512});
  test::paste(img, templ_, mask, t);
  MatchParams p;
  p.minScore = 0.7;
  for (bool shape : {true, false}) {
    std::vector<Match> found;
    if (shape) found = ShapeMatcher::create(templ_, mask, p)->find(img).value();
    else found = NccMatcher::create(templ_, mask, p)->find(img).value();
    ASSERT_FALSE(found.empty()) << (shape ? "shape" : "ncc");
    EXPECT_LE(std::hypot(found[0].x - t.x, found[0].y - t.y), 0.5) << (shape ? "shape" : "ncc");
    EXPECT_LE(angleDiffDeg(found[0].angle, t.angle), shape ? 0.3 : 1.0) << (shape ? "shape" : "ncc");
  }
}

TEST_F(Match2dTest, BadInputIsRefused) {
  MatchParams p;
  cv::Mat img = test::background({100, 80});
  auto s = ShapeMatcher::create(templ_, {}, p);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->find(img).error().code, Errc::kInvalidArgument);  // template larger than image
  EXPECT_EQ(NccMatcher::create(templ_, {}, p)->find(img).error().code, Errc::kInvalidArgument);
  p.angleMin = 10;
  p.angleMax = 5;
  EXPECT_FALSE(ShapeMatcher::create(templ_, {}, p));
  p = MatchParams{};
  p.scaleMin = 0;
  EXPECT_FALSE(NccMatcher::create(templ_, {}, p));
  p = MatchParams{};
  EXPECT_FALSE(NccMatcher::create(templ_, cv::Mat::zeros(10, 10, CV_8U), p));  // mask size
  EXPECT_FALSE(ShapeMatcher::create(cv::Mat(40, 40, CV_8U, cv::Scalar(90)), {}, p));  // no edges
}

TEST(Segmentation, ThresholdIsHalfwayBetweenThePeaks) {
  cv::Mat img(200, 300, CV_8U, cv::Scalar(60));
  cv::circle(img, {150, 100}, 50, cv::Scalar(200), cv::FILLED);
  test::addNoise(img, 4, 3);
  const HistogramSplit s = histogramThreshold(img);
  ASSERT_TRUE(s.valid);
  EXPECT_NEAR(s.background, 60, 2);
  EXPECT_NEAR(s.object, 200, 2);
  EXPECT_NEAR(s.threshold, 130, 2);
  EXPECT_TRUE(s.objectBright);
  const auto blobs = segmentParts(img, s.threshold, true, 100, 100000, 1);
  ASSERT_EQ(blobs.size(), 1u);
  EXPECT_NEAR(blobs[0].centroid.x, 150, 0.2);
  EXPECT_NEAR(blobs[0].centroid.y, 100, 0.2);
}

}  // namespace
}  // namespace pv::match2d
