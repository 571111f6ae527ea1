#pragma once
// The 2-D sorting job (DESIGN.md §1, second mode): planar parts on a table, one camera.
// Image -> undistorted with the intrinsics of the plane calibration -> parts segmented at
// I_thr = 0.5 (object peak + background peak) -> every part compared with every model by
// normalized correlation (templates rotated over 360 degrees in angle_step steps, at the
// model's one optimal scale) -> the best model names the part, or "not recognized" when it
// scores below the model's min_score -> grasp = the part's centre of gravity moved by the
// model's grasp offset -> robot frame through the plane calibration.
//
// Job file (YAML, written atomically, documented in docs/sorting2d.md):
//   kind: pickvision sort2d job
//   version: 1
//   plane_calibration: plane.yaml   # optional; relative paths are relative to the job file
//   table_z: 0.0                    # mm, z reported for every part
//   angle_step: 2.0                 # degrees
//   segmentation: {threshold: auto, object: auto, min_area: 200, max_area: 1000000, open_radius: 1}
//   models:
//     - {name: crank, template: crank.png, mask: crank_mask.png, scale: 1.0, min_score: 0.75,
//        grasp: [0, 0, 0], cog: [31.5, 20.2]}

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "common/error.h"
#include "pipeline/calib/plane_calibration.h"
#include "pipeline/match2d/ncc_matcher.h"
#include "pipeline/match2d/segmentation.h"
#include "pipeline/scene.h"

namespace pv::match2d {

struct PartModel {
  std::string name;
  std::filesystem::path templatePath, maskPath;  // as written in the file (mask optional)
  double scale = 1.0;
  double minScore = 0.75;
  cv::Vec3d grasp{0, 0, 0};  // dx, dy in template pixels from the centre of gravity; dtheta deg
  std::optional<cv::Point2d> cog;  // template pixels; from the mask (or the centre) when absent
};

struct SegmentationParams {
  int threshold = -1;          // -1 = auto (histogram peaks)
  std::string object = "auto"; // auto | bright | dark
  int minArea = 200, maxArea = 1000000;
  int openRadius = 1;
};

struct Sort2dJobSpec {
  std::filesystem::path planeCalibration;  // empty = poses in image pixels and degrees
  double tableZ = 0;
  double angleStep = 2.0;
  SegmentationParams segmentation;
  std::vector<PartModel> models;
};

// Strict: unknown keys and bad values are errors naming the key and its line (Errc::kJob).
Expected<Sort2dJobSpec> loadJobSpec(const std::filesystem::path& path);
Expected<void> saveJobSpec(const std::filesystem::path& path, const Sort2dJobSpec& spec);

// One segmented part and what the job made of it.
struct PartResult {
  PartBlob blob;
  int model = -1;            // index into the job's models; -1 = not recognized
  double score = -1;         // best correlation over the models
  int bestModel = -1;        // the model that scored it, even when below its min_score
  Match pose;                // of the best model, undistorted image
  cv::Point2d grasp;         // grasp point, undistorted image pixels
  double graspAngle = 0;     // degrees, getRotationMatrix2D sign
  Detection robot;           // robot frame (or image units without plane calibration)
};

class Sort2dJob {
 public:
  // Loads the job file, its templates and plane calibration (errors name the file).
  static Expected<Sort2dJob> load(const std::filesystem::path& path);
  static Expected<Sort2dJob> fromSpec(const Sort2dJobSpec& spec, const std::filesystem::path& baseDir);

  // gray: 8-bit mono camera image (raw: it is undistorted here when the calibration has K, D).
  // Every part found, recognized or not, best score first. Const and thread-safe.
  Expected<std::vector<PartResult>> analyze(const cv::Mat& gray) const;
  // The recognized parts as Detections in pick order (best score first); modelIndex is the
  // model's index in the job, z = table_z.
  Expected<void> detect(const cv::Mat& gray, std::vector<Detection>& out) const;

  const Sort2dJobSpec& spec() const { return spec_; }
  const cv::Mat& templateImage(int model) const { return templ_.at(model); }

 private:
  Sort2dJob() = default;
  Expected<cv::Mat> undistort(const cv::Mat& gray) const;
  void classify(const cv::Mat& img, PartResult& part) const;

  Sort2dJobSpec spec_;
  std::optional<PlaneCalibration> plane_;
  cv::Mat mapA_, mapB_;  // undistortion maps for plane_->imageSize
  std::vector<cv::Mat> templ_;
  std::vector<NccMatcher> matchers_;
  std::vector<cv::Point2d> cog_;
  std::vector<double> maskArea_;  // part pixels in the template mask (scale 1)
};

// Offline scale optimization (seed §2.2): for every sample image, the part segmented from it
// (largest region) is matched at every scale of [scaleMin, scaleMax] in `step`; the scale of
// the highest correlation (parabola-refined) is that image's best; the result is their mean.
struct ScaleOptimization {
  double scale = 1;
  std::vector<double> perImage;        // best scale of every usable sample
  std::vector<double> scales, meanScore;  // the curve: mean correlation per scale
};
Expected<ScaleOptimization> optimizeScale(const cv::Mat& templ, const cv::Mat& mask,
                                          const std::vector<cv::Mat>& samples,
                                          const SegmentationParams& seg, double scaleMin,
                                          double scaleMax, double step, double angleStep);

// Makes a model from an image region: the template is the region, the mask the part found in
// it by segmentation (dilated by 3 px; empty when none is found), the centre of gravity that
// of the mask. kInvalidArgument for a region outside the image.
struct TaughtModel {
  cv::Mat templ, mask;
  cv::Point2d cog;
};
Expected<TaughtModel> teachFromImage(const cv::Mat& gray, cv::Rect roi, const SegmentationParams& seg);

}  // namespace pv::match2d
