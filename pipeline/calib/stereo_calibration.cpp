#include "pipeline/calib/stereo_calibration.h"

#include <algorithm>
#include <cmath>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "pipeline/calib/epipolar.h"
#include "pipeline/calib/view_rejection.h"

namespace pv {
namespace {

const cv::TermCriteria kCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-9);

struct Pass {
  StereoCalibration calib;
  double rms = 0, rmsLeft = 0, rmsRight = 0;
  std::vector<double> perLeft, perRight, perStereo;  // indexed like `active`
};

int distortionFlags(const StereoCalibOptions& o) {
  int flags = 0;
  if (o.rationalModel) flags |= cv::CALIB_RATIONAL_MODEL;
  if (o.fixK3) flags |= cv::CALIB_FIX_K3;
  return flags;
}

// One calibration over the active views: each camera alone, then both jointly starting
// from those intrinsics (the joint refinement lowers the error of the pair as a whole).
Pass runPass(const std::vector<StereoViewInput>& views, const std::vector<size_t>& active, cv::Size size,
             const std::vector<cv::Point3f>& board, const StereoCalibOptions& options) {
  std::vector<std::vector<cv::Point3f>> obj(active.size(), board);
  std::vector<std::vector<cv::Point2f>> left, right;
  for (size_t i : active) {
    left.push_back(views[i].cornersLeft);
    right.push_back(views[i].cornersRight);
  }
  const int flags = distortionFlags(options);
  cv::Mat K1, D1, K2, D2, rvecs, tvecs, perL, perR, perS, R, T, E, F;
  Pass p;
  p.rmsLeft =
      cv::calibrateCamera(obj, left, size, K1, D1, rvecs, tvecs, cv::noArray(), cv::noArray(), perL, flags, kCriteria);
  p.rmsRight =
      cv::calibrateCamera(obj, right, size, K2, D2, rvecs, tvecs, cv::noArray(), cv::noArray(), perR, flags, kCriteria);
  p.rms = cv::stereoCalibrate(obj, left, right, K1, D1, K2, D2, size, R, T, E, F, perS,
                              flags | cv::CALIB_USE_INTRINSIC_GUESS, kCriteria);
  for (size_t k = 0; k < active.size(); ++k) {
    const int r = static_cast<int>(k);
    p.perLeft.push_back(perL.at<double>(r));
    p.perRight.push_back(perR.at<double>(r));
    const double a = perS.at<double>(r, 0), b = perS.at<double>(r, 1);
    p.perStereo.push_back(std::sqrt((a * a + b * b) / 2.0));
  }
  StereoCalibration& c = p.calib;
  c.imageSize = size;
  c.K1 = cv::Matx33d(K1);
  c.K2 = cv::Matx33d(K2);
  c.D1 = D1.reshape(1, 1).clone();
  c.D2 = D2.reshape(1, 1).clone();
  c.R = cv::Matx33d(R);
  c.T = cv::Vec3d(T.at<double>(0), T.at<double>(1), T.at<double>(2));
  return p;
}

std::string listNotFound(const std::vector<StereoViewReport>& reports) {
  std::string s;
  for (const auto& r : reports) {
    if (!r.foundLeft) s += (s.empty() ? "" : ", ") + r.left;
    if (!r.foundRight) s += (s.empty() ? "" : ", ") + r.right;
  }
  return s;
}

// Per-view and overall |y_left - y_right| after rectification with the final calibration;
// rejected views are measured too (it shows why they were rejected) but not counted.
void measureEpipolar(const std::vector<StereoViewInput>& views, StereoCalibResult& result) {
  const PointRectification rect = computePointRectification(result.calib);
  std::vector<cv::Point2f> allL, allR, rl, rr;
  for (size_t i = 0; i < views.size(); ++i) {
    if (views[i].cornersLeft.empty() || views[i].cornersRight.empty()) continue;
    rectifyPoints(result.calib, rect, false, views[i].cornersLeft, rl);
    rectifyPoints(result.calib, rect, true, views[i].cornersRight, rr);
    const RowDisparity view = rowDisparity(rl, rr);
    result.views[i].epipolarMean = view.mean;
    result.views[i].epipolarMax = view.max;
    if (!result.views[i].used) continue;
    allL.insert(allL.end(), rl.begin(), rl.end());
    allR.insert(allR.end(), rr.begin(), rr.end());
  }
  const RowDisparity rd = rowDisparity(allL, allR);
  result.epipolarMean = rd.mean;
  result.epipolarMax = rd.max;
}

}  // namespace

bool detectChessboard(const cv::Mat& gray, cv::Size inner, std::vector<cv::Point2f>& corners) {
  corners.clear();
  // FAST_CHECK: without it the classic detector spends seconds on an image without a board.
  const int flags = cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK;
  if (cv::findChessboardCorners(gray, inner, corners, flags)) {
    cv::cornerSubPix(gray, corners, cv::Size(11, 11), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 50, 0.001));
    return true;
  }
  corners.clear();
  // The sector-based detector copes with blur and strong perspective where the classic one
  // gives up; its corners are already sub-pixel. The quick pass first: ACCURACY triples the
  // time spent on an image without a board (EXHAUSTIVE would cost seconds).
  if (cv::findChessboardCornersSB(gray, inner, corners, 0)) {
    std::vector<cv::Point2f> refined;
    if (cv::findChessboardCornersSB(gray, inner, refined, cv::CALIB_CB_ACCURACY) && refined.size() == corners.size())
      corners.swap(refined);
    return true;
  }
  corners.clear();
  return false;
}

bool alignCornerOrder(const std::vector<cv::Point2f>& reference, std::vector<cv::Point2f>& other) {
  if (reference.size() < 2 || other.size() != reference.size()) return false;
  const cv::Point2f a = reference.back() - reference.front(), b = other.back() - other.front();
  if (a.dot(b) >= 0) return false;
  std::reverse(other.begin(), other.end());
  return true;
}

std::vector<cv::Point3f> chessboardObjectPoints(const ChessboardSpec& board) {
  std::vector<cv::Point3f> pts;
  for (int r = 0; r < board.inner.height; ++r)
    for (int c = 0; c < board.inner.width; ++c)
      pts.emplace_back(static_cast<float>(c * board.squareMm), static_cast<float>(r * board.squareMm), 0.0f);
  return pts;
}

Expected<StereoCalibResult> calibrateStereo(const std::vector<StereoViewInput>& views, cv::Size imageSize,
                                            const ChessboardSpec& board, const StereoCalibOptions& options) {
  if (board.inner.width < 2 || board.inner.height < 2 || !(board.squareMm > 0))
    return fail(Errc::kInvalidArgument, "the board needs at least 2x2 inner corners and a positive square size");
  const size_t corners = static_cast<size_t>(board.inner.area());
  StereoCalibResult result;
  std::vector<size_t> active;
  for (size_t i = 0; i < views.size(); ++i) {
    const StereoViewInput& v = views[i];
    StereoViewReport r;
    r.left = v.left;
    r.right = v.right;
    r.foundLeft = !v.cornersLeft.empty();
    r.foundRight = !v.cornersRight.empty();
    for (const auto* c : {&v.cornersLeft, &v.cornersRight})
      if (!c->empty() && c->size() != corners)
        return fail(Errc::kInvalidArgument, "view " + v.left + ": " + std::to_string(c->size()) +
                                                " corners, the board has " + std::to_string(corners));
    if (!r.foundLeft || !r.foundRight)
      r.rejected = std::string("board not found in the ") + (!r.foundLeft && !r.foundRight ? "left and right images"
                                                             : !r.foundLeft                ? "left image"
                                                                                           : "right image");
    else
      active.push_back(i);
    result.views.push_back(r);
  }
  const size_t minViews = static_cast<size_t>(std::max(options.minViews, 3));
  if (active.size() < minViews) {
    std::string msg = "too few valid views: " + std::to_string(active.size()) + " of " + std::to_string(views.size()) +
                      " pairs show the whole board in both images (at least " + std::to_string(minViews) + " needed)";
    if (const std::string nf = listNotFound(result.views); !nf.empty()) msg += "; board not found in " + nf;
    return fail(Errc::kInvalidArgument, msg);
  }
  const std::vector<cv::Point3f> object = chessboardObjectPoints(board);
  Pass pass;
  try {
    for (;;) {
      pass = runPass(views, active, imageSize, object, options);
      for (size_t k = 0; k < active.size(); ++k) {
        StereoViewReport& r = result.views[active[k]];
        r.rmsLeft = pass.perLeft[k];
        r.rmsRight = pass.perRight[k];
        r.rms = pass.perStereo[k];
      }
      if (active.size() <= minViews) break;
      if (!dropWorstView(pass.perStereo, options.rejection, active, result.views)) break;
    }
  } catch (const cv::Exception& e) {
    return fail(Errc::kCalibration, std::string("OpenCV calibration failed: ") + e.what());
  }
  for (size_t i : active) result.views[i].used = true;
  result.calib = pass.calib;
  if (auto ok = result.calib.validate(); !ok)
    return fail(Errc::kCalibration, "the calibration is not plausible: " + ok.error().message);
  result.rms = pass.rms;
  result.rmsLeft = pass.rmsLeft;
  result.rmsRight = pass.rmsRight;
  result.usedViews = static_cast<int>(active.size());

  measureEpipolar(views, result);
  return result;
}

}  // namespace pv
