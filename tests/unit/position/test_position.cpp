#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "common/angles.h"
#include "pipeline/position/position.h"

namespace pv {
namespace {

struct Face {
  double x, y, rz, z;
  bool label = false;
  bool tape = false;           // a darker band 48 mm wide along the length, on the centre line
  double l = 0, w = 0;         // size when not the render's
  bool flap = false;           // the flap seam: a dark line 3 mm wide along the length, on the centre line
  bool printRow = false;       // a white label and a row of dark print, their edges in line
  bool printInLine = false;    // ... their edges in line with one polarity, 35 mm short of the sides
};

// A distorted camera 2.6 m above the floor, tilted by 4 degrees, looking down.
StereoCalibration makeCalibration() {
  StereoCalibration c;
  c.imageSize = cv::Size(640, 512);
  c.K1 = cv::Matx33d(900, 0, 322.5, 0, 900, 251.0, 0, 0, 1);
  c.K2 = c.K1;
  c.D1 = (cv::Mat_<double>(1, 5) << -0.12, 0.06, 0.0008, -0.0005, 0);
  c.T = cv::Vec3d(-665, 0, 0);
  cv::Matx33d down(1, 0, 0, 0, -1, 0, 0, 0, -1);  // camera z = -robot z
  cv::Matx33d tilt;
  cv::Rodrigues(cv::Vec3d(deg2rad(4), deg2rad(-2), 0), tilt);
  const cv::Matx33d R = down * tilt;
  c.cameraToRobot = cv::Matx44d(R(0, 0), R(0, 1), R(0, 2), 40, R(1, 0), R(1, 1), R(1, 2), -25, R(2, 0), R(2, 1),
                                R(2, 2), 2600, 0, 0, 0, 1);
  return c;
}

// A floor band of another brightness (240: a white floor marking), robot y in [lo, hi].
struct Band {
  double lo = 0, hi = 0, value = 240;
};

// Renders faces at their heights (2x2 supersampled rays through the distorted lens) on the
// floor (70) and its bands.
cv::Mat render(const StereoCalibration& calib, const std::vector<Face>& faces, double l, double w,
               const std::vector<Band>& bands = {}) {
  const int ss = 2;
  std::vector<cv::Point2f> px;
  for (int v = 0; v < calib.imageSize.height; ++v)
    for (int u = 0; u < calib.imageSize.width; ++u)
      for (int j = 0; j < ss; ++j)
        for (int i = 0; i < ss; ++i)
          px.emplace_back(static_cast<float>(u + (i + 0.5) / ss - 0.5), static_cast<float>(v + (j + 0.5) / ss - 0.5));
  std::vector<cv::Point2f> norm;
  cv::undistortPoints(px, norm, calib.K1, calib.D1, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 1e-9));
  const cv::Matx44d& T = calib.cameraToRobot;
  cv::Mat img(calib.imageSize, CV_32F, cv::Scalar(0));
  cv::RNG rng(5);
  for (size_t k = 0; k < norm.size(); ++k) {
    const cv::Vec3d d(T(0, 0) * norm[k].x + T(0, 1) * norm[k].y + T(0, 2), T(1, 0) * norm[k].x + T(1, 1) * norm[k].y + T(1, 2),
                      T(2, 0) * norm[k].x + T(2, 1) * norm[k].y + T(2, 2));
    double value = 70;
    {
      const double t = -T(2, 3) / d[2];  // the floor, z = 0
      const double y = T(1, 3) + t * d[1];
      for (const Band& b : bands)
        if (y >= b.lo && y <= b.hi) value = b.value;
    }
    double bestZ = -1e9;
    for (const Face& f : faces) {
      const double t = (f.z - T(2, 3)) / d[2];
      const double x = T(0, 3) + t * d[0] - f.x, y = T(1, 3) + t * d[1] - f.y;
      const double a = deg2rad(f.rz), u = x * std::cos(a) + y * std::sin(a), v = -x * std::sin(a) + y * std::cos(a);
      const double fl = f.l > 0 ? f.l : l, fw = f.w > 0 ? f.w : w;
      if (std::abs(u) <= fl / 2 && std::abs(v) <= fw / 2 && f.z > bestZ) {
        bestZ = f.z;
        value = 185;
        if (f.tape && std::abs(v) < 24) value = 150;
        if (f.flap && std::abs(v) < 1.5) value = 90;
        if (f.label && u > -60 && u < 60 && v > -40 && v < 20) value = 110;
        if (f.printRow && u > -172 && u < 0 && v > -100 && v < -60) value = 235;
        if (f.printRow && u >= 0 && u < 172 && v > -100 && v < -88) value = 90;
        if (f.printInLine && u > -165 && u < -10 && v > -125 && v < -100) value = 235;
        if (f.printInLine && u >= -10 && u < 165 && v >= -100 && v < -88) value = 90;
      }
    }
    const int idx = static_cast<int>(k) / (ss * ss);
    img.at<float>(idx / calib.imageSize.width, idx % calib.imageSize.width) += static_cast<float>(value / (ss * ss));
  }
  cv::Mat noise(img.size(), CV_32F);
  rng.fill(noise, cv::RNG::NORMAL, 0, 2.0);
  img += noise;
  cv::Mat out;
  img.convertTo(out, CV_8U);
  return out;
}

ModelConfig boxModel() {
  ModelConfig m;
  m.name = "box";
  m.sizeMm = cv::Vec3d(400, 300, 200);
  return m;
}

TEST(Position, RecoversPoseSubPixelFromRoughCandidates) {
  const StereoCalibration calib = makeCalibration();
  const std::vector<Face> faces = {{-230.4, -165.2, 3.7, 344, true}, {190.6, -150.9, -2.2, 344, false},
                                   {-205.3, 205.8, 88.6, 344, true}, {215.1, 175.5, 1.3, 346, false}};
  const cv::Mat gray = render(calib, faces, 400, 300);
  auto stage = PositionStage::create(calib, {boxModel()}, PositionParams{});
  ASSERT_TRUE(stage);
  std::vector<Candidate> cands;
  for (size_t i = 0; i < faces.size(); ++i) {
    const Face& f = faces[i];
    Candidate c;
    c.x = f.x + (i % 2 ? 17 : -12);
    c.y = f.y + (i % 2 ? -9 : 14);
    c.rz = wrapAngleDeg(f.rz + (i % 2 ? 3.5 : -2.5), 180);
    c.z = f.z;
    c.layerZ = 344;
    cands.push_back(c);
  }
  std::vector<Detection> out;
  ASSERT_TRUE(stage->position(gray, cands, out));
  ASSERT_EQ(out.size(), faces.size());
  for (const Face& f : faces) {
    const Detection* hit = nullptr;
    for (const Detection& d : out)
      if (std::hypot(d.x - f.x, d.y - f.y) < 10) hit = &d;
    ASSERT_NE(hit, nullptr) << f.x << ", " << f.y;
    EXPECT_NEAR(hit->x, f.x, 0.6);
    EXPECT_NEAR(hit->y, f.y, 0.6);
    EXPECT_LT(angleDiffDeg(hit->rz, f.rz, 180), 0.15);
    EXPECT_NEAR(hit->z, f.z, 1e-6);
    EXPECT_GT(hit->score, 0.8);
    EXPECT_GT(hit->u, 0);
    EXPECT_LT(hit->u, 640);
  }
  // Pick order: descending x + y within the layer.
  for (size_t i = 1; i < out.size(); ++i) EXPECT_GE(out[i - 1].x + out[i - 1].y, out[i].x + out[i].y);
}

TEST(Position, RejectsCandidatesWithoutAFaceAndKeepsTheBetterOfAnOverlap) {
  const StereoCalibration calib = makeCalibration();
  const std::vector<Face> faces = {{-100, -50, 10, 344, true}};
  const cv::Mat gray = render(calib, faces, 400, 300);
  auto stage = PositionStage::create(calib, {boxModel()}, PositionParams{});
  ASSERT_TRUE(stage);
  std::vector<Candidate> cands(3);
  cands[0] = Candidate{0, -95, -45, 344, 12};       // the face
  cands[1] = Candidate{0, -110, -40, 344, 100};     // same place, rotated by 90 degrees: false
  cands[2] = Candidate{0, 350, 250, 344, 0};        // empty floor
  std::vector<Detection> out;
  ASSERT_TRUE(stage->position(gray, cands, out));
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NEAR(out[0].x, -100, 0.6);
  EXPECT_NEAR(out[0].rz, 10, 0.15);
}

// Two boxes of half the model's length pressed together (a 3 mm gap) look like one face of the
// model: all four of its sides are edges. The gap across its interior gives it away. A true
// face with sealing tape along its length keeps its place.
TEST(Position, AFaceAcrossTheSeamOfTwoBoxesIsRejected) {
  const StereoCalibration calib = makeCalibration();
  std::vector<Face> faces;
  for (int i = 0; i < 4; ++i) faces.push_back({-301.5 + i * 203.0, -160, 0, 344, false, true, 200, 300});
  faces.push_back({0, 200, 0, 344, true, true});  // a true face of the model, taped
  const cv::Mat gray = render(calib, faces, 400, 300);
  auto stage = PositionStage::create(calib, {boxModel()}, PositionParams{});
  ASSERT_TRUE(stage);
  std::vector<Candidate> cands;
  for (double x : {-200.0, 0.0, 200.0}) cands.push_back(Candidate{0, x - 3, -157, 344, 1});  // two small boxes each
  cands.push_back(Candidate{0, 4, 196, 344, -1});
  std::vector<Detection> out;
  ASSERT_TRUE(stage->position(gray, cands, out));
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NEAR(out[0].x, 0, 0.6);
  EXPECT_NEAR(out[0].y, 200, 0.6);
}

// A face whose near side lies against a white floor marking: that side's edge has the other
// polarity (the face is the darker side of it). The face is still found, where it is.
TEST(Position, AFaceBesideABrighterMarkingIsFound) {
  const StereoCalibration calib = makeCalibration();
  const std::vector<Face> faces = {{20.3, 0.6, 1.2, 344, true, true}};
  const cv::Mat gray = render(calib, faces, 400, 300, {Band{-400, -148}});
  auto stage = PositionStage::create(calib, {boxModel()}, PositionParams{});
  ASSERT_TRUE(stage);
  std::vector<Candidate> cands = {Candidate{0, 14, 7, 344, 2.5}};
  std::vector<Detection> out;
  ASSERT_TRUE(stage->position(gray, cands, out));
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NEAR(out[0].x, 20.3, 0.8);
  EXPECT_NEAR(out[0].y, 0.6, 0.8);
  EXPECT_LT(angleDiffDeg(out[0].rz, 1.2, 180), 0.2);
}

// The face at (-12.5, 20.2), turned 0.8 degrees, is found where it is from a candidate a few
// mm off.
void expectFoundAlone(const Face& face) {
  const StereoCalibration calib = makeCalibration();
  const cv::Mat gray = render(calib, {face}, 400, 300);
  auto stage = PositionStage::create(calib, {boxModel()}, PositionParams{});
  ASSERT_TRUE(stage);
  std::vector<Detection> out;
  ASSERT_TRUE(stage->position(gray, {Candidate{0, -8, 16, 344, 2}}, out));
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NEAR(out[0].x, -12.5, 0.6);
  EXPECT_NEAR(out[0].y, 20.2, 0.6);
}

// A white label and a row of print beside it, their upper edges on one line across the
// face's length: an edge all along it, but one that changes polarity where the label ends. A
// seam between two boxes keeps its polarity; the face is found.
TEST(Position, ALabelInLineWithPrintIsNoSeam) {
  Face face{-12.5, 20.2, 0.8, 344};
  face.printRow = true;
  expectFoundAlone(face);
}

// A white label and a row of dark print beside it, the label's lower edge in line with the
// print's upper edge: one polarity all along the face's length, but it stops 35 mm short of
// both sides. The gap or step between two boxes runs on to the sides; the face is found.
TEST(Position, PrintInLineWithALabelThatStopsShortOfTheSidesIsNoSeam) {
  Face face{-12.5, 20.2, 0.8, 344};
  face.printInLine = true;
  expectFoundAlone(face);
}

// Two boxes pressed together along their width, each with its flap seam: a face offset by
// half a box has its long sides on the two flap seams and the gap on its own centre line, and
// beside the boxes' outer sides lies something almost as bright as they are, so it may score
// better than each true face. The two true faces replace it.
TEST(Position, TwoTrueFacesReplaceTheFaceAcrossTheirHalves) {
  const StereoCalibration calib = makeCalibration();
  const std::vector<Face> faces = {{10, -151.5, 0, 344}, {10, 151.5, 0, 344}};
  std::vector<Face> flapped = faces;
  for (Face& f : flapped) f.flap = true;
  const cv::Mat gray = render(calib, flapped, 400, 300, {Band{-2000, -303.5, 165}, Band{303.5, 2000, 165}});
  auto stage = PositionStage::create(calib, {boxModel()}, PositionParams{});
  ASSERT_TRUE(stage);
  const std::vector<Candidate> cands = {Candidate{0, 12, 2, 344, 1}, Candidate{0, 14, -145, 344, -1},
                                        Candidate{0, 7, 155, 344, 1}};
  std::vector<Detection> out;
  ASSERT_TRUE(stage->position(gray, cands, out));
  ASSERT_EQ(out.size(), 2u);
  for (const Face& f : faces) {
    bool hit = false;
    for (const Detection& d : out) hit = hit || std::hypot(d.x - f.x, d.y - f.y) < 1.0;
    EXPECT_TRUE(hit) << f.y;
  }
}

// Extraction on a blob of boxes pressed together may give a candidate's angle further off than
// the rotation window (search_deg, 6): where the similarity is best at the window's end, the
// window grows that way.
TEST(Position, ACandidateFurtherOffThanTheAngleWindowIsFound) {
  const StereoCalibration calib = makeCalibration();
  const std::vector<Face> faces = {{-30.2, 40.7, 1.6, 344, true, true}};
  const cv::Mat gray = render(calib, faces, 400, 300);
  auto stage = PositionStage::create(calib, {boxModel()}, PositionParams{});
  ASSERT_TRUE(stage);
  for (double off : {-10.5, 10.0}) {
    const std::vector<Candidate> cands = {Candidate{0, -26, 36, 344, 1.6 + off}};
    std::vector<Detection> out;
    ASSERT_TRUE(stage->position(gray, cands, out));
    ASSERT_EQ(out.size(), 1u) << off;
    EXPECT_NEAR(out[0].x, -30.2, 0.6) << off;
    EXPECT_NEAR(out[0].y, 40.7, 0.6) << off;
    EXPECT_LT(angleDiffDeg(out[0].rz, 1.6, 180), 0.15) << off;
  }
}

// A box alone on an empty pallet: its long sides lie on boards brighter than the box, its
// short sides cross boards and the darker gaps between them, so every side's edge changes
// polarity or has the other one. With the range image's word that the box stands alone (its
// whole silhouette outline on the layer boundary) it is found, measured with either polarity;
// so it is with its outline on the boundary along half of it or more (a box at a pallet's
// edge), from the sharp peak of S of either polarity; inside a blob of boxes, such a face is
// not taken.
TEST(Position, ABoxAloneOnPalletBoardsIsFound) {
  const StereoCalibration calib = makeCalibration();
  const std::vector<Face> faces = {{15.4, -4.8, -1.1, 344, true}};
  std::vector<Band> boards;
  for (double y = -420; y < 420; y += 100) boards.push_back(Band{y, y + 65, 235});  // 65 mm boards, 35 mm gaps
  const cv::Mat gray = render(calib, faces, 400, 300, boards);
  auto stage = PositionStage::create(calib, {boxModel()}, PositionParams{});
  ASSERT_TRUE(stage);
  Candidate alone{0, 10, 1, 344, 0.5};
  alone.score = 0.99;
  alone.inside = 0.98;
  std::vector<Detection> out;
  ASSERT_TRUE(stage->position(gray, {alone}, out));
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NEAR(out[0].x, 15.4, 0.8);
  EXPECT_NEAR(out[0].y, -4.8, 0.8);
  EXPECT_LT(angleDiffDeg(out[0].rz, -1.1, 180), 0.2);
  Candidate atEdge = alone;
  atEdge.score = 0.6;
  ASSERT_TRUE(stage->position(gray, {atEdge}, out));
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NEAR(out[0].x, 15.4, 0.8);
  EXPECT_NEAR(out[0].y, -4.8, 0.8);
  EXPECT_LT(angleDiffDeg(out[0].rz, -1.1, 180), 0.2);
  Candidate inBlob = alone;
  inBlob.score = 0.4;
  ASSERT_TRUE(stage->position(gray, {inBlob}, out));
  EXPECT_TRUE(out.empty());
}

TEST(Position, ErrorsNameTheImageSize) {
  const StereoCalibration calib = makeCalibration();
  auto stage = PositionStage::create(calib, {boxModel()}, PositionParams{});
  ASSERT_TRUE(stage);
  std::vector<Detection> out;
  const auto r = stage->position(cv::Mat::zeros(100, 120, CV_8U), {}, out);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::kCalibration);
  EXPECT_NE(r.error().message.find("120x100"), std::string::npos);
}

TEST(Position, TheRandomDotPairIsCheckedBeforeUse) {
  const StereoCalibration calib = makeCalibration();
  auto stage = PositionStage::create(calib, {boxModel()}, PositionParams{});
  ASSERT_TRUE(stage);
  const cv::Mat good = cv::Mat::zeros(calib.imageSize, CV_8U);
  EXPECT_TRUE(stage->setDotPair(good, good));
  EXPECT_TRUE(stage->setDotPair(cv::Mat(), cv::Mat()));  // none: the gray image alone
  EXPECT_TRUE(stage->setDotPair(cv::Mat::zeros(calib.imageSize, CV_16U), cv::Mat::zeros(calib.imageSize, CV_16U)));
  auto r = stage->setDotPair(good, cv::Mat());
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::kInvalidArgument);
  EXPECT_NE(r.error().message.find("only one"), std::string::npos);
  r = stage->setDotPair(good, cv::Mat::zeros(100, 120, CV_8U));
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::kCalibration);
  EXPECT_NE(r.error().message.find("right image is 120x100"), std::string::npos);
  r = stage->setDotPair(cv::Mat::zeros(calib.imageSize, CV_8UC3), good);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::kInvalidArgument);
  EXPECT_NE(r.error().message.find("left image must be"), std::string::npos);
}

}  // namespace
}  // namespace pv
