#include "pipeline/calib/camera_calibration.h"

#include <opencv2/calib3d.hpp>

#include "common/files.h"
#include "pipeline/calib/view_rejection.h"

namespace pv {

Expected<CameraCalibResult> calibrateCameraViews(const std::vector<std::string>& files,
                                                 const std::vector<std::vector<cv::Point2f>>& corners,
                                                 cv::Size imageSize, const ChessboardSpec& board,
                                                 const StereoCalibOptions& options) {
  if (board.inner.width < 2 || board.inner.height < 2 || !(board.squareMm > 0))
    return fail(Errc::kInvalidArgument, "the board needs at least 2x2 inner corners and a positive square size");
  CameraCalibResult result;
  std::vector<size_t> active;
  std::string notFound;
  for (size_t i = 0; i < files.size(); ++i) {
    CameraViewReport r;
    r.file = files[i];
    r.found = i < corners.size() && !corners[i].empty();
    if (r.found && corners[i].size() != static_cast<size_t>(board.inner.area()))
      return fail(Errc::kInvalidArgument, files[i] + ": " + std::to_string(corners[i].size()) +
                                              " corners, the board has " + std::to_string(board.inner.area()));
    if (r.found) {
      active.push_back(i);
    } else {
      r.rejected = "board not found";
      notFound += (notFound.empty() ? "" : ", ") + files[i];
    }
    result.views.push_back(r);
  }
  const size_t minViews = static_cast<size_t>(std::max(options.minViews, 3));
  if (active.size() < minViews)
    return fail(Errc::kInvalidArgument, "too few valid views: the board is found in " + std::to_string(active.size()) +
                                            " of " + std::to_string(files.size()) + " images (at least " +
                                            std::to_string(minViews) + " needed)" +
                                            (notFound.empty() ? "" : "; board not found in " + notFound));
  const std::vector<cv::Point3f> object = chessboardObjectPoints(board);
  int flags = 0;
  if (options.rationalModel) flags |= cv::CALIB_RATIONAL_MODEL;
  if (options.fixK3) flags |= cv::CALIB_FIX_K3;
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-9);
  try {
    for (;;) {
      std::vector<std::vector<cv::Point3f>> obj(active.size(), object);
      std::vector<std::vector<cv::Point2f>> img;
      for (size_t i : active) img.push_back(corners[i]);
      cv::Mat K, D, rvecs, tvecs, perView;
      const double rms = cv::calibrateCamera(obj, img, imageSize, K, D, rvecs, tvecs, cv::noArray(), cv::noArray(),
                                             perView, flags, criteria);
      std::vector<double> scores;
      for (size_t k = 0; k < active.size(); ++k) {
        scores.push_back(perView.at<double>(static_cast<int>(k)));
        result.views[active[k]].rms = scores.back();
      }
      result.intrinsics = {imageSize, K, D.reshape(1, 1).clone(), rms};
      if (active.size() <= minViews) break;
      if (!dropWorstView(scores, options.rejection, active, result.views)) break;
    }
  } catch (const cv::Exception& e) {
    return fail(Errc::kCalibration, std::string("OpenCV calibration failed: ") + e.what());
  }
  for (size_t i : active) result.views[i].used = true;
  result.usedViews = static_cast<int>(active.size());
  return result;
}

Expected<CameraIntrinsics> loadIntrinsics(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return fail(Errc::kNotFound, "intrinsics file not found: " + name);
  auto bad = [&](const std::string& what) { return fail(Errc::kCalibration, name + ": " + what); };
  CameraIntrinsics c;
  try {
    cv::FileStorage fs;
    if (!fs.open(name, cv::FileStorage::READ)) return bad("cannot parse as OpenCV FileStorage YAML");
    const bool stereo = fs["K"].empty() && !fs["K1"].empty();
    const char* kKey = stereo ? "K1" : "K";
    const char* dKey = stereo ? "D1" : "D";
    fs[kKey] >> c.K;
    fs[dKey] >> c.D;
    if (c.K.empty()) return bad("missing 'K' (or 'K1' of a stereo calibration)");
    if (c.D.empty()) return bad(std::string("missing '") + dKey + "'");
    c.K.convertTo(c.K, CV_64F);
    c.D.convertTo(c.D, CV_64F);
    c.D = c.D.reshape(1, 1).clone();
    const cv::FileNode w = fs["image_width"], h = fs["image_height"];
    if (!w.isInt() || !h.isInt()) return bad("image_width/image_height must be integers");
    c.imageSize = {static_cast<int>(w), static_cast<int>(h)};
    if (const cv::FileNode r = fs["rms_px"]; r.isReal()) c.rms = static_cast<double>(r);
  } catch (const cv::Exception& e) {
    return bad(e.what());
  }
  const int n = static_cast<int>(c.D.total());
  if (c.K.rows != 3 || c.K.cols != 3 || !cv::checkRange(c.K) || c.K.at<double>(0, 0) <= 0 || c.K.at<double>(1, 1) <= 0)
    return bad("K must be a finite 3x3 matrix with positive focal lengths");
  if ((n != 4 && n != 5 && n != 8 && n != 12 && n != 14) || !cv::checkRange(c.D))
    return bad("D must hold 4, 5, 8, 12 or 14 finite coefficients");
  if (c.imageSize.width <= 0 || c.imageSize.height <= 0) return bad("image_width/image_height must be positive");
  return c;
}

Expected<void> saveIntrinsics(const std::filesystem::path& path, const CameraIntrinsics& c) {
  if (c.K.rows != 3 || c.K.cols != 3 || c.D.empty() || c.imageSize.width <= 0 || c.imageSize.height <= 0)
    return fail(Errc::kInvalidArgument, path.string() + ": incomplete intrinsics");
  cv::FileStorage fs(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  fs << "image_width" << c.imageSize.width << "image_height" << c.imageSize.height;
  fs << "K" << c.K << "D" << c.D.reshape(1, 1) << "rms_px" << c.rms;
  return writeFileAtomic(path, fs.releaseAndGetString());
}

}  // namespace pv
