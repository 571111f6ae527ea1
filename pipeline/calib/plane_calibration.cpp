#include "pipeline/calib/plane_calibration.h"

#include <cmath>
#include <string>

#include "common/angles.h"
#include "common/files.h"

namespace pv {
namespace {

constexpr const char* kKind = "pickvision plane calibration";
constexpr int kVersion = 1;

double directionDeg(const cv::Matx23d& xy, double angleDeg) {
  const double a = deg2rad(angleDeg);
  // Image v grows downwards, so counter-clockwise on screen is -v.
  const double du = std::cos(a), dv = -std::sin(a);
  const double dx = xy(0, 0) * du + xy(0, 1) * dv;
  const double dy = xy(1, 0) * du + xy(1, 1) * dv;
  return rad2deg(std::atan2(dy, dx));
}

bool validDistortionCount(int n) { return n == 4 || n == 5 || n == 8 || n == 12 || n == 14; }

}  // namespace

Expected<void> PlaneCalibration::validate() const {
  auto bad = [](const std::string& what) { return fail(Errc::kCalibration, what); };
  if (!cv::checkRange(cv::Mat(xy))) return bad("xy holds a non-finite value");
  const double det = xy(0, 0) * xy(1, 1) - xy(0, 1) * xy(1, 0);
  const double scale = std::abs(xy(0, 0)) + std::abs(xy(0, 1)) + std::abs(xy(1, 0)) + std::abs(xy(1, 1));
  if (!(std::abs(det) > 1e-12 * scale * scale) || scale == 0) return bad("xy linear part is singular");
  if (theta && !cv::checkRange(cv::Mat(*theta))) return bad("theta holds a non-finite value");
  if (!std::isfinite(rmseMm) || !std::isfinite(rmseDeg)) return bad("rmse_mm/rmse_deg must be finite");
  if (pairs < 0) return bad("pairs must not be negative");
  const bool anyIntrinsics = !K.empty() || !D.empty() || imageSize.width != 0 || imageSize.height != 0;
  if (anyIntrinsics) {
    if (imageSize.width <= 0 || imageSize.height <= 0) return bad("image_width/image_height must be positive");
    if (K.rows != 3 || K.cols != 3 || K.type() != CV_64F) return bad("K must be a 3x3 double matrix");
    if (!cv::checkRange(K) || K.at<double>(0, 0) <= 0 || K.at<double>(1, 1) <= 0)
      return bad("K must be finite with positive focal lengths");
    if (D.type() != CV_64F || (D.rows != 1 && D.cols != 1) || !validDistortionCount(static_cast<int>(D.total())))
      return bad("D must hold 4, 5, 8, 12 or 14 coefficients");
    if (!cv::checkRange(D)) return bad("D holds a non-finite value");
  }
  return {};
}

PlanePose imageToRobot(const PlaneCalibration& c, double u, double v, double angleDeg) {
  PlanePose p;
  p.x = c.xy(0, 0) * u + c.xy(0, 1) * v + c.xy(0, 2);
  p.y = c.xy(1, 0) * u + c.xy(1, 1) * v + c.xy(1, 2);
  const double base = directionDeg(c.xy, 0.0);
  const double theta0 = c.theta ? (*c.theta)[0] * u + (*c.theta)[1] * v + (*c.theta)[2] : base;
  p.rz = wrapAngleDeg(theta0 + wrapAngleDeg(directionDeg(c.xy, angleDeg) - base));
  return p;
}

Expected<PlaneCalibration> loadPlaneCalibration(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return fail(Errc::kNotFound, "plane calibration file not found: " + name);
  auto bad = [&](const std::string& what) { return fail(Errc::kCalibration, name + ": " + what); };
  PlaneCalibration c;
  try {
    cv::FileStorage fs;
    if (!fs.open(name, cv::FileStorage::READ)) return bad("cannot parse as OpenCV FileStorage YAML");
    const cv::FileNode kind = fs["kind"];
    if (!kind.isString() || static_cast<std::string>(kind) != kKind)
      return bad(std::string("'kind' must be \"") + kKind + "\"");
    const cv::FileNode version = fs["version"];
    if (!version.isInt() || static_cast<int>(version) != kVersion) return bad("'version' must be 1");
    auto mat = [&](const char* key, cv::Mat& out) -> bool {
      const cv::FileNode n = fs[key];
      if (n.empty() || n.isNone()) return false;
      n >> out;
      if (!out.empty()) out.convertTo(out, CV_64F);
      return true;
    };
    cv::Mat xy, theta;
    if (!mat("xy", xy)) return bad("missing 'xy'");
    if (xy.rows != 2 || xy.cols != 3) return bad("'xy' must be a 2x3 matrix");
    c.xy = cv::Matx23d(xy);
    if (mat("theta", theta)) {
      if (theta.total() != 3) return bad("'theta' must be a 1x3 matrix");
      c.theta = cv::Vec3d(theta.at<double>(0), theta.at<double>(1), theta.at<double>(2));
    }
    auto real = [&](const char* key, double& out) -> bool {
      const cv::FileNode n = fs[key];
      if (n.empty() || n.isNone()) return true;  // informational, optional
      if (!n.isReal() && !n.isInt()) return false;
      out = static_cast<double>(n);
      return true;
    };
    if (!real("rmse_mm", c.rmseMm)) return bad("'rmse_mm' must be a number");
    if (!real("rmse_deg", c.rmseDeg)) return bad("'rmse_deg' must be a number");
    if (const cv::FileNode n = fs["pairs"]; !n.empty() && !n.isNone()) {
      if (!n.isInt()) return bad("'pairs' must be an integer");
      c.pairs = static_cast<int>(n);
    }
    const cv::FileNode w = fs["image_width"], h = fs["image_height"];
    if (!w.empty() || !h.empty()) {
      if (!w.isInt() || !h.isInt()) return bad("image_width/image_height must both be integers");
      c.imageSize = cv::Size(static_cast<int>(w), static_cast<int>(h));
      if (!mat("K", c.K)) return bad("missing 'K' (image_width is given)");
      if (!mat("D", c.D)) return bad("missing 'D' (image_width is given)");
      c.D = c.D.reshape(1, 1).clone();
    }
  } catch (const cv::Exception& e) {
    return bad(e.what());
  }
  if (auto ok = c.validate(); !ok) return bad(ok.error().message);
  return c;
}

Expected<void> savePlaneCalibration(const std::filesystem::path& path, const PlaneCalibration& c) {
  if (auto ok = c.validate(); !ok) return fail(Errc::kCalibration, path.string() + ": " + ok.error().message);
  cv::FileStorage fs(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  fs << "kind" << kKind << "version" << kVersion;
  fs << "xy" << cv::Mat(c.xy);
  if (c.theta) fs << "theta" << cv::Mat(cv::Matx13d((*c.theta)[0], (*c.theta)[1], (*c.theta)[2]));
  fs << "rmse_mm" << c.rmseMm << "rmse_deg" << c.rmseDeg << "pairs" << c.pairs;
  if (!c.K.empty()) {
    fs << "image_width" << c.imageSize.width << "image_height" << c.imageSize.height;
    fs << "K" << c.K << "D" << c.D.reshape(1, 1);
  }
  return writeFileAtomic(path, fs.releaseAndGetString());
}

}  // namespace pv
