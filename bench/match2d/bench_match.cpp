// Side-by-side timing and accuracy of the 2-D matchers on 1280x1024 scenes over 360 degrees:
// shape and ncc (pyramid) against cv::linemod with 360 templates, the plain 2-degree NCC sweep
// (cv::matchTemplate of 180 rotated masked templates at full resolution, the same peak fit)
// and the same sweep without masks. One thread for every method (cv::setNumThreads(1)); times
// are thread CPU time, so a loaded machine does not skew the ratios.
//
// Usage: bench_match2d [trials (default 6)] [sweep trials (default 1)]
#include <time.h>

#include <cstdio>
#include <cstdlib>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/rgbd/linemod.hpp>

#include "common/angles.h"
#include "pipeline/match2d/ncc_matcher.h"
#include "pipeline/match2d/search_grid.h"
#include "pipeline/match2d/shape_matcher.h"
#include "tests/unit/match2d/synth.h"

using namespace pv::match2d;

namespace {

double cpuMs() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec / 1e6;
}

struct Scene {
  cv::Mat image;
  Match truth;
};

struct Stats {
  std::string name;
  double ms = 0, px = 0, deg = 0;
  int runs = 0, found = 0;
  void add(double t, const std::vector<Match>& got, const Match& truth) {
    ms += t;
    ++runs;
    if (got.empty()) return;
    const Match& m = got.front();
    const double d = std::hypot(m.x - truth.x, m.y - truth.y);
    if (d > 5) return;
    ++found;
    px += d;
    deg += pv::angleDiffDeg(m.angle, truth.angle);
  }
  void print(double refMs) const {
    std::printf("%-34s %10.1f ms  found %d/%d  err %.3f px %.3f deg  x%.1f vs this\n", name.c_str(),
                ms / runs, found, runs, found ? px / found : 0.0, found ? deg / found : 0.0,
                (ms / runs) / refMs);
  }
};

// Rotated templates for linemod: every degree, template placed on a canvas with its mask.
struct Linemod {
  cv::Ptr<cv::linemod::Detector> det = cv::linemod::getDefaultLINE();
  std::vector<cv::Point2d> centreOffset;  // template centre minus the feature bbox corner
  std::vector<double> angle;
  void build(const cv::Mat& templ) {
    const cv::Size canvas = rotationCanvas(templ.size(), 1.0, {4096, 4096});
    const cv::Point2d c((templ.cols - 1) / 2.0, (templ.rows - 1) / 2.0);
    const cv::Point2d cc((canvas.width - 1) / 2.0, (canvas.height - 1) / 2.0);
    for (int a = 0; a < 360; ++a) {
      cv::Mat t, m, bgr;
      warpTemplate(templ, {}, c, a, 1.0, canvas, t, m);
      cv::cvtColor(t, bgr, cv::COLOR_GRAY2BGR);
      cv::Rect box;
      if (det->addTemplate({bgr}, "part", m, &box) < 0) continue;
      centreOffset.push_back(cc - cv::Point2d(box.tl()));
      angle.push_back(a);
    }
  }
  std::vector<Match> find(const cv::Mat& image) const {
    // linemod needs sides divisible by T at every level (T = 5, 8): 1024 rows are padded to
    // 1040 (1.6 % more pixels for it).
    cv::Mat padded, bgr;
    cv::copyMakeBorder(image, padded, 0, (80 - image.rows % 80) % 80, 0, (80 - image.cols % 80) % 80,
                       cv::BORDER_REPLICATE);
    cv::cvtColor(padded, bgr, cv::COLOR_GRAY2BGR);
    std::vector<cv::linemod::Match> ms;
    det->match({bgr}, 80.0f, ms);
    std::vector<Match> out;
    if (!ms.empty()) {
      const auto& m = ms.front();
      out.push_back({m.x + centreOffset[m.template_id].x, m.y + centreOffset[m.template_id].y,
                     angle[m.template_id], 1.0, m.similarity / 100.0});
    }
    return out;
  }
};

// cv::matchTemplate of rotated templates over the whole image, without masks (corners of the
// canvas hold replicated border pixels): the fastest form of the plain sweep.
std::vector<Match> unmaskedSweep(const cv::Mat& image, const cv::Mat& templ, double step) {
  const cv::Size canvas = rotationCanvas(templ.size(), 1.0, image.size());
  const cv::Point2d c((templ.cols - 1) / 2.0, (templ.rows - 1) / 2.0);
  double best = -2;
  Match out;
  cv::Mat t, m, r;
  for (double a = 0; a < 360; a += step) {
    warpTemplate(templ, {}, c, a, 1.0, canvas, t, m);
    cv::matchTemplate(image, t, r, cv::TM_CCOEFF_NORMED);
    double v;
    cv::Point loc;
    cv::minMaxLoc(r, nullptr, &v, nullptr, &loc);
    if (v > best) {
      best = v;
      out = {loc.x + (canvas.width - 1) / 2.0, loc.y + (canvas.height - 1) / 2.0, a, 1.0, v};
    }
  }
  return {out};
}

}  // namespace

// A positive count from argv[i], or `fallback` when absent; 0 when malformed.
int countArg(int argc, char** argv, int i, int fallback) {
  if (argc <= i) return fallback;
  char* end = nullptr;
  const long v = std::strtol(argv[i], &end, 10);
  return end != argv[i] && *end == '\0' && v > 0 && v < 100000 ? static_cast<int>(v) : 0;
}

int main(int argc, char** argv) {
  cv::setNumThreads(1);
  const int trials = countArg(argc, argv, 1, 6);
  const int sweepTrials = countArg(argc, argv, 2, 1);
  if (argc > 3 || trials == 0 || sweepTrials == 0) {
    std::fprintf(stderr, "usage: bench_match2d [SCENES (6)] [SWEEP_SCENES (1)]: positive counts\n");
    return 2;
  }
  cv::Mat box = test::loadGray("box.png");
  if (box.empty()) {
    std::fprintf(stderr, "needs Debian's opencv-doc (box.png)\n");
    return 1;
  }
  cv::Mat templ;
  cv::resize(box, templ, {}, 0.5, 0.5, cv::INTER_AREA);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(200, 1080), uy(200, 824), ua(0, 360);
  std::vector<Scene> scenes;
  for (int i = 0; i < trials; ++i) {
    Scene s;
    s.image = test::background({1280, 1024});
    s.truth = {ux(rng), uy(rng), ua(rng), 1.0, 1.0};
    test::paste(s.image, templ, {}, s.truth);
    test::addNoise(s.image, 4.0, 100 + i);
    scenes.push_back(std::move(s));
  }
  std::printf("scene 1280x1024, template %dx%d (box.png at 0.5), %d scenes, 360 degrees, 1 thread\n",
              templ.cols, templ.rows, trials);

  MatchParams sp;
  sp.minScore = 0.7;
  auto shape = ShapeMatcher::create(templ, {}, sp).value();
  MatchParams np;
  np.minScore = 0.7;
  auto ncc = NccMatcher::create(templ, {}, np).value();
  MatchParams xp = np;
  xp.angleStep = 2.0;
  auto sweep = NccMatcher::create(templ, {}, xp).value();
  Linemod lm;
  const double b0 = cpuMs();
  lm.build(templ);
  std::printf("linemod: %zu templates built in %.0f ms\n", lm.angle.size(), cpuMs() - b0);

  Stats sShape{"shape (pyramid)"}, sNcc{"ncc (pyramid)"}, sLm{"cv::linemod, 360 templates"},
      sSweep{"NCC sweep 2 deg, masked (plain)"}, sSweepU{"NCC sweep 2 deg, no mask"},
      sNccSame{"ncc (pyramid), sweep scenes"};
  for (int i = 0; i < trials; ++i) {
    const Scene& s = scenes[i];
    double t = cpuMs();
    auto a = shape.find(s.image).value();
    sShape.add(cpuMs() - t, a, s.truth);
    t = cpuMs();
    auto b = ncc.find(s.image).value();
    sNcc.add(cpuMs() - t, b, s.truth);
    if (i < sweepTrials) sNccSame.add(cpuMs() - t, b, s.truth);
    t = cpuMs();
    auto c = lm.find(s.image);
    sLm.add(cpuMs() - t, c, s.truth);
    if (i < sweepTrials) {
      t = cpuMs();
      auto d = sweep.findExhaustive(s.image).value();
      sSweep.add(cpuMs() - t, d, s.truth);
      t = cpuMs();
      auto e = unmaskedSweep(s.image, templ, 2.0);
      sSweepU.add(cpuMs() - t, e, s.truth);
    }
    std::fflush(stdout);
  }
  const double ref = sShape.ms / sShape.runs;
  std::printf("\n%-34s %13s\n", "method", "mean CPU time, errors of the found, ratio to shape");
  for (const Stats* s : {&sShape, &sNcc, &sLm, &sSweep, &sSweepU}) s->print(ref);
  std::printf("\nncc pyramid vs plain masked sweep on the same %d scene(s): x%.1f faster "
              "(errors %.3f px %.3f deg vs %.3f px %.3f deg)\n",
              sweepTrials, (sSweep.ms / sSweep.runs) / (sNccSame.ms / sNccSame.runs),
              sNccSame.found ? sNccSame.px / sNccSame.found : -1, sNccSame.found ? sNccSame.deg / sNccSame.found : -1,
              sSweep.found ? sSweep.px / sSweep.found : -1, sSweep.found ? sSweep.deg / sSweep.found : -1);
  std::printf("shape vs linemod x%.1f, vs masked sweep x%.0f, vs unmasked sweep x%.0f\n",
              (sLm.ms / sLm.runs) / ref, (sSweep.ms / sSweep.runs) / ref, (sSweepU.ms / sSweepU.runs) / ref);
  return 0;
}
