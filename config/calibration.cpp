#include "config/calibration.h"

#include <cmath>

#include "common/files.h"

namespace pv {
namespace {

bool finite(const cv::Mat& m) { return cv::checkRange(m); }

}  // namespace

Expected<void> StereoCalibration::validate() const {
  auto bad = [](const std::string& what) { return fail(Errc::kCalibration, what); };
  if (imageSize.width <= 0 || imageSize.height <= 0) return bad("image_width/image_height must be positive");
  for (const auto* K : {&K1, &K2}) {
    const char* name = K == &K1 ? "K1" : "K2";
    if (!finite(cv::Mat(*K))) return bad(std::string(name) + " holds a non-finite value");
    if ((*K)(0, 0) <= 0 || (*K)(1, 1) <= 0) return bad(std::string(name) + " must have positive focal lengths");
    if ((*K)(2, 2) != 1.0) return bad(std::string(name) + "(2,2) must be 1");
  }
  for (const auto* D : {&D1, &D2}) {
    const char* name = D == &D1 ? "D1" : "D2";
    const int n = static_cast<int>(D->total());
    if (n != 4 && n != 5 && n != 8 && n != 12 && n != 14)
      return bad(std::string(name) + " must hold 4, 5, 8, 12 or 14 coefficients");
    if (!finite(*D)) return bad(std::string(name) + " holds a non-finite value");
  }
  const cv::Matx33d should = R * R.t();
  if (cv::norm(cv::Mat(should - cv::Matx33d::eye())) > 1e-6 || cv::determinant(R) < 0)
    return bad("R is not a rotation matrix");
  if (cv::norm(T) < 1e-6) return bad("T (baseline) must not be zero");
  const cv::Matx44d& H = cameraToRobot;
  cv::Matx33d Rc(H(0, 0), H(0, 1), H(0, 2), H(1, 0), H(1, 1), H(1, 2), H(2, 0), H(2, 1), H(2, 2));
  if (cv::norm(cv::Mat(Rc * Rc.t() - cv::Matx33d::eye())) > 1e-5 || std::abs(cv::determinant(Rc) - 1) > 1e-5)
    return bad("camera_to_robot rotation part is not a rotation matrix");
  if (H(3, 0) != 0 || H(3, 1) != 0 || H(3, 2) != 0 || H(3, 3) != 1)
    return bad("camera_to_robot last row must be 0 0 0 1");
  return {};
}

Expected<StereoCalibration> loadCalibration(const std::filesystem::path& path) {
  const std::string name = path.string();
  if (name.empty())  // a cell of sort2d jobs only may leave `calibration` out
    return fail(Errc::kCalibration, "no calibration file: the cell config has no 'calibration' (a depalletize job "
                                    "needs the stereo calibration)");
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return fail(Errc::kCalibration, "calibration file not found: " + name);
  cv::FileStorage fs;
  try {
    if (!fs.open(name, cv::FileStorage::READ)) return fail(Errc::kCalibration, "cannot parse calibration file " + name);
  } catch (const cv::Exception& e) {
    return fail(Errc::kCalibration, "cannot parse calibration file " + name + ": " + e.what());
  }
  StereoCalibration c;
  auto need = [&](const char* key) -> Expected<cv::FileNode> {
    cv::FileNode n = fs[key];
    if (n.empty() || n.isNone()) return fail(Errc::kCalibration, name + ": missing '" + key + "'");
    return n;
  };
  auto mat = [&](const char* key, int rows, int cols) -> Expected<cv::Mat> {
    auto n = need(key);
    if (!n) return std::unexpected(n.error());
    cv::Mat m;
    try {
      *n >> m;
    } catch (const cv::Exception&) {
      return fail(Errc::kCalibration, name + ": '" + key + "' is not a matrix");
    }
    if (m.empty()) return fail(Errc::kCalibration, name + ": '" + key + "' is not a matrix");
    m.convertTo(m, CV_64F);
    if (rows > 0 && (m.rows != rows || m.cols != cols))
      return fail(Errc::kCalibration, name + ": '" + key + "' must be " + std::to_string(rows) + "x" +
                                          std::to_string(cols) + ", is " + std::to_string(m.rows) + "x" +
                                          std::to_string(m.cols));
    return m;
  };
  try {
    auto w = need("image_width");
    if (!w) return std::unexpected(w.error());
    auto h = need("image_height");
    if (!h) return std::unexpected(h.error());
    if (!w->isInt() || !h->isInt()) return fail(Errc::kCalibration, name + ": image_width/image_height must be integers");
    c.imageSize = cv::Size(static_cast<int>(*w), static_cast<int>(*h));
    auto K1 = mat("K1", 3, 3), K2 = mat("K2", 3, 3), R = mat("R", 3, 3), H = mat("camera_to_robot", 4, 4);
    auto D1 = mat("D1", 0, 0), D2 = mat("D2", 0, 0), T = mat("T", 0, 0);
    for (auto* e : {&K1, &K2, &R, &H, &D1, &D2, &T})
      if (!*e) return std::unexpected(e->error());
    if (T->total() != 3) return fail(Errc::kCalibration, name + ": 'T' must hold 3 values");
    c.K1 = cv::Matx33d(*K1);
    c.K2 = cv::Matx33d(*K2);
    c.R = cv::Matx33d(*R);
    c.cameraToRobot = cv::Matx44d(*H);
    c.D1 = D1->reshape(1, 1).clone();
    c.D2 = D2->reshape(1, 1).clone();
    c.T = cv::Vec3d(T->at<double>(0), T->at<double>(1), T->at<double>(2));
  } catch (const cv::Exception& e) {
    return fail(Errc::kCalibration, name + ": " + e.what());
  }
  if (auto ok = c.validate(); !ok) return fail(Errc::kCalibration, name + ": " + ok.error().message);
  return c;
}

Expected<void> saveCalibration(const std::filesystem::path& path, const StereoCalibration& c) {
  if (auto ok = c.validate(); !ok) return ok;
  cv::FileStorage fs(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  fs << "image_width" << c.imageSize.width << "image_height" << c.imageSize.height;
  fs << "K1" << cv::Mat(c.K1) << "D1" << c.D1 << "K2" << cv::Mat(c.K2) << "D2" << c.D2;
  fs << "R" << cv::Mat(c.R) << "T" << cv::Mat(c.T) << "camera_to_robot" << cv::Mat(c.cameraToRobot);
  return writeFileAtomic(path, fs.releaseAndGetString());
}

}  // namespace pv
