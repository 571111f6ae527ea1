// Stereo calibration on real chessboard pairs: Debian's opencv-doc ships left01..14.jpg and
// right01..14.jpg (no pair 10), 640x480, 9x6 inner corners; the square size is not
// published, 25 mm is assumed (it only scales T).
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>

#include <opencv2/core.hpp>

#include "pipeline/calib/camera_calibration.h"
#include "pipeline/calib/stereo_calibration.h"
#include "pipeline/calib/stereo_views.h"

namespace pv {
namespace {

const std::string kData = "/usr/share/doc/opencv-doc/examples/data";
const cv::Size kBoard(9, 6);
const ChessboardSpec kSpec{kBoard, 25.0};

class OpencvDocPairs : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!std::filesystem::exists(kData + "/left01.jpg")) return;
    auto set = loadStereoViews(kData + "/left[0-9]*.jpg", kData + "/right[0-9]*.jpg", kBoard);
    if (set) set_ = new StereoViewSet(std::move(*set));
  }
  static void TearDownTestSuite() {
    delete set_;
    set_ = nullptr;
  }
  void SetUp() override {
    if (!std::filesystem::exists(kData + "/left01.jpg"))
      GTEST_SKIP() << "opencv-doc is not installed (" << kData << "; scripts/packages/base.txt installs it)";
    ASSERT_NE(set_, nullptr) << "the opencv-doc pairs could not be loaded";
  }
  static StereoViewSet* set_;
};
StereoViewSet* OpencvDocPairs::set_ = nullptr;

}  // namespace

TEST_F(OpencvDocPairs, FindsEveryBoardAndMeetsTheReprojectionAndEpipolarTargets) {
  ASSERT_EQ(set_->views.size(), 13u);
  EXPECT_EQ(set_->imageSize, cv::Size(640, 480));
  for (const auto& v : set_->views) {
    EXPECT_EQ(v.cornersLeft.size(), 54u) << v.left;
    EXPECT_EQ(v.cornersRight.size(), 54u) << v.right;
  }
  auto r = calibrateStereo(set_->views, set_->imageSize, kSpec, {});
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_LE(r->rms, 0.5);
  EXPECT_LE(r->epipolarMean, 0.5);
  EXPECT_GE(r->usedViews, 8);
  // The right camera sits to the right of the left one: x_right = R x_left + T, T.x < 0.
  EXPECT_LT(r->calib.T[0], 0);
  EXPECT_GT(std::abs(r->calib.T[0]), 5 * std::hypot(r->calib.T[1], r->calib.T[2]));
  // The left focal length agrees with the independent calibration shipped beside the images
  // (left_intrinsics.yml, fx = fy = 535.9 px).
  EXPECT_NEAR(r->calib.K1(0, 0), 535.9, 0.02 * 535.9);
  EXPECT_NEAR(r->calib.K1(1, 1), 535.9, 0.02 * 535.9);
  // Every used view has its own figures; every rejected one says why.
  for (const auto& v : r->views) {
    EXPECT_GE(v.rms, 0) << v.left;
    EXPECT_GE(v.epipolarMean, 0) << v.left;
    EXPECT_EQ(v.used, v.rejected.empty()) << v.left << ": " << v.rejected;
  }
}

// One calibration run for both kinds of bad views (each run costs seconds).
TEST_F(OpencvDocPairs, RejectsDisplacedCornersAndReportsViewsWithoutTheBoard) {
  std::vector<StereoViewInput> views = set_->views;
  // A detection gone wrong: one row of the right board 3 px off.
  for (int c = 0; c < kBoard.width; ++c) views[5].cornersRight[static_cast<size_t>(2 * kBoard.width + c)].y += 3.0f;
  views[0].cornersLeft.clear();
  views[1].cornersLeft.clear();
  views[1].cornersRight.clear();
  auto r = calibrateStereo(views, set_->imageSize, kSpec, {});
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_FALSE(r->views[5].used);
  EXPECT_NE(r->views[5].rejected.find("outlier"), std::string::npos) << r->views[5].rejected;
  EXPECT_GT(r->views[5].epipolarMax, 2.0);
  EXPECT_LE(r->rms, 0.5);
  EXPECT_LE(r->epipolarMean, 0.5);

  EXPECT_FALSE(r->views[0].foundLeft);
  EXPECT_TRUE(r->views[0].foundRight);
  EXPECT_EQ(r->views[0].rejected, "board not found in the left image");
  EXPECT_EQ(r->views[1].rejected, "board not found in the left and right images");
  EXPECT_EQ(r->views[0].rms, -1);
  EXPECT_EQ(r->views[0].epipolarMean, -1);
}

TEST_F(OpencvDocPairs, RefusesTooFewViewsNamingTheFilesWithoutTheBoard) {
  std::vector<StereoViewInput> views(set_->views.begin(), set_->views.begin() + 5);
  views[2].cornersRight.clear();
  auto r = calibrateStereo(views, set_->imageSize, kSpec, {});
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::kInvalidArgument);
  EXPECT_NE(r.error().message.find("too few valid views: 4 of 5"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("right03.jpg"), std::string::npos) << r.error().message;
}

TEST_F(OpencvDocPairs, OneCameraAloneAgreesWithTheShippedIntrinsics) {
  std::vector<std::string> files;
  std::vector<std::vector<cv::Point2f>> corners;
  for (const auto& v : set_->views) {
    files.push_back(v.left);
    corners.push_back(v.cornersLeft);
  }
  corners[3].clear();
  auto r = calibrateCameraViews(files, corners, set_->imageSize, kSpec, {});
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_LE(r->intrinsics.rms, 0.5);
  EXPECT_NEAR(r->intrinsics.K.at<double>(0, 0), 535.9, 0.02 * 535.9);
  EXPECT_NEAR(r->intrinsics.K.at<double>(0, 2), 342.3, 5.0);
  EXPECT_NEAR(r->intrinsics.K.at<double>(1, 2), 235.6, 5.0);
  EXPECT_EQ(r->views[3].rejected, "board not found");
  // left02.jpg is the view OpenCV's own calibration shows at 1.18 px, five times the others.
  EXPECT_FALSE(r->views[1].used);
  EXPECT_NE(r->views[1].rejected.find("outlier"), std::string::npos);

  const auto p = std::filesystem::temp_directory_path() / ("pv_intr_" + std::to_string(::getpid()) + ".yaml");
  ASSERT_TRUE(saveIntrinsics(p, r->intrinsics));
  auto back = loadIntrinsics(p);
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_LT(cv::norm(back->K, r->intrinsics.K), 1e-9);
  EXPECT_LT(cv::norm(back->D, r->intrinsics.D), 1e-12);
  EXPECT_EQ(back->imageSize, set_->imageSize);
  std::filesystem::remove(p);
}

TEST(Intrinsics, ReadsTheLeftCameraOfAStereoFileAndNamesMissingEntries) {
  StereoCalibration c;
  c.imageSize = {800, 600};
  c.K1 = cv::Matx33d(700, 0, 400, 0, 700, 300, 0, 0, 1);
  c.T = cv::Vec3d(-50, 0, 0);
  const auto p = std::filesystem::temp_directory_path() / ("pv_intr_st_" + std::to_string(::getpid()) + ".yaml");
  ASSERT_TRUE(saveCalibration(p, c));
  auto r = loadIntrinsics(p);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->K.at<double>(0, 0), 700);
  EXPECT_EQ(r->imageSize, cv::Size(800, 600));
  cv::FileStorage fs(p.string(), cv::FileStorage::WRITE);
  fs << "image_width" << 800 << "image_height" << 600;
  fs.release();
  r = loadIntrinsics(p);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("missing 'K'"), std::string::npos) << r.error().message;
  std::filesystem::remove(p);
}

TEST(ViewRejection, DropsTheWorstOutlierOnlyWhenItStandsOut) {
  std::string why;
  EXPECT_EQ(worstOutlierView({0.20, 0.21, 0.19, 0.22, 1.2, 0.5}, {}, why), 4);
  EXPECT_NE(why.find("1.200 px"), std::string::npos) << why;
  // A tight set keeps its views: the MAD alone would call 0.23 an outlier of 0.2 +- 0.001.
  EXPECT_EQ(worstOutlierView({0.200, 0.201, 0.199, 0.200, 0.23}, {}, why), -1);
  // Uniformly bad views all exceed the absolute limit: the worst goes first.
  EXPECT_EQ(worstOutlierView({1.5, 1.6, 1.55, 1.52}, {}, why), 1);
  ViewRejection loose;
  loose.maxViewRms = 10;
  EXPECT_EQ(worstOutlierView({1.5, 1.6, 1.55, 1.52}, loose, why), -1);
}

TEST(Chessboard, NotFoundInAnImageWithoutBoard) {
  cv::Mat blank(480, 640, CV_8UC1, cv::Scalar(128));
  cv::randn(blank, 128, 20);
  std::vector<cv::Point2f> corners{{1, 1}};
  EXPECT_FALSE(detectChessboard(blank, kBoard, corners));
  EXPECT_TRUE(corners.empty());
}

TEST(Chessboard, AlignCornerOrderReversesAnOpposedBoard) {
  const std::vector<cv::Point2f> ref{{0, 0}, {10, 0}, {20, 1}};
  std::vector<cv::Point2f> same{{2, 0}, {12, 0}, {22, 1}};
  std::vector<cv::Point2f> opposed{{22, 1}, {12, 0}, {2, 0}};
  EXPECT_FALSE(alignCornerOrder(ref, same));
  EXPECT_TRUE(alignCornerOrder(ref, opposed));
  EXPECT_EQ(opposed, same);
}

TEST(Chessboard, ObjectPointsFollowTheSquareSize) {
  const auto pts = chessboardObjectPoints({{3, 2}, 30.0});
  ASSERT_EQ(pts.size(), 6u);
  EXPECT_EQ(pts[1], cv::Point3f(30, 0, 0));
  EXPECT_EQ(pts[5], cv::Point3f(60, 30, 0));
}

}  // namespace pv
