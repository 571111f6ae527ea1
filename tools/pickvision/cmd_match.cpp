// pickvision match: find a template in an image (DESIGN.md §6), JSON list on stdout.
#include <cmath>
#include <cstdio>
#include <string>

#include <nlohmann/json.hpp>

#include "common/files.h"
#include "pipeline/match2d/ncc_matcher.h"
#include "pipeline/match2d/shape_matcher.h"
#include "tools/pickvision/commands.h"

namespace pv::cli {
namespace {

struct MatchOptions {
  std::string templ, mask, image, method = "shape";
  match2d::MatchParams params;
  double minScore = NAN;
  bool pretty = false;
};

// Decimal rounding that prints short: the division gives the double nearest to the decimal.
double rounded(double v, double unit) { return std::round(v / unit) / std::round(1.0 / unit); }

// 8-bit mono for the matchers; 16-bit input keeps its top byte.
Expected<cv::Mat> loadGray8(const std::string& path, const char* what) {
  auto img = readMonoImage(path);
  if (!img) return fail(img.error().code, std::string(what) + ": " + img.error().message);
  if (img->depth() == CV_16U) {
    cv::Mat out;
    img->convertTo(out, CV_8U, 1.0 / 256);
    return out;
  }
  return *img;
}

int runMatch(const MatchOptions& o) {
  auto fails = [](const Error& e, int code) {
    std::fprintf(stderr, "pickvision match: %s\n", e.describe().c_str());
    return code;
  };
  auto templ = loadGray8(o.templ, "--template");
  if (!templ) return fails(templ.error(), 2);
  cv::Mat mask;
  if (!o.mask.empty()) {
    auto m = loadGray8(o.mask, "--mask");
    if (!m) return fails(m.error(), 2);
    mask = *m;
  }
  auto image = loadGray8(o.image, "--image");
  if (!image) return fails(image.error(), 2);
  match2d::MatchParams p = o.params;
  p.minScore = std::isnan(o.minScore) ? (o.method == "ncc" ? 0.8 : 0.7) : o.minScore;
  Expected<std::vector<match2d::Match>> found;
  if (o.method == "ncc") {
    auto m = match2d::NccMatcher::create(*templ, mask, p);
    if (!m) return fails(m.error(), 2);
    found = m->find(*image);
  } else {
    auto m = match2d::ShapeMatcher::create(*templ, mask, p);
    if (!m) return fails(m.error(), 2);
    found = m->find(*image);
  }
  if (!found) return fails(found.error(), found.error().code == Errc::kInvalidArgument ? 2 : 1);
  nlohmann::json out = nlohmann::json::array();
  for (const auto& m : *found)
    out.push_back({{"x", rounded(m.x, 1e-3)}, {"y", rounded(m.y, 1e-3)},
                   {"angle", rounded(m.angle, 1e-3)}, {"scale", rounded(m.scale, 1e-4)},
                   {"score", rounded(m.score, 1e-4)}});
  std::printf("%s\n", out.dump(o.pretty ? 2 : -1).c_str());
  return 0;
}

}  // namespace

void registerMatch(CLI::App& app, int& rc) {
  auto o = std::make_shared<MatchOptions>();
  auto* cmd = app.add_subcommand(
      "match", "find a template in an image: JSON list of {x, y, angle, scale, score}");
  cmd->add_option("--template", o->templ, "template image (8- or 16-bit mono or colour)")->required();
  cmd->add_option("--mask", o->mask, "mask image of the template's size, non-zero = use");
  cmd->add_option("--image", o->image, "image to search")->required();
  cmd->add_option("--method", o->method, "shape (gradient-direction contour) or ncc (correlation)")
      ->check(CLI::IsMember({"shape", "ncc"}));
  cmd->add_option("--angle-min", o->params.angleMin, "degrees (default 0)");
  cmd->add_option("--angle-max", o->params.angleMax, "degrees (default 360 = full circle)");
  cmd->add_option("--angle-step", o->params.angleStep,
                  "full-resolution angle step in degrees (default: from the template size)");
  cmd->add_option("--scale-min", o->params.scaleMin, "smallest scale (default 1)");
  cmd->add_option("--scale-max", o->params.scaleMax, "largest scale (default 1)");
  cmd->add_option("--scale-step", o->params.scaleStep, "scale step (default: from the template size)");
  cmd->add_option("--min-score", o->minScore, "minimum score (default 0.7 shape, 0.8 ncc)");
  cmd->add_option("--max-matches", o->params.maxMatches, "at most this many matches (default 1)");
  cmd->add_option("--max-overlap", o->params.maxOverlap,
                  "overlap allowed between two matches, 0..1 (default 0.5)");
  cmd->add_option("--min-contrast", o->params.minContrast,
                  "shape: weakest edge, Sobel 3x3 gradient magnitude (default 20)");
  cmd->add_option("--levels", o->params.pyramidLevels, "pyramid levels (default -1 = automatic)");
  cmd->add_flag("--pretty", o->pretty, "indent the JSON");
  cmd->callback([o, &rc] { rc = runMatch(*o); });
}

}  // namespace pv::cli
