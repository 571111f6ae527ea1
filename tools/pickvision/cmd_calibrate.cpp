// pickvision calibrate stereo | robot: the cell set-up tools (docs/calibration.md).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "config/calibration.h"
#include "pipeline/calib/affine_fit.h"
#include "pipeline/calib/camera_calibration.h"
#include "pipeline/calib/pair_table.h"
#include "pipeline/calib/plane_calibration.h"
#include "pipeline/calib/rigid_fit.h"
#include "pipeline/calib/stereo_calibration.h"
#include "pipeline/calib/stereo_views.h"
#include "tools/pickvision/commands.h"

namespace pv::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kExitFailure = 1;
constexpr int kExitBadInput = 2;

// File names and messages may hold bytes that are not UTF-8; they are replaced, not fatal.
std::string dumpJson(const json& j, int indent) { return j.dump(indent, ' ', false, json::error_handler_t::replace); }

// Reports an error on stderr (and as JSON on stdout with --json); returns the exit code.
int report(bool asJson, const std::string& message, int code) {
  std::fprintf(stderr, "pickvision calibrate: %s\n", message.c_str());
  if (asJson) std::printf("%s\n", dumpJson(json{{"ok", false}, {"error", message}}, -1).c_str());
  return code;
}

int exitCodeOf(const Error& e) {
  return e.code == Errc::kInvalidArgument || e.code == Errc::kNotFound || e.code == Errc::kParse ? kExitBadInput
                                                                                                 : kExitFailure;
}

json matrixJson(const cv::Matx44d& m) {
  json rows = json::array();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return rows;
}

void printMatrix(const char* name, const cv::Matx44d& m) {
  std::printf("%s:\n", name);
  for (int r = 0; r < 4; ++r) std::printf("  [%12.6f %12.6f %12.6f %12.4f]\n", m(r, 0), m(r, 1), m(r, 2), m(r, 3));
}

// A camera_to_robot entry from any OpenCV FileStorage file (a calibration file or not).
Expected<cv::Matx44d> readCameraToRobot(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return fail(Errc::kNotFound, "--camera-to-robot: file not found: " + path);
  try {
    cv::FileStorage f(path, cv::FileStorage::READ);
    cv::Mat m;
    if (f.isOpened()) f["camera_to_robot"] >> m;
    if (m.rows != 4 || m.cols != 4) return fail(Errc::kParse, path + ": no 4x4 'camera_to_robot' matrix");
    m.convertTo(m, CV_64F);
    // Checked here, before the stereo calibration runs, with the calibration file's own rule.
    StereoCalibration probe;
    probe.imageSize = {1, 1};
    probe.T = cv::Vec3d(1, 0, 0);
    probe.cameraToRobot = cv::Matx44d(m);
    if (auto ok = probe.validate(); !ok) return fail(Errc::kInvalidArgument, path + ": " + ok.error().message);
    return probe.cameraToRobot;
  } catch (const cv::Exception& e) {
    return fail(Errc::kParse, path + ": " + e.what());
  }
}

// ---------------------------------------------------------------- calibrate stereo

struct StereoArgs {
  std::string board, left, right, out, cameraToRobot;
  double square = 0;
  bool json = false;
  double maxRms = 0, maxEpipolar = 0;  // 0 = no check
  StereoCalibOptions options;
};

Expected<cv::Size> parseBoard(const std::string& text) {
  int cols = 0, rows = 0;
  char x = 0, extra = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &cols, &x, &rows, &extra) != 3 || (x != 'x' && x != 'X') || cols < 2 ||
      rows < 2)
    return fail(Errc::kInvalidArgument, "--board '" + text + "': expected COLSxROWS inner corners, e.g. 9x6");
  return cv::Size(cols, rows);
}

std::string pxText(double x) {
  if (x < 0) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", x);
  return b;
}

void printStereoText(const StereoCalibResult& r, const std::string& c2rSource, const std::string& out) {
  std::printf("%-4s %-20s %-20s %-5s %7s %7s %7s %7s %7s  %s\n", "view", "left", "right", "board", "rms_px", "left",
              "right", "epi", "epi_max", "status");
  int n = 0;
  for (const auto& v : r.views) {
    const std::string found = std::string(v.foundLeft ? "L" : "-") + (v.foundRight ? "R" : "-");
    std::printf("%-4d %-20s %-20s %-5s %7s %7s %7s %7s %7s  %s\n", ++n, fs::path(v.left).filename().c_str(),
                fs::path(v.right).filename().c_str(), found.c_str(), pxText(v.rms).c_str(), pxText(v.rmsLeft).c_str(),
                pxText(v.rmsRight).c_str(), pxText(v.epipolarMean).c_str(), pxText(v.epipolarMax).c_str(),
                (v.used ? std::string("used") : "rejected: " + v.rejected).c_str());
  }
  std::printf("views used: %d of %zu\n", r.usedViews, r.views.size());
  std::printf("RMS reprojection error: %.4f px (left camera alone %.4f px, right %.4f px)\n", r.rms, r.rmsLeft,
              r.rmsRight);
  std::printf("mean epipolar error after rectification: %.4f px (max %.4f px)\n", r.epipolarMean, r.epipolarMax);
  std::printf("baseline: %.3f (unit of --square)\n", cv::norm(r.calib.T));
  std::printf("camera_to_robot: %s\n", c2rSource.c_str());
  std::printf("wrote %s\n", out.c_str());
}

json stereoJson(const StereoCalibResult& r, const std::string& c2rSource, const std::string& out) {
  json views = json::array();
  for (const auto& v : r.views)
    views.push_back({{"left", v.left},
                     {"right", v.right},
                     {"found_left", v.foundLeft},
                     {"found_right", v.foundRight},
                     {"rms_px", v.rms < 0 ? json() : json(v.rms)},
                     {"rms_left_px", v.rmsLeft < 0 ? json() : json(v.rmsLeft)},
                     {"rms_right_px", v.rmsRight < 0 ? json() : json(v.rmsRight)},
                     {"epipolar_mean_px", v.epipolarMean < 0 ? json() : json(v.epipolarMean)},
                     {"epipolar_max_px", v.epipolarMax < 0 ? json() : json(v.epipolarMax)},
                     {"used", v.used},
                     {"rejected", v.used ? json() : json(v.rejected)}});
  return {{"ok", true},
          {"out", out},
          {"rms_px", r.rms},
          {"rms_left_px", r.rmsLeft},
          {"rms_right_px", r.rmsRight},
          {"epipolar_mean_px", r.epipolarMean},
          {"epipolar_max_px", r.epipolarMax},
          {"used_views", r.usedViews},
          {"image_width", r.calib.imageSize.width},
          {"image_height", r.calib.imageSize.height},
          {"baseline", cv::norm(r.calib.T)},
          {"camera_to_robot", c2rSource},
          {"views", views}};
}

int runStereo(const StereoArgs& a) {
  auto inner = parseBoard(a.board);
  if (!inner) return report(a.json, inner.error().message, kExitBadInput);
  if (!(a.square > 0) || !std::isfinite(a.square))
    return report(a.json, "--square must be a positive length in mm", kExitBadInput);
  // Resolve camera_to_robot first: a wrong --camera-to-robot should not cost a calibration.
  cv::Matx44d c2r = cv::Matx44d::eye();
  std::string c2rSource = "identity";
  if (!a.cameraToRobot.empty()) {
    auto m = readCameraToRobot(a.cameraToRobot);
    if (!m) return report(a.json, m.error().message, exitCodeOf(m.error()));
    c2r = *m;
    c2rSource = "from " + a.cameraToRobot;
  } else if (std::error_code ec; fs::exists(a.out, ec)) {
    // Re-calibrating the stereo pair keeps the robot calibration of an existing file.
    if (auto old = loadCalibration(a.out)) {
      c2r = old->cameraToRobot;
      c2rSource = "kept from the existing " + a.out;
    }
  }
  auto set = loadStereoViews(a.left, a.right, *inner);
  if (!set) return report(a.json, set.error().message, exitCodeOf(set.error()));
  auto result = calibrateStereo(set->views, set->imageSize, ChessboardSpec{*inner, a.square}, a.options);
  if (!result) return report(a.json, result.error().message, exitCodeOf(result.error()));
  result->calib.cameraToRobot = c2r;
  if (auto ok = saveCalibration(a.out, result->calib); !ok)
    return report(a.json, "cannot write " + a.out + ": " + ok.error().message, kExitFailure);
  if (a.json)
    std::printf("%s\n", dumpJson(stereoJson(*result, c2rSource, a.out), 2).c_str());
  else
    printStereoText(*result, c2rSource, a.out);
  int rc = 0;
  if (a.maxRms > 0 && result->rms > a.maxRms) {
    std::fprintf(stderr, "pickvision calibrate: RMS %.4f px exceeds --max-rms %.4f px\n", result->rms, a.maxRms);
    rc = kExitFailure;
  }
  if (a.maxEpipolar > 0 && result->epipolarMean > a.maxEpipolar) {
    std::fprintf(stderr, "pickvision calibrate: mean epipolar error %.4f px exceeds --max-epipolar %.4f px\n",
                 result->epipolarMean, a.maxEpipolar);
    rc = kExitFailure;
  }
  return rc;
}

// View rejection and distortion model, shared by `calibrate stereo` and `calibrate camera`.
void addViewOptions(CLI::App& cmd, StereoCalibOptions& options) {
  cmd.add_option("--min-views", options.minViews, "never reject below this many views")->capture_default_str();
  cmd.add_option("--max-view-rms", options.rejection.maxViewRms, "px: a view above this is rejected")
      ->capture_default_str();
  cmd.add_flag("--rational", options.rationalModel, "8-coefficient rational distortion model");
  cmd.add_flag("--fix-k3", options.fixK3, "keep the k3 distortion coefficient at 0");
}

void registerStereo(CLI::App& parent, int& rc) {
  auto a = std::make_shared<StereoArgs>();
  auto* cmd = parent.add_subcommand("stereo", "stereo calibration from chessboard image pairs");
  cmd->add_option("--board", a->board, "inner corners COLSxROWS, e.g. 9x6")->required();
  cmd->add_option("--square", a->square, "side of one square in mm (the unit of T)")->required();
  cmd->add_option("--left", a->left, "glob of the left images (quote it), paired in sorted order")->required();
  cmd->add_option("--right", a->right, "glob of the right images")->required();
  cmd->add_option("--out", a->out, "calibration file to write (DESIGN.md §4)")->required();
  cmd->add_option("--camera-to-robot", a->cameraToRobot,
                  "take camera_to_robot from this file (default: keep the one of an existing --out, else identity)");
  cmd->add_flag("--json", a->json, "machine-readable report on stdout");
  addViewOptions(*cmd, a->options);
  cmd->add_option("--max-rms", a->maxRms, "exit 1 when the RMS reprojection error is above this (px)");
  cmd->add_option("--max-epipolar", a->maxEpipolar, "exit 1 when the mean epipolar error is above this (px)");
  cmd->callback([a, &rc] { rc = runStereo(*a); });
}

// ---------------------------------------------------------------- calibrate camera

struct CameraArgs {
  std::string board, images, out;
  double square = 0;
  bool json = false;
  StereoCalibOptions options;
};

int runCamera(const CameraArgs& a) {
  auto inner = parseBoard(a.board);
  if (!inner) return report(a.json, inner.error().message, kExitBadInput);
  if (!(a.square > 0) || !std::isfinite(a.square))
    return report(a.json, "--square must be a positive length in mm", kExitBadInput);
  auto set = loadMonoViews(a.images, *inner);
  if (!set) return report(a.json, set.error().message, exitCodeOf(set.error()));
  auto r = calibrateCameraViews(set->files, set->corners, set->imageSize, ChessboardSpec{*inner, a.square}, a.options);
  if (!r) return report(a.json, r.error().message, exitCodeOf(r.error()));
  if (auto ok = saveIntrinsics(a.out, r->intrinsics); !ok)
    return report(a.json, "cannot write " + a.out + ": " + ok.error().message, kExitFailure);
  if (a.json) {
    json views = json::array();
    for (const auto& v : r->views)
      views.push_back({{"file", v.file},
                       {"found", v.found},
                       {"rms_px", v.rms < 0 ? json() : json(v.rms)},
                       {"used", v.used},
                       {"rejected", v.used ? json() : json(v.rejected)}});
    const json out{
        {"ok", true}, {"out", a.out}, {"rms_px", r->intrinsics.rms}, {"used_views", r->usedViews}, {"views", views}};
    std::printf("%s\n", dumpJson(out, 2).c_str());
    return 0;
  }
  std::printf("%-4s %-28s %-5s %7s  %s\n", "view", "file", "board", "rms_px", "status");
  int n = 0;
  for (const auto& v : r->views)
    std::printf("%-4d %-28s %-5s %7s  %s\n", ++n, fs::path(v.file).filename().c_str(), v.found ? "yes" : "no",
                pxText(v.rms).c_str(), (v.used ? std::string("used") : "rejected: " + v.rejected).c_str());
  std::printf("views used: %d of %zu\nRMS reprojection error: %.4f px\nwrote %s\n", r->usedViews, r->views.size(),
              r->intrinsics.rms, a.out.c_str());
  return 0;
}

void registerCamera(CLI::App& parent, int& rc) {
  auto a = std::make_shared<CameraArgs>();
  auto* cmd = parent.add_subcommand("camera", "intrinsics of one camera from chessboard images (the 2-D mode)");
  cmd->add_option("--board", a->board, "inner corners COLSxROWS, e.g. 9x6")->required();
  cmd->add_option("--square", a->square, "side of one square in mm")->required();
  cmd->add_option("--images", a->images, "glob of the images (quote it)")->required();
  cmd->add_option("--out", a->out, "intrinsics file to write (image_width, image_height, K, D)")->required();
  cmd->add_flag("--json", a->json, "machine-readable report on stdout");
  addViewOptions(*cmd, a->options);
  cmd->callback([a, &rc] { rc = runCamera(*a); });
}

// ---------------------------------------------------------------- calibrate robot

struct RobotArgs {
  std::string pairs, calib, out, intrinsics;
  bool plane = false;
  bool json = false;
};

int runRigid(const RobotArgs& a) {
  if (a.calib.empty()) return report(a.json, "--calib FILE is needed (the calibration file to update)", kExitBadInput);
  auto table = readPairTable(a.pairs, {"cam_x", "cam_y", "cam_z", "robot_x", "robot_y", "robot_z"}, {});
  if (!table) return report(a.json, table.error().message, exitCodeOf(table.error()));
  auto calib = loadCalibration(a.calib);
  if (!calib) return report(a.json, calib.error().message, kExitBadInput);
  std::vector<cv::Point3d> cam, robot;
  for (const auto& r : table->rows) {
    cam.emplace_back(r[0], r[1], r[2]);
    robot.emplace_back(r[3], r[4], r[5]);
  }
  auto T = fitRigid(cam, robot);
  if (!T) return report(a.json, a.pairs + ": " + T.error().message, kExitBadInput);
  std::vector<double> res(cam.size());
  const double rmse = rigidResiduals(*T, cam, robot, res);
  calib->cameraToRobot = *T;
  const std::string out = a.out.empty() ? a.calib : a.out;
  if (auto ok = saveCalibration(out, *calib); !ok)
    return report(a.json, "cannot write " + out + ": " + ok.error().message, kExitFailure);
  if (a.json) {
    json points = json::array();
    for (size_t i = 0; i < res.size(); ++i) points.push_back({{"line", table->lines[i]}, {"residual_mm", res[i]}});
    const json doc{{"ok", true},          {"mode", "rigid"}, {"out", out},
                   {"pairs", res.size()}, {"rmse_mm", rmse}, {"camera_to_robot", matrixJson(*T)},
                   {"points", points}};
    std::printf("%s\n", dumpJson(doc, 2).c_str());
    return 0;
  }
  std::printf("%-24s %12s\n", "pair", "residual_mm");
  for (size_t i = 0; i < res.size(); ++i)
    std::printf("%-24s %12.4f%s\n", table->where(i).c_str(), res[i],
                res[i] > 3 * rmse && res.size() > 3 ? "  <- check" : "");
  std::printf("pairs: %zu\nRMSE: %.4f mm\n", res.size(), rmse);
  printMatrix("camera_to_robot", *T);
  std::printf("wrote %s\n", out.c_str());
  return 0;
}

int runPlane(const RobotArgs& a) {
  if (a.out.empty()) return report(a.json, "--out FILE is needed (the plane calibration to write)", kExitBadInput);
  auto table = readPairTable(a.pairs, {"u", "v", "x", "y"}, {"theta"});
  if (!table) return report(a.json, table.error().message, exitCodeOf(table.error()));
  const int thetaCol = table->column("theta");
  std::vector<PlanePair> pairs;
  for (const auto& r : table->rows) {
    PlanePair p{r[0], r[1], r[2], r[3]};
    if (thetaCol >= 0) p.theta = r[static_cast<size_t>(thetaCol)];
    pairs.push_back(p);
  }
  auto fit = fitPlaneAffine(pairs);
  if (!fit) return report(a.json, a.pairs + ": " + fit.error().message, kExitBadInput);
  if (!a.intrinsics.empty()) {
    auto c = loadIntrinsics(a.intrinsics);
    if (!c) return report(a.json, "--intrinsics: " + c.error().message, kExitBadInput);
    fit->imageSize = c->imageSize;
    fit->K = c->K;
    fit->D = c->D;
  }
  std::vector<double> mm(pairs.size()), deg(pairs.size());
  planeResiduals(*fit, pairs, mm, deg);
  if (auto ok = savePlaneCalibration(a.out, *fit); !ok)
    return report(a.json, "cannot write " + a.out + ": " + ok.error().message, kExitFailure);
  const bool theta = fit->theta.has_value();
  if (a.json) {
    json points = json::array();
    for (size_t i = 0; i < mm.size(); ++i) {
      json p{{"line", table->lines[i]}, {"residual_mm", mm[i]}};
      if (theta) p["residual_deg"] = deg[i];
      points.push_back(p);
    }
    const cv::Matx23d& m = fit->xy;
    json out{{"ok", true},
             {"mode", "plane"},
             {"out", a.out},
             {"pairs", mm.size()},
             {"rmse_mm", fit->rmseMm},
             {"xy", {{m(0, 0), m(0, 1), m(0, 2)}, {m(1, 0), m(1, 1), m(1, 2)}}},
             {"points", points}};
    if (theta) {
      out["rmse_deg"] = fit->rmseDeg;
      out["theta"] = {(*fit->theta)[0], (*fit->theta)[1], (*fit->theta)[2]};
    }
    std::printf("%s\n", dumpJson(out, 2).c_str());
    return 0;
  }
  std::printf("%-24s %12s%s\n", "pair", "residual_mm", theta ? "  residual_deg" : "");
  for (size_t i = 0; i < mm.size(); ++i) {
    std::printf("%-24s %12.4f", table->where(i).c_str(), mm[i]);
    if (theta) std::printf("  %12.4f", deg[i]);
    std::printf("%s\n", mm[i] > 3 * fit->rmseMm && mm.size() > 3 ? "  <- check" : "");
  }
  std::printf("pairs: %zu\nRMSE: %.4f mm", mm.size(), fit->rmseMm);
  if (theta) std::printf(", %.4f deg", fit->rmseDeg);
  const cv::Matx23d& m = fit->xy;
  std::printf("\nxy: [%.6f %.6f %.4f; %.6f %.6f %.4f]\n", m(0, 0), m(0, 1), m(0, 2), m(1, 0), m(1, 1), m(1, 2));
  std::printf("wrote %s\n", a.out.c_str());
  return 0;
}

void registerRobot(CLI::App& parent, int& rc) {
  auto a = std::make_shared<RobotArgs>();
  auto* cmd = parent.add_subcommand(
      "robot", "camera-to-robot from measured 3-D point pairs, or (--plane) the image-to-robot affine of the 2-D mode");
  cmd->add_option("--pairs", a->pairs,
                  "CSV or JSON point pairs: cam_x,cam_y,cam_z,robot_x,robot_y,robot_z (rigid) or u,v,x,y[,theta] "
                  "(--plane)")
      ->required();
  cmd->add_flag("--plane", a->plane, "fit the planar image-to-robot affine instead of the rigid 3-D transform");
  cmd->add_option("--calib", a->calib, "rigid: calibration file whose camera_to_robot is replaced");
  cmd->add_option("--out", a->out, "rigid: write here instead of --calib; --plane: the plane calibration to write");
  cmd->add_option("--intrinsics", a->intrinsics,
                  "--plane: store the intrinsics of this camera file (K, D) or stereo file (K1, D1); the pixels "
                  "were measured in images undistorted with them");
  cmd->add_flag("--json", a->json, "machine-readable report on stdout");
  cmd->callback([a, &rc] { rc = a->plane ? runPlane(*a) : runRigid(*a); });
}

}  // namespace

void registerCalibrate(CLI::App& app, int& rc) {
  auto* cmd = app.add_subcommand("calibrate",
                                 "calibration tools: stereo pair, one camera, camera to robot, image to robot plane");
  cmd->require_subcommand(1);
  registerStereo(*cmd, rc);
  registerCamera(*cmd, rc);
  registerRobot(*cmd, rc);
}

}  // namespace pv::cli
