// pickvision teach / sort / sort-eval: the 2-D sorting job (docs/sorting2d.md).
#include <glob.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>

#include "common/files.h"
#include "pipeline/match2d/sort2d_job.h"
#include "tools/pickvision/commands.h"

namespace pv::cli {
namespace fs = std::filesystem;
using namespace pv::match2d;
namespace {

int report(const char* cmd, const Error& e, int code) {
  std::fprintf(stderr, "pickvision %s: %s\n", cmd, e.describe().c_str());
  return code;
}

std::vector<std::string> globFiles(const std::string& pattern) {
  std::vector<std::string> out;
  glob_t g{};
  if (::glob(pattern.c_str(), 0, nullptr, &g) == 0)
    for (size_t i = 0; i < g.gl_pathc; ++i) out.emplace_back(g.gl_pathv[i]);
  globfree(&g);
  return out;
}

Expected<cv::Mat> loadGray8(const fs::path& path) {
  auto img = readMonoImage(path);
  if (!img) return std::unexpected(img.error());
  if (img->depth() == CV_16U) {
    cv::Mat out;
    img->convertTo(out, CV_8U, 1.0 / 256);
    return out;
  }
  return *img;
}

// "a,b,c" -> exactly n finite numbers.
bool parseList(const std::string& s, size_t n, std::vector<double>& out) {
  out.clear();
  size_t pos = 0;
  while (pos <= s.size()) {
    const size_t comma = s.find(',', pos);
    const std::string part = s.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
    char* end = nullptr;
    const double v = std::strtod(part.c_str(), &end);
    if (part.empty() || *end != '\0' || !std::isfinite(v)) return false;
    out.push_back(v);
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  return out.size() == n;
}

struct TeachOptions {
  std::string image, roi, name, grasp = "0,0,0", job, samples, plane, scaleRange = "0.5,2.0";
  double scaleStep = 0.02, minScore = 0.75;
};

int runTeach(const TeachOptions& o) {
  std::vector<double> roiV, graspV, rangeV;
  if (!parseList(o.roi, 4, roiV) || roiV[2] < 1 || roiV[3] < 1)
    return report("teach", {Errc::kInvalidArgument, "--roi: need x,y,w,h with w, h >= 1"}, 2);
  if (!parseList(o.grasp, 3, graspV))
    return report("teach", {Errc::kInvalidArgument, "--grasp: need dx,dy,dtheta"}, 2);
  if (!parseList(o.scaleRange, 2, rangeV) || !(rangeV[0] > 0) || !(rangeV[1] > rangeV[0]))
    return report("teach", {Errc::kInvalidArgument, "--scale-range: need lo,hi with 0 < lo < hi"}, 2);
  if (o.name.empty() || o.name.find_first_of(",\r\n") != std::string::npos)
    return report("teach", {Errc::kInvalidArgument, "--name: must be non-empty without commas"}, 2);
  Sort2dJobSpec spec;
  const fs::path jobPath(o.job);
  if (fs::exists(jobPath)) {
    auto s = loadJobSpec(jobPath);
    if (!s) return report("teach", s.error(), 2);
    spec = *s;
  }
  const fs::path dir = jobPath.has_parent_path() ? jobPath.parent_path() : fs::path(".");
  if (!o.plane.empty()) spec.planeCalibration = fs::relative(fs::absolute(o.plane), fs::absolute(dir));
  std::optional<PlaneCalibration> plane;
  if (!spec.planeCalibration.empty()) {
    const fs::path p = spec.planeCalibration.is_absolute() ? spec.planeCalibration : dir / spec.planeCalibration;
    auto pc = loadPlaneCalibration(p);
    if (!pc) return report("teach", pc.error(), 2);
    plane = *pc;
  }
  // Templates are cut from undistorted images, as the job will see them.
  auto prepare = [&](const fs::path& path) -> Expected<cv::Mat> {
    auto img = loadGray8(path);
    if (!img || !plane || plane->K.empty()) return img;
    cv::Mat out;
    cv::undistort(*img, out, plane->K, plane->D);
    return out;
  };
  auto image = prepare(o.image);
  if (!image) return report("teach", image.error(), 2);
  const cv::Rect roi(cvRound(roiV[0]), cvRound(roiV[1]), cvRound(roiV[2]), cvRound(roiV[3]));
  auto taught = teachFromImage(*image, roi, spec.segmentation);
  if (!taught) return report("teach", taught.error(), 2);
  PartModel model;
  model.name = o.name;
  model.templatePath = o.name + ".png";
  model.grasp = {graspV[0], graspV[1], graspV[2]};
  model.cog = taught->cog;
  model.minScore = o.minScore;
  nlohmann::json out{{"model", o.name}};
  if (!o.samples.empty()) {
    std::vector<cv::Mat> samples;
    for (const std::string& f : globFiles(o.samples)) {
      auto s = prepare(f);
      if (!s) return report("teach", s.error(), 2);
      samples.push_back(*s);
    }
    if (samples.empty())
      return report("teach", {Errc::kNotFound, "--samples: no file matches " + o.samples}, 2);
    auto opt = optimizeScale(taught->templ, taught->mask, samples, spec.segmentation, rangeV[0], rangeV[1],
                             o.scaleStep, spec.angleStep);
    if (!opt) return report("teach", opt.error(), 1);
    model.scale = opt->scale;
    out["samples"] = samples.size();
    out["per_image_scale"] = opt->perImage;
  }
  if (auto w = writeImageAtomic(dir / model.templatePath, taught->templ); !w) return report("teach", w.error(), 1);
  if (!taught->mask.empty()) {
    model.maskPath = o.name + "_mask.png";
    if (auto w = writeImageAtomic(dir / model.maskPath, taught->mask); !w) return report("teach", w.error(), 1);
  }
  bool replaced = false;
  for (PartModel& m : spec.models)
    if (m.name == model.name) { m = model; replaced = true; }
  if (!replaced) spec.models.push_back(model);
  if (auto w = saveJobSpec(jobPath, spec); !w) return report("teach", w.error(), 1);
  out["template"] = model.templatePath.string();
  out["mask"] = model.maskPath.string();
  out["scale"] = model.scale;
  out["cog"] = {model.cog->x, model.cog->y};
  out["replaced"] = replaced;
  out["models"] = spec.models.size();
  std::printf("%s\n", out.dump().c_str());
  return 0;
}

nlohmann::json partJson(const Sort2dJob& job, const PartResult& p) {
  const Detection& d = p.robot;
  const nlohmann::json name = p.model >= 0 ? nlohmann::json(job.spec().models[p.model].name) : nlohmann::json();
  return {{"model", name},
          {"recognized", p.model >= 0}, {"score", std::round(p.score * 1e4) / 1e4},
          {"x", std::round(d.x * 1e3) / 1e3}, {"y", std::round(d.y * 1e3) / 1e3}, {"z", d.z},
          {"rz", std::round(d.rz * 1e3) / 1e3}, {"u", std::round(p.grasp.x * 1e3) / 1e3},
          {"v", std::round(p.grasp.y * 1e3) / 1e3}, {"area", p.blob.area}};
}

int runSort(const std::string& jobPath, const std::vector<std::string>& images) {
  auto job = Sort2dJob::load(jobPath);
  if (!job) return report("sort", job.error(), 2);
  int rc = 0;
  for (const std::string& f : images) {
    nlohmann::json line{{"image", f}};
    auto img = loadGray8(f);
    const auto t0 = std::chrono::steady_clock::now();
    auto parts = img ? job->analyze(*img) : Expected<std::vector<PartResult>>(std::unexpected(img.error()));
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (!parts) {
      line["ok"] = false;
      line["error"] = parts.error().describe();
      rc = 1;
    } else {
      line["ok"] = true;
      line["parts"] = nlohmann::json::array();
      for (const PartResult& p : *parts) line["parts"].push_back(partJson(*job, p));
      line["timing_ms"] = {{"total", std::round(ms * 10) / 10}};
    }
    std::printf("%s\n", line.dump().c_str());
  }
  return rc;
}

struct EvalOptions {
  std::string job, dataset;
  double tolPx = 10;
  bool json = false;
};

// Adds one labelled scene to the confusion matrix; returns the recognized parts no label
// claims.
int tally(const nlohmann::json& labels, const std::vector<PartResult>& parts,
          const std::vector<std::string>& names, double tolPx, std::vector<std::vector<int>>& cm) {
  const int nm = static_cast<int>(names.size());
  std::vector<bool> used(parts.size(), false);
  for (const auto& l : labels) {
    const std::string model = l.value("model", "");
    const double u = l.value("u", 0.0), v = l.value("v", 0.0);
    int row = nm;
    for (int i = 0; i < nm; ++i)
      if (names[i] == model) row = i;
    int col = nm, bestIdx = -1;
    double bestD = tolPx;
    for (size_t k = 0; k < parts.size(); ++k) {
      const double d = std::hypot(parts[k].blob.centroid.x - u, parts[k].blob.centroid.y - v);
      if (!used[k] && d <= bestD) { bestD = d; bestIdx = static_cast<int>(k); }
    }
    if (bestIdx >= 0) {
      used[bestIdx] = true;
      if (parts[bestIdx].model >= 0) col = parts[bestIdx].model;
    }
    ++cm[row][col];
  }
  int extra = 0;
  for (size_t k = 0; k < parts.size(); ++k)
    if (!used[k] && parts[k].model >= 0) ++extra;
  return extra;
}

// Labelled images: NAME.png with NAME.json {"parts": [{"model": "crank", "u": .., "v": ..}]}
// (u, v: the part's centre of gravity in the undistorted image; model "unknown" or "" for a
// part that no model should claim).
int runEval(const EvalOptions& o) {
  auto job = Sort2dJob::load(o.job);
  if (!job) return report("sort-eval", job.error(), 2);
  std::vector<std::string> names;
  for (const PartModel& m : job->spec().models) names.push_back(m.name);
  const int nm = static_cast<int>(names.size());
  // rows: true model (nm = unknown), cols: recognized model (nm = not recognized)
  std::vector<std::vector<int>> cm(nm + 1, std::vector<int>(nm + 1, 0));
  int scenes = 0, extra = 0;
  double totalMs = 0;
  std::vector<std::string> files = globFiles((fs::path(o.dataset) / "*.json").string());
  if (files.empty()) return report("sort-eval", {Errc::kNotFound, "no labelled images (*.json) in " + o.dataset}, 2);
  for (const std::string& lf : files) {
    auto text = readTextFile(lf);
    if (!text) return report("sort-eval", text.error(), 2);
    nlohmann::json labels = nlohmann::json::parse(*text, nullptr, false);
    if (labels.is_discarded() || !labels.contains("parts") || !labels["parts"].is_array())
      return report("sort-eval", {Errc::kParse, lf + ": need {\"parts\": [{\"model\", \"u\", \"v\"}]}"}, 2);
    auto img = loadGray8(fs::path(lf).replace_extension(".png"));
    if (!img) return report("sort-eval", img.error(), 2);
    const auto t0 = std::chrono::steady_clock::now();
    auto parts = job->analyze(*img);
    totalMs += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (!parts) return report("sort-eval", parts.error(), 1);
    ++scenes;
    try {
      extra += tally(labels["parts"], *parts, names, o.tolPx, cm);
    } catch (const nlohmann::json::exception&) {
      return report("sort-eval", {Errc::kParse, lf + ": a part needs \"model\" (text), \"u\" and \"v\" (numbers)"}, 2);
    }
  }
  int total = 0, correct = 0;
  for (int r = 0; r <= nm; ++r)
    for (int c = 0; c <= nm; ++c) {
      total += cm[r][c];
      if (r == c) correct += cm[r][c];  // unknown -> not recognized is right too
    }
  const double rate = total ? 100.0 * correct / total : 0.0;
  if (o.json) {
    nlohmann::json j{{"scenes", scenes}, {"recognitions", total}, {"correct", correct},
                     {"success_rate", rate}, {"unlabelled_recognized", extra},
                     {"mean_ms_per_scene", scenes ? totalMs / scenes : 0.0}};
    std::vector<std::string> rows = names, cols = names;
    rows.push_back("unknown");
    cols.push_back("not recognized");
    j["rows"] = rows;
    j["cols"] = cols;
    j["confusion"] = cm;
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::printf("%-16s", "true \\ found");
    for (const auto& n : names) std::printf(" %12s", n.c_str());
    std::printf(" %14s\n", "not recognized");
    for (int r = 0; r <= nm; ++r) {
      std::printf("%-16s", r < nm ? names[r].c_str() : "unknown");
      for (int c = 0; c <= nm; ++c) std::printf(c < nm ? " %12d" : " %14d", cm[r][c]);
      std::printf("\n");
    }
    std::printf("success rate %.2f %% (%d of %d recognitions, %d scenes), %d recognized without a label, "
                "%.1f ms per scene\n",
                rate, correct, total, scenes, extra, scenes ? totalMs / scenes : 0.0);
  }
  return 0;
}

}  // namespace

void registerTeach(CLI::App& app, int& rc) {
  auto t = std::make_shared<TeachOptions>();
  auto* teach = app.add_subcommand("teach", "make a 2-D sorting model from an image region and add it to a job");
  teach->add_option("--image", t->image, "image showing the part")->required();
  teach->add_option("--roi", t->roi, "region of the part: x,y,w,h (pixels)")->required();
  teach->add_option("--name", t->name, "model name")->required();
  teach->add_option("--job", t->job, "job file to create or update (YAML)")->required();
  teach->add_option("--grasp", t->grasp, "grasp offset from the centre of gravity: dx,dy (template px),dtheta (deg)");
  teach->add_option("--samples", t->samples, "glob of sample images (one part each) to optimize the scale on");
  teach->add_option("--scale-range", t->scaleRange, "scales tried by the optimization: lo,hi (default 0.5,2.0)");
  teach->add_option("--scale-step", t->scaleStep, "scale step of the optimization (default 0.02)");
  teach->add_option("--min-score", t->minScore, "correlation below which a part is not this model (default 0.75)");
  teach->add_option("--plane", t->plane, "plane calibration to record in the job (robot frame, intrinsics)");
  teach->callback([t, &rc] { rc = runTeach(*t); });

  auto sortJob = std::make_shared<std::string>();
  auto sortImages = std::make_shared<std::vector<std::string>>();
  auto* sort = app.add_subcommand("sort", "run a 2-D sorting job on images: one JSON line per image");
  sort->add_option("--job", *sortJob, "job file")->required();
  sort->add_option("images", *sortImages, "images")->required();
  sort->callback([sortJob, sortImages, &rc] { rc = runSort(*sortJob, *sortImages); });

  auto e = std::make_shared<EvalOptions>();
  auto* eval = app.add_subcommand("sort-eval", "confusion matrix of a 2-D sorting job over labelled images");
  eval->add_option("--job", e->job, "job file")->required();
  eval->add_option("dataset", e->dataset, "directory of NAME.png + NAME.json labels")->required();
  eval->add_option("--tol-px", e->tolPx, "a label and a part match within this distance (default 10 px)");
  eval->add_flag("--json", e->json, "machine-readable output");
  eval->callback([e, &rc] { rc = runEval(*e); });
}

}  // namespace pv::cli
