#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "pipeline/position/sides.h"

namespace pv::position {
namespace {

// A supersampled image: background 60, an axis-aligned face of 150 with edges at sub-pixel
// positions, optionally a bright 3 px line parallel to its right side `gap` px outside it
// (the lower layer seen through a gap between two boxes).
struct Scene {
  double x0 = 100.3, x1 = 300.7, y0 = 80.6, y1 = 220.2;
  double gap = 0;
};

cv::Mat render(const Scene& s, cv::Size size = {420, 320}) {
  const int ss = 8;
  cv::Mat img(size, CV_32F, cv::Scalar(0));
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) {
      double sum = 0;
      for (int j = 0; j < ss; ++j)
        for (int i = 0; i < ss; ++i) {
          const double u = x - 0.5 + (i + 0.5) / ss, v = y - 0.5 + (j + 0.5) / ss;
          double val = 60;
          if (u >= s.x0 && u < s.x1 && v >= s.y0 && v < s.y1) val = 150;
          if (s.gap > 0 && u >= s.x1 + s.gap && u < s.x1 + s.gap + 3 && v >= s.y0 - 20 && v < s.y1 + 20) val = 230;
          sum += val;
        }
      img.at<float>(y, x) = static_cast<float>(sum / (ss * ss));
    }
  cv::Mat out;
  img.convertTo(out, CV_8U);
  return out;
}

void gradients(const cv::Mat& img, cv::Mat& gx, cv::Mat& gy) {
  cv::Mat codes;
  contour::computeEdgeCodes(img, 10.0f, true, gx, gy, codes);
}

// A w x h face of 150 on 60, centred at (210, 180) and turned by a degrees (8x supersampled).
cv::Mat renderTurned(double w, double h, double a) {
  cv::Mat img(360, 420, CV_8U, cv::Scalar(60));
  const cv::RotatedRect rect({210.0f, 180.0f}, {static_cast<float>(w), static_cast<float>(h)}, static_cast<float>(a));
  cv::Point2f c[4];
  rect.points(c);
  cv::Mat big(img.rows * 8, img.cols * 8, CV_8U, cv::Scalar(60));
  std::vector<cv::Point> poly;
  for (const auto& q : c) poly.emplace_back(cvRound((q.x + 0.5) * 8 - 0.5), cvRound((q.y + 0.5) * 8 - 0.5));
  cv::fillConvexPoly(big, poly, cv::Scalar(150));
  cv::resize(big, img, img.size(), 0, 0, cv::INTER_AREA);
  return img;
}

TEST(Caliper, ProfilePeakLiesOnTheSubPixelEdge) {
  const Scene s;
  cv::Mat gx, gy;
  gradients(render(s), gx, gy);
  const double w = s.x1 - s.x0, h = s.y1 - s.y0;
  const contour::Pose2 truth{(s.x0 + s.x1) / 2, (s.y0 + s.y1) / 2, 0};
  CaliperParams p;
  std::vector<double> profile, hits;
  SidePeaks peaks;
  // Predicted 2.2 px to the left: the right side's edge lies 2.2 px outside, the left one 2.2 px inside.
  const contour::Pose2 off{truth.x - 2.2, truth.y, 0};
  sideProfile(gx, gy, off, w, h, 0, p, profile, hits);
  profilePeaks(profile, hits, p, peaks);
  ASSERT_EQ(peaks.offsets.size(), 1u);
  EXPECT_NEAR(peaks.offsets[0], 2.2, 0.15);
  sideProfile(gx, gy, off, w, h, 2, p, profile, hits);
  profilePeaks(profile, hits, p, peaks);
  ASSERT_EQ(peaks.offsets.size(), 1u);
  EXPECT_NEAR(peaks.offsets[0], -2.2, 0.15);
}

TEST(Caliper, MeasuresTheFaceNotTheBrighterLineBesideIt) {
  Scene s;
  s.gap = 4;
  cv::Mat gx, gy;
  gradients(render(s), gx, gy);
  const double w = s.x1 - s.x0, h = s.y1 - s.y0;
  const contour::Pose2 truth{(s.x0 + s.x1) / 2, (s.y0 + s.y1) / 2, 0};
  CaliperParams p;
  CaliperScratch sc;
  // Predicted between the face's right edge and the line: both are within reach of side 0,
  // and the line's outer flank (its bright side towards the face) is the stronger edge.
  const CaliperResult r = measureRectangle(gx, gy, {truth.x + 2.5, truth.y - 1.5, 0}, w, h, p, sc);
  ASSERT_GE(sc.peaks[0].offsets.size(), 1u);
  EXPECT_TRUE(r.measured[0] && r.measured[1]);
  EXPECT_NEAR(r.pose.x, truth.x, 0.2);
  EXPECT_NEAR(r.pose.y, truth.y, 0.2);
  EXPECT_NEAR(r.width, w, 0.4);
  EXPECT_NEAR(r.height, h, 0.4);
  for (double v : r.support) EXPECT_GT(v, 0.9);
}

TEST(Caliper, RotatedFaceIsMeasuredInItsOwnFrame) {
  // The face of ProfilePeak... turned by 30 degrees about its centre.
  const double w = 180.4, h = 120.6, a = 30.0;
  cv::Mat gx, gy;
  gradients(renderTurned(w, h, a), gx, gy);
  CaliperParams p;
  CaliperScratch sc;
  const CaliperResult r = measureRectangle(gx, gy, {212.0, 178.5, a}, w, h, p, sc);
  EXPECT_TRUE(r.measured[0] && r.measured[1]);
  EXPECT_NEAR(r.pose.x, 210.0, 0.25);
  EXPECT_NEAR(r.pose.y, 180.0, 0.25);
  EXPECT_NEAR(r.pose.angleDeg, a, 0.1);
  // Predicted a degree off: the long sides lean across their edges by 3 px end to end; the
  // caliper turns the face back by what its sides say. Predicted more than the turn scan's 3
  // degrees off (the similarity search ends there when a side shows little edge): the scan
  // goes on while the sides get sharper.
  for (double off : {-1.0, 1.0, -4.5, 4.5}) {
    const CaliperResult t = measureRectangle(gx, gy, {211.0, 179.0, a + off}, w, h, p, sc);
    EXPECT_TRUE(t.measured[0] && t.measured[1]) << off;
    EXPECT_NEAR(t.pose.angleDeg, a, 0.1) << off;
    EXPECT_NEAR(t.pose.x, 210.0, 0.25) << off;
    EXPECT_NEAR(t.pose.y, 180.0, 0.25) << off;
    // On its edges, every side fully supported: not measured anew (remeasureTurned).
    CaliperResult again = t;
    EXPECT_FALSE(remeasureTurned(gx, gy, w, h, p, sc, again)) << off;
  }
}

TEST(Caliper, MeasuredAtAGivenAngleTheFaceIsNotTurned) {
  // The face of RotatedFace..., measured at its own angle and half a degree off it: the sides
  // are paired at that angle, the centre stays within a few tenths of a pixel.
  const double w = 180.4, h = 120.6, a = 30.0;
  cv::Mat gx, gy;
  gradients(renderTurned(w, h, a), gx, gy);
  CaliperParams p;
  CaliperScratch sc;
  for (double off : {0.0, 0.5, -0.5}) {
    const CaliperResult r = measureAtAngle(gx, gy, {212.5, 177.5, a + off}, w, h, p, sc);
    EXPECT_TRUE(r.measured[0] && r.measured[1]) << off;
    EXPECT_EQ(r.pose.angleDeg, a + off);
    EXPECT_NEAR(r.pose.x, 210.0, 0.3) << off;
    EXPECT_NEAR(r.pose.y, 180.0, 0.3) << off;
  }
}

TEST(Caliper, PartOfABiggerFaceHasASideWithoutSupport) {
  const Scene s;  // 200 px wide face; the hypothesis is its left 120 px
  cv::Mat gx, gy;
  gradients(render(s), gx, gy);
  const double w = 120, h = s.y1 - s.y0;
  CaliperParams p;
  CaliperScratch sc;
  const CaliperResult r = measureRectangle(gx, gy, {s.x0 + w / 2, (s.y0 + s.y1) / 2, 0}, w, h, p, sc);
  EXPECT_FALSE(r.measured[0]);  // no pair of edges 120 px apart along x
  EXPECT_TRUE(r.measured[1]);
  EXPECT_LT(r.support[0], 0.05);  // its right side crosses the face
  EXPECT_GT(r.support[2], 0.9);
}

TEST(Caliper, EdgeOfThePolarityNotExpectedIsIgnored) {
  const Scene s;
  cv::Mat gx, gy;
  gradients(render(s), gx, gy);
  const double w = s.x1 - s.x0, h = s.y1 - s.y0;
  CaliperParams p;
  p.brightFace = false;  // expects a face darker than its surroundings
  std::vector<double> profile, hits;
  SidePeaks peaks;
  sideProfile(gx, gy, {(s.x0 + s.x1) / 2, (s.y0 + s.y1) / 2, 0}, w, h, 0, p, profile, hits);
  profilePeaks(profile, hits, p, peaks);
  EXPECT_TRUE(peaks.offsets.empty());
  p.ignorePolarity = true;
  sideProfile(gx, gy, {(s.x0 + s.x1) / 2, (s.y0 + s.y1) / 2, 0}, w, h, 0, p, profile, hits);
  profilePeaks(profile, hits, p, peaks);
  ASSERT_EQ(peaks.offsets.size(), 1u);
  EXPECT_NEAR(peaks.offsets[0], 0.0, 0.15);
}

// A w x h face of 150 centred at (210, 180), turned by a degrees, between two neighbours of 150
// whose straight dark gap lines (3 px of 40, at angle 0) touch its corners; in the wedges of
// gap between them the layer below shows through, at 110. The lines' inner flanks have the
// polarity of the face's own edges (8x supersampled).
cv::Mat renderInWedges(double w, double h, double a) {
  const int ss = 8;
  const cv::Size size(420, 360);
  cv::Mat big(size.height * ss, size.width * ss, CV_8U, cv::Scalar(150));
  auto toBig = [&](double x, double y) { return cv::Point(cvRound((x + 0.5) * ss - 0.5), cvRound((y + 0.5) * ss - 0.5)); };
  const cv::RotatedRect rect({210.0f, 180.0f}, {static_cast<float>(w), static_cast<float>(h)}, static_cast<float>(a));
  const cv::Rect2f box = rect.boundingRect2f();
  cv::rectangle(big, toBig(box.x - 20, box.y), toBig(box.x + box.width + 20, box.y + box.height), cv::Scalar(110), cv::FILLED);
  cv::rectangle(big, toBig(box.x - 20, box.y - 3), toBig(box.x + box.width + 20, box.y), cv::Scalar(40), cv::FILLED);
  cv::rectangle(big, toBig(box.x - 20, box.y + box.height), toBig(box.x + box.width + 20, box.y + box.height + 3),
                cv::Scalar(40), cv::FILLED);
  cv::Point2f c[4];
  rect.points(c);
  std::vector<cv::Point> poly;
  for (const auto& q : c) poly.push_back(toBig(q.x, q.y));
  cv::fillConvexPoly(big, poly, cv::Scalar(150));
  cv::Mat img;
  cv::resize(big, img, size, 0, 0, cv::INTER_AREA);
  return img;
}

// Predicted at the neighbours' angle, 4-4.5 degrees off the face's, the caliper's turn around
// the centre it measured there may keep the sides on the gap lines (with noise, in about one
// case of three); measured anew at trial angles, the face is found at its own.
TEST(Caliper, AFaceTurnedBetweenStraightGapsIsMeasuredAnewAtItsAngle) {
  const double w = 200.3, h = 130.6;
  int stuck = 0;
  for (double a : {4.0, 4.5, -4.0})
    for (int seed = 1; seed <= 5; ++seed) {
      cv::Mat img = renderInWedges(w, h, a), noisy;
      cv::Mat noise(img.size(), CV_32F);
      cv::RNG rng(seed);
      rng.fill(noise, cv::RNG::NORMAL, 0, 8);
      img.convertTo(noisy, CV_32F);
      noisy += noise;
      noisy.convertTo(img, CV_8U);
      cv::Mat gx, gy;
      gradients(img, gx, gy);
      CaliperParams p;
      CaliperScratch sc;
      CaliperResult r = measureRectangle(gx, gy, {210.5, 180.5, 0.0}, w, h, p, sc);
      const bool wasOff = std::abs(r.pose.angleDeg - a) > 1;
      stuck += wasOff;
      EXPECT_EQ(remeasureTurned(gx, gy, w, h, p, sc, r), wasOff) << a << " " << seed;
      EXPECT_TRUE(r.measured[0] && r.measured[1]) << a << " " << seed;
      EXPECT_NEAR(r.pose.angleDeg, a, 0.15) << a << " " << seed;
      EXPECT_NEAR(r.pose.x, 210.0, 0.3) << a << " " << seed;
      EXPECT_NEAR(r.pose.y, 180.0, 0.3) << a << " " << seed;
      for (double v : r.support) EXPECT_GT(v, 0.9) << a << " " << seed;
    }
  EXPECT_GE(stuck, 3);  // the case the measurement anew is for occurs here
}

}  // namespace
}  // namespace pv::position
