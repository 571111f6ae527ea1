#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "pipeline/contour/contour.h"
#include "tests/unit/contour/render.h"

namespace pv::contour {
namespace {

cv::Mat randomImage(cv::Size size, int type, unsigned seed) {
  cv::Mat img(size, type);
  cv::RNG rng(seed);
  rng.fill(img, cv::RNG::UNIFORM, 0, type == CV_8UC1 ? 256 : 65536);
  cv::GaussianBlur(img, img, cv::Size(5, 5), 1.2);  // edges of all directions and strengths
  return img;
}

bool sameMat(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

// similarityMap over `window`, without and with the rows' extents, against the reference.
void expectMapMatchesReference(const cv::Mat& dil, const MatchRule& rule, const cv::Mat& resp,
                               const std::vector<int>& extents, const std::vector<PlacedPoint>& pts, cv::Rect window,
                               double angle) {
  cv::Mat fast, clipped, ref;
  similarityMap(resp, dil.rows, pts, window, fast);
  similarityMap(resp, dil.rows, pts, window, clipped, extents);
  similarityMapRef(dil, rule, pts, window, ref);
  EXPECT_TRUE(sameMat(fast, ref)) << "angle " << angle << ", window " << window;
  EXPECT_TRUE(sameMat(clipped, ref)) << "angle " << angle << ", window " << window << ", clipped to the extents";
}

TEST(DirectionCode, QuantizesEightSectors) {
  for (int c = 0; c < 8; ++c) {
    EXPECT_EQ(directionCodeOfAngle(c * 45.0), c);
    EXPECT_EQ(directionCodeOfAngle(c * 45.0 + 20.0), c);
    EXPECT_EQ(directionCodeOfAngle(c * 45.0 - 20.0), c);
  }
  EXPECT_EQ(directionCode(0, 5), 2);   // pointing down the image
  EXPECT_EQ(directionCode(-3, 0), 4);
  EXPECT_EQ(directionCodeOfAngle(-45.0), 7);
}

TEST(MatchRule, AcceptsNeighboursAndOppositeOnRequest) {
  EXPECT_EQ((MatchRule{0, false}.accept(2)), codeBit(2));
  EXPECT_EQ((MatchRule{1, false}.accept(0)), codeBit(7) | codeBit(0) | codeBit(1));
  EXPECT_EQ((MatchRule{0, true}.accept(1)), codeBit(1) | codeBit(5));
}

TEST(EdgeCodes, FastMatchesReference) {
  for (int type : {CV_8UC1, CV_16UC1})
    for (bool thin : {false, true}) {
      const cv::Mat img = randomImage({97, 61}, type, 7 + thin);
      const float thr = type == CV_8UC1 ? 20.f : 5000.f;
      cv::Mat gx, gy, codes, rgx, rgy, rcodes;
      computeEdgeCodes(img, thr, thin, gx, gy, codes);
      computeEdgeCodesRef(img, thr, thin, rgx, rgy, rcodes);
      EXPECT_TRUE(sameMat(gx, rgx));
      EXPECT_TRUE(sameMat(gy, rgy));
      EXPECT_TRUE(sameMat(codes, rcodes)) << "type " << type << " thin " << thin;
      EXPECT_GT(cv::countNonZero(codes), 100);
      EXPECT_EQ(cv::countNonZero(codes.row(0)) + cv::countNonZero(codes.col(0)), 0);
    }
}

TEST(EdgeCodes, ThinEdgeOfAStepIsOnePixelWide) {
  cv::Mat img(40, 40, CV_8UC1, cv::Scalar(50));
  img.colRange(20, 40).setTo(150);
  cv::Mat gx, gy, codes;
  computeEdgeCodes(img, 10, true, gx, gy, codes);
  for (int y = 2; y < 38; ++y) {
    EXPECT_EQ(cv::countNonZero(codes.row(y)), 1);
    EXPECT_EQ(codes.at<std::uint8_t>(y, 19) | codes.at<std::uint8_t>(y, 20), codeBit(0));
  }
}

TEST(Dilation, FastMatchesReference) {
  cv::Mat codes(53, 71, CV_8UC1);
  cv::RNG rng(3);
  for (int y = 0; y < codes.rows; ++y)
    for (int x = 0; x < codes.cols; ++x)
      codes.at<std::uint8_t>(y, x) = rng.uniform(0, 10) == 0 ? codeBit(rng.uniform(0, 8)) : 0;
  for (int r = 0; r <= 4; ++r) {
    cv::Mat fast, ref;
    dilateCodes(codes, r, fast);
    dilateCodesRef(codes, r, ref);
    EXPECT_TRUE(sameMat(fast, ref)) << "radius " << r;
  }
}

TEST(Similarity, MapMatchesReferenceIncludingImageBorders) {
  const cv::Mat img = randomImage({120, 90}, CV_8UC1, 11);
  cv::Mat gx, gy, codes, dil, resp;
  computeEdgeCodes(img, 15, true, gx, gy, codes);
  dilateCodes(codes, 1, dil);
  std::vector<ContourPoint> tmpl;
  rectangleTemplate(40, 26, 2, 2, tmpl);
  for (const MatchRule rule : {MatchRule{0, false}, MatchRule{1, true}}) {
    std::vector<int> extents;
    computeResponses(dil, rule, resp, &extents);
    for (double angle : {0.0, 17.0, -93.5}) {
      std::vector<PlacedPoint> pts;
      placeTemplate(tmpl, angle, 1.01, pts);
      // Wide windows partly outside the image, and narrow ones (the positioning's search
      // windows, summed a fixed run at a time) inside, at either border and past it.
      for (const cv::Rect window : {cv::Rect(-10, 20, 140, 37), cv::Rect(40, 30, 19, 19), cv::Rect(-12, 5, 19, 25),
                                    cv::Rect(95, 60, 32, 40), cv::Rect(110, 10, 19, 19), cv::Rect(3, 2, 1, 7)}) {
        expectMapMatchesReference(dil, rule, resp, extents, pts, window, angle);
      }
      const cv::Rect window(-10, 20, 140, 37);
      cv::Mat ref;
      similarityMapRef(dil, rule, pts, window, ref);
      EXPECT_EQ(ref.at<std::uint16_t>(5, 60), similarityRef(dil, rule, pts, window.x + 60, window.y + 5));
    }
  }
}

// The sums are kept in bytes for up to 255 points at a time: a template of many more points
// whose counts pass 255 and 510 must still match the reference.
TEST(Similarity, MapOfATemplateOfManyPointsCountsPastAByte) {
  cv::Mat dil(90, 120, CV_8UC1);
  cv::RNG rng(5);
  rng.fill(dil, cv::RNG::UNIFORM, 0, 256);
  dil(cv::Rect(30, 20, 60, 45)).setTo(0xff);  // every direction: every point inside counts
  std::vector<ContourPoint> tmpl;
  rectangleTemplate(40, 26, 0.1, 0, tmpl);
  ASSERT_GT(tmpl.size(), 1000u);
  const MatchRule rule{0, false};
  cv::Mat resp;
  std::vector<int> extents;
  computeResponses(dil, rule, resp, &extents);
  for (double angle : {0.0, 8.0}) {
    std::vector<PlacedPoint> pts;
    placeTemplate(tmpl, angle, 1.0, pts);
    for (const cv::Rect window : {cv::Rect(-20, -10, 160, 110), cv::Rect(50, 33, 21, 21), cv::Rect(105, 70, 19, 30),
                                  cv::Rect(40, 15, 25, 70)}) {
      expectMapMatchesReference(dil, rule, resp, extents, pts, window, angle);
    }
    cv::Mat ref;
    similarityMapRef(dil, rule, pts, cv::Rect(50, 33, 21, 21), ref);
    double most = 0;
    cv::minMaxLoc(ref, nullptr, &most);
    EXPECT_GT(most, 2 * 255) << "angle " << angle;
  }
}

TEST(Bilinear, BothImagesAtOnceAreTheSamplesOfEach) {
  cv::Mat a(37, 53, CV_32F), b(37, 53, CV_32F);
  cv::RNG rng(9);
  rng.fill(a, cv::RNG::UNIFORM, -500, 500);
  rng.fill(b, cv::RNG::UNIFORM, -500, 500);
  int inside = 0;
  for (int i = 0; i < 5000; ++i) {
    const double x = rng.uniform(-2.0, 55.0), y = rng.uniform(-2.0, 39.0);
    double va = 0, vb = 0, ra = 0, rb = 0;
    const bool got = bilinear2(a, b, x, y, va, vb);
    const bool each = bilinear(a, x, y, ra) && bilinear(b, x, y, rb);
    ASSERT_EQ(got, each) << x << ", " << y;
    if (!got) continue;
    ++inside;
    EXPECT_EQ(va, ra) << x << ", " << y;  // bit for bit: the caliper's results must not move
    EXPECT_EQ(vb, rb) << x << ", " << y;
  }
  EXPECT_GT(inside, 4000);
  double va = 0, vb = 0;
  ASSERT_TRUE(bilinear2(a, b, 10, 20, va, vb));  // at a pixel: its values
  EXPECT_EQ(va, a.at<float>(20, 10));
  EXPECT_EQ(vb, b.at<float>(20, 10));
}

TEST(Similarity, RoundHalfAwayIsLround) {
  for (double v : {0.0, 0.5, 1.5, 2.5, -0.5, -1.5, -2.5, 0.49, -0.49, 7.51, -7.51, 1234.5, -1234.5, 1e9 + 0.5})
    EXPECT_EQ(roundHalfAway(v), std::lround(v)) << v;
  for (int i = -4000; i <= 4000; ++i) {
    const double v = i * 0.0173;
    EXPECT_EQ(roundHalfAway(v), std::lround(v)) << v;
  }
}

// A layer mask's edges are a thin outline: most rows of a plane are empty or hold ones in a
// short run, which is what the extents clip to.
TEST(Similarity, MapClippedToRowExtentsMatchesReferenceOnASparseMask) {
  cv::Mat mask = cv::Mat::zeros(90, 120, CV_8UC1);
  cv::rectangle(mask, cv::Rect(20, 15, 70, 50), cv::Scalar(255), cv::FILLED);
  cv::rectangle(mask, cv::Rect(95, 40, 20, 45), cv::Scalar(255), cv::FILLED);
  cv::Mat gx, gy, codes, dil, resp;
  computeEdgeCodes(mask, 100, false, gx, gy, codes);
  dilateCodes(codes, 1, dil);
  std::vector<ContourPoint> tmpl;
  rectangleTemplate(70, 50, 1, 0.75, tmpl);
  const MatchRule rule{1, false};
  std::vector<int> extents;
  computeResponses(dil, rule, resp, &extents);
  int empty = 0;
  for (size_t k = 0; k < extents.size(); k += 2) empty += extents[k] == extents[k + 1];
  EXPECT_GT(empty, static_cast<int>(extents.size() / 2) / 4);  // the case the extents are for
  for (double angle : {0.0, 3.0, 90.0, 181.0}) {
    std::vector<PlacedPoint> pts;
    placeTemplate(tmpl, angle, 1.0, pts);
    for (const cv::Rect window : {cv::Rect(-5, -5, 130, 100), cv::Rect(45, 30, 19, 19), cv::Rect(100, 50, 25, 25)}) {
      cv::Mat clipped, ref;
      similarityMap(resp, dil.rows, pts, window, clipped, extents);
      similarityMapRef(dil, rule, pts, window, ref);
      EXPECT_TRUE(sameMat(clipped, ref)) << "angle " << angle << ", window " << window;
    }
  }
}

TEST(Similarity, PeaksAtTheRenderedPose) {
  testing::RectScene s;
  s.cx = 150.3;
  s.cy = 118.6;
  s.angleDeg = 12;
  s.label = true;
  s.noiseSigma = 3;
  const cv::Mat img = testing::renderRect(s);
  cv::Mat gx, gy, codes, dil, resp;
  computeEdgeCodes(img, 20, true, gx, gy, codes);
  dilateCodes(codes, 1, dil);
  const MatchRule rule{1, true};
  computeResponses(dil, rule, resp);
  std::vector<ContourPoint> tmpl;
  rectangleTemplate(s.w, s.h, 2, 3, tmpl);
  int best = -1;
  double bestAngle = 0;
  cv::Point bestAt;
  for (double a = 0; a <= 24; a += 1) {
    std::vector<PlacedPoint> pts;
    placeTemplate(tmpl, a, 1.0, pts);
    cv::Mat map;
    similarityMap(resp, dil.rows, pts, cv::Rect(120, 90, 60, 60), map);
    double mx;
    cv::Point at;
    cv::minMaxLoc(map, nullptr, &mx, nullptr, &at);
    if (mx > best) {
      best = static_cast<int>(mx);
      bestAngle = a;
      bestAt = at + cv::Point(120, 90);
    }
  }
  EXPECT_NEAR(bestAngle, 12, 1.0);
  EXPECT_NEAR(bestAt.x, 150.3, 1.0);
  EXPECT_NEAR(bestAt.y, 118.6, 1.0);
  EXPECT_GT(best, 0.9 * static_cast<double>(tmpl.size()));
}

TEST(Peak, ParabolaVertexIsExact) {
  auto f = [](double x) { return 5 - 2 * (x - 0.3) * (x - 0.3); };
  EXPECT_NEAR(parabolicPeak(f(-1), f(0), f(1)), 0.3, 1e-12);
  EXPECT_EQ(parabolicPeak(1, 1, 1), 0);
}

TEST(Fit, RecoversSubPixelSubDegreePoseDespiteALabel) {
  for (int i = 0; i < 5; ++i) {
    testing::RectScene s;
    s.cx = 160 + 0.137 * i * 3;
    s.cy = 120 - 0.291 * i;
    s.angleDeg = -7.3 + 3.1 * i;
    s.label = true;
    s.noiseSigma = 2;
    s.seed = 10 + i;
    const cv::Mat img = testing::renderRect(s);
    cv::Mat gx, gy, codes;
    computeEdgeCodes(img, 20, true, gx, gy, codes);
    std::vector<ContourPoint> tmpl;
    rectangleTemplate(s.w, s.h, 2, 3, tmpl);
    FitParams p;
    p.minMagnitude = 20;
    p.ignorePolarity = true;
    const Pose2 start{std::round(s.cx) + 1, std::round(s.cy) - 1, std::round(s.angleDeg) + 1};
    const FitResult r = fitToEdges(gx, gy, tmpl, start, 1.0, p);
    EXPECT_NEAR(r.pose.x, s.cx, 0.05) << i;
    EXPECT_NEAR(r.pose.y, s.cy, 0.05) << i;
    EXPECT_NEAR(r.pose.angleDeg, s.angleDeg, 0.05) << i;
    EXPECT_GT(r.inliers, 0.9 * static_cast<double>(tmpl.size()));
    EXPECT_LT(r.rmsPx, 0.3);
  }
}

}  // namespace
}  // namespace pv::contour
