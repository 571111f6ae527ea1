#include "pipeline/match2d/sort2d_job.h"

#include <algorithm>
#include <cmath>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <yaml-cpp/yaml.h>

#include "common/angles.h"
#include "common/files.h"
#include "config/yaml_reader.h"
#include "pipeline/match2d/search_grid.h"

namespace pv::match2d {
namespace fs = std::filesystem;
namespace {

constexpr const char* kKind = "pickvision sort2d job";

SegmentationParams readSegmentation(const MapReader& r) {
  SegmentationParams s;
  const std::string thr = r.string("threshold", "auto");
  if (thr != "auto") {
    char* end = nullptr;
    const long v = std::strtol(thr.c_str(), &end, 10);
    if (end == thr.c_str() || *end != '\0' || v < 0 || v > 255)
      r.error("threshold", "must be 'auto' or a gray level 0..255, not '" + thr + "'");
    s.threshold = static_cast<int>(v);
  }
  s.object = r.choice("object", {"auto", "bright", "dark"}, "auto");
  s.minArea = r.integer("min_area", 200, 1, 100000000);
  s.maxArea = r.integer("max_area", 1000000, 1, 2000000000);
  s.openRadius = r.integer("open_radius", 1, 0, 20);
  r.finish();
  if (s.maxArea < s.minArea) r.error("max_area", "must be >= min_area");
  return s;
}

PartModel readModel(const MapReader& r) {
  PartModel m;
  m.name = r.string("name");
  if (m.name.empty() || m.name.find_first_of(",\r\n") != std::string::npos)
    r.error("name", "must be non-empty without commas or line breaks");
  m.templatePath = r.string("template");
  m.maskPath = r.string("mask", "");
  m.scale = r.number("scale", 1.0, 0.05, 20.0);
  m.minScore = r.number("min_score", 0.75, -1.0, 1.0);
  if (r.has("grasp")) {
    const auto g = r.numbers("grasp", 3, -1e6, 1e6);
    m.grasp = {g[0], g[1], g[2]};
  } else {
    r.allow("grasp");
  }
  if (r.has("cog")) {
    const auto c = r.numbers("cog", 2, -1e6, 1e6);
    m.cog = cv::Point2d(c[0], c[1]);
  } else {
    r.allow("cog");
  }
  r.finish();
  return m;
}

}  // namespace

Expected<Sort2dJobSpec> loadJobSpec(const fs::path& path) {
  auto text = readTextFile(path);
  if (!text) return fail(text.error().code, "job file: " + text.error().message);
  try {
    const YAML::Node root = YAML::Load(*text);
    MapReader r(root, "", path.string());
    Sort2dJobSpec spec;
    if (r.string("kind", kKind) != kKind) r.error("kind", std::string("must be '") + kKind + "'");
    if (r.integer("version", 1, 1, 1) != 1) r.error("version", "must be 1");
    spec.planeCalibration = r.string("plane_calibration", "");
    spec.tableZ = r.number("table_z", 0.0, -1e5, 1e5);
    spec.angleStep = r.number("angle_step", 2.0, 0.1, 45.0);
    spec.segmentation = readSegmentation(r.map("segmentation"));
    for (const MapReader& m : r.maps("models")) spec.models.push_back(readModel(m));
    r.finish();
    for (size_t i = 0; i < spec.models.size(); ++i)
      for (size_t j = 0; j < i; ++j)
        if (spec.models[i].name == spec.models[j].name)
          return fail(Errc::kJob, path.string() + ": model name '" + spec.models[i].name + "' appears twice");
    return spec;
  } catch (const ConfigError& e) {
    return fail(Errc::kJob, e.what());
  } catch (const YAML::Exception& e) {
    return fail(Errc::kJob, path.string() + ": not valid YAML: " + e.what());
  }
}

Expected<void> saveJobSpec(const fs::path& path, const Sort2dJobSpec& spec) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "kind" << YAML::Value << kKind;
  out << YAML::Key << "version" << YAML::Value << 1;
  if (!spec.planeCalibration.empty())
    out << YAML::Key << "plane_calibration" << YAML::Value << spec.planeCalibration.string();
  out << YAML::Key << "table_z" << YAML::Value << spec.tableZ;
  out << YAML::Key << "angle_step" << YAML::Value << spec.angleStep;
  const SegmentationParams& s = spec.segmentation;
  out << YAML::Key << "segmentation" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "threshold" << YAML::Value;
  if (s.threshold < 0) out << "auto"; else out << s.threshold;
  out << YAML::Key << "object" << YAML::Value << s.object;
  out << YAML::Key << "min_area" << YAML::Value << s.minArea;
  out << YAML::Key << "max_area" << YAML::Value << s.maxArea;
  out << YAML::Key << "open_radius" << YAML::Value << s.openRadius;
  out << YAML::EndMap;
  out << YAML::Key << "models" << YAML::Value << YAML::BeginSeq;
  for (const PartModel& m : spec.models) {
    out << YAML::BeginMap;
    out << YAML::Key << "name" << YAML::Value << m.name;
    out << YAML::Key << "template" << YAML::Value << m.templatePath.string();
    if (!m.maskPath.empty()) out << YAML::Key << "mask" << YAML::Value << m.maskPath.string();
    out << YAML::Key << "scale" << YAML::Value << m.scale;
    out << YAML::Key << "min_score" << YAML::Value << m.minScore;
    out << YAML::Key << "grasp" << YAML::Value << YAML::Flow << YAML::BeginSeq << m.grasp[0] << m.grasp[1]
        << m.grasp[2] << YAML::EndSeq;
    if (m.cog)
      out << YAML::Key << "cog" << YAML::Value << YAML::Flow << YAML::BeginSeq << m.cog->x << m.cog->y
          << YAML::EndSeq;
    out << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;
  return writeFileAtomic(path, std::string("# pickvision 2-D sorting job (docs/sorting2d.md)\n") + out.c_str() + "\n");
}

Expected<Sort2dJob> Sort2dJob::load(const fs::path& path) {
  auto spec = loadJobSpec(path);
  if (!spec) return std::unexpected(spec.error());
  return fromSpec(*spec, path.has_parent_path() ? path.parent_path() : fs::path("."));
}

Expected<Sort2dJob> Sort2dJob::fromSpec(const Sort2dJobSpec& spec, const fs::path& baseDir) {
  Sort2dJob job;
  job.spec_ = spec;
  auto resolve = [&](const fs::path& p) { return p.is_absolute() ? p : baseDir / p; };
  if (!spec.planeCalibration.empty()) {
    auto plane = loadPlaneCalibration(resolve(spec.planeCalibration));
    if (!plane) return std::unexpected(plane.error());
    job.plane_ = *plane;
    if (!plane->K.empty() && !plane->D.empty() && plane->imageSize.area() > 0)
      cv::initUndistortRectifyMap(plane->K, plane->D, cv::noArray(), plane->K, plane->imageSize, CV_16SC2,
                                  job.mapA_, job.mapB_);
  }
  if (spec.models.empty()) return fail(Errc::kJob, "job has no models (add one with pickvision teach)");
  for (const PartModel& m : spec.models) {
    auto t = readMonoImage(resolve(m.templatePath));
    if (!t || t->depth() != CV_8U)
      return fail(Errc::kJob, "model '" + m.name + "': template " + resolve(m.templatePath).string() + ": " +
                                  (t ? "must be 8-bit" : t.error().message));
    cv::Mat mask;
    if (!m.maskPath.empty()) {
      auto mk = readMonoImage(resolve(m.maskPath));
      if (!mk || mk->size() != t->size() || mk->depth() != CV_8U)
        return fail(Errc::kJob, "model '" + m.name + "': mask " + resolve(m.maskPath).string() +
                                    (mk ? ": must be 8-bit of the template's size" : ": " + mk.error().message));
      mask = *mk;
    }
    MatchParams p;
    p.angleStep = spec.angleStep;
    p.scaleMin = p.scaleMax = m.scale;
    p.minScore = -1;  // the job decides with the model's min_score
    p.maxMatches = 1;
    auto matcher = NccMatcher::create(*t, mask, p);
    if (!matcher) return fail(Errc::kJob, "model '" + m.name + "': " + matcher.error().message);
    const cv::Mat inside = mask.empty() ? cv::Mat(t->size(), CV_8U, cv::Scalar(255)) : mask;
    const cv::Moments mo = cv::moments(inside, true);
    job.cog_.push_back(m.cog ? *m.cog : cv::Point2d(mo.m10 / mo.m00, mo.m01 / mo.m00));
    job.maskArea_.push_back(mo.m00);
    job.templ_.push_back(*t);
    job.matchers_.push_back(std::move(*matcher));
  }
  return job;
}

Expected<cv::Mat> Sort2dJob::undistort(const cv::Mat& gray) const {
  if (gray.empty() || gray.type() != CV_8UC1)
    return fail(Errc::kInvalidArgument, "sort2d: need a non-empty 8-bit mono image");
  if (mapA_.empty()) return gray;
  if (gray.size() != plane_->imageSize)
    return fail(Errc::kCalibration, "sort2d: image " + std::to_string(gray.cols) + "x" + std::to_string(gray.rows) +
                                        " does not fit the calibration's " + std::to_string(plane_->imageSize.width) +
                                        "x" + std::to_string(plane_->imageSize.height));
  cv::Mat out;
  cv::remap(gray, out, mapA_, mapB_, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  return out;
}

void Sort2dJob::classify(const cv::Mat& img, PartResult& part) const {
  const cv::Point2d c = part.blob.centroid;
  for (size_t i = 0; i < matchers_.size(); ++i) {
    const PartModel& m = spec_.models[i];
    // A region far from the model's area cannot be that part; skipping it saves the search.
    const double expected = maskArea_[i] * m.scale * m.scale;
    if (part.blob.area < 0.4 * expected || part.blob.area > 2.5 * expected) continue;
    const cv::Size canvas = rotationCanvas(templ_[i].size(), m.scale, {1 << 20, 1 << 20});
    const int hw = canvas.width / 2 + 6, hh = canvas.height / 2 + 6;
    const cv::Point tl(cvRound(c.x) - hw, cvRound(c.y) - hh);
    const cv::Rect want(tl.x, tl.y, 2 * hw + 1, 2 * hh + 1);
    const cv::Rect have = want & cv::Rect(0, 0, img.cols, img.rows);
    cv::Mat crop;
    cv::copyMakeBorder(img(have), crop, have.y - want.y, want.br().y - have.br().y, have.x - want.x,
                       want.br().x - have.br().x, cv::BORDER_REPLICATE);
    auto found = matchers_[i].find(crop);
    if (!found || found->empty()) continue;
    Match pose = found->front();
    pose.x += want.x;
    pose.y += want.y;
    // The match must put the model's centre of gravity on the part's.
    const double a = deg2rad(pose.angle), ca = std::cos(a), sa = std::sin(a);
    const cv::Point2d ct((templ_[i].cols - 1) / 2.0, (templ_[i].rows - 1) / 2.0);
    auto toImage = [&](cv::Point2d p) {
      const cv::Point2d d = (p - ct) * pose.scale;
      return cv::Point2d(pose.x + ca * d.x + sa * d.y, pose.y - sa * d.x + ca * d.y);
    };
    const double tol = std::max(3.0, 0.15 * std::min(templ_[i].cols, templ_[i].rows) * m.scale);
    const cv::Point2d cog = toImage(cog_[i]);
    if (std::hypot(cog.x - c.x, cog.y - c.y) > tol) continue;
    if (pose.score <= part.score) continue;
    part.score = pose.score;
    part.bestModel = static_cast<int>(i);
    part.pose = pose;
    part.grasp = toImage(cog_[i] + cv::Point2d(m.grasp[0], m.grasp[1]));
    part.graspAngle = pose.angle + m.grasp[2];
  }
  if (part.bestModel >= 0 && part.score >= spec_.models[part.bestModel].minScore) part.model = part.bestModel;
}

Expected<std::vector<PartResult>> Sort2dJob::analyze(const cv::Mat& gray) const {
  auto img = undistort(gray);
  if (!img) return std::unexpected(img.error());
  const SegmentationParams& s = spec_.segmentation;
  const HistogramSplit split = histogramThreshold(*img);
  const int thr = s.threshold >= 0 ? s.threshold : split.threshold;
  const bool bright = s.object == "auto" ? split.objectBright : s.object == "bright";
  std::vector<PartResult> parts;
  for (const PartBlob& b : segmentParts(*img, thr, bright, s.minArea, s.maxArea, s.openRadius)) {
    PartResult p;
    p.blob = b;
    classify(*img, p);
    Detection& d = p.robot;
    d.modelIndex = p.model;
    d.model = p.model >= 0 ? spec_.models[p.model].name : "";
    d.score = std::max(0.0, p.score);
    d.u = p.grasp.x;
    d.v = p.grasp.y;
    d.imageAngle = p.graspAngle;
    if (plane_) {
      const PlanePose rp = imageToRobot(*plane_, p.grasp.x, p.grasp.y, p.graspAngle);
      d.x = rp.x;
      d.y = rp.y;
      d.rz = rp.rz;
    } else {
      d.x = p.grasp.x;
      d.y = p.grasp.y;
      d.rz = wrapAngleDeg(p.graspAngle);
    }
    d.z = spec_.tableZ;
    parts.push_back(std::move(p));
  }
  std::stable_sort(parts.begin(), parts.end(),
                   [](const PartResult& a, const PartResult& b) { return a.score > b.score; });
  return parts;
}

Expected<void> Sort2dJob::detect(const cv::Mat& gray, std::vector<Detection>& out) const {
  out.clear();
  auto parts = analyze(gray);
  if (!parts) return std::unexpected(parts.error());
  for (const PartResult& p : *parts)
    if (p.model >= 0) out.push_back(p.robot);
  return {};
}

}  // namespace pv::match2d
