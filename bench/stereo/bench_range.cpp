// Range stage benchmark on simulated scenes: cv::StereoBM vs cv::StereoSGBM, the three
// downsampling variants and grid widths 160..480; time per step, valid ratio and depth
// error on the top faces against truth.json. Peer in the same run: the plain OpenCV path
// (full-resolution remap, StereoBM at full resolution, reprojectImageTo3D).
//
//   bench_range [--dataset DIR] [--scenes N] [--seed S] [--threads T] [--quick]
// Without --dataset the scenes are rendered in memory by the cell simulator.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "config/calibration.h"
#include "config/cell_config.h"
#include "pipeline/scene_bundle.h"
#include "pipeline/stereo/range.h"
#include "tests/unit/stereo/top_faces.h"
#include "tools/sim/simulator.h"

namespace {

using namespace pv;

struct Scene {
  cv::Mat left, right;
  std::vector<TruthObject> truth;
};

struct Variant {
  StereoMatcherKind matcher;
  Downsample downsample;
  int width;
  int block;
};

struct Summary {
  double rectify = 0, match = 0, filter = 0, points = 0, total = 0;  // median CPU ms of the calling thread
  double wall = 0;                                                    // median wall ms
  double gridValid = 0, faceValid = 0, cellRms = 0, medianAbs = 0, planeAbs = 0, planeMax = 0, within5 = 0;
  double outlierRatio = 0;
  int faces = 0;
};

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// The true-disparity range of the cell's range section (given at its width), scaled.
RangeParams paramsFor(const RangeParams& cell, const Variant& v) {
  RangeParams p = cell;
  p.matcher = v.matcher;
  p.downsample = v.downsample;
  p.width = v.width;
  p.blockSize = v.block;
  if (cell.numDisparities > 0) {
    const double s = static_cast<double>(v.width) / cell.width;
    const int lo = static_cast<int>(std::floor(cell.minDisparity * s));
    const int hi = static_cast<int>(std::ceil((cell.minDisparity + cell.numDisparities) * s));
    p.minDisparity = lo;
    p.numDisparities = (hi - lo + 15) / 16 * 16;
  }
  return p;
}

void accumulateFaces(const std::vector<faces::FaceStats>& fs, Summary& s, std::vector<double>& planeErrs,
                     double& cells, double& valid, double& outliers, std::vector<double>& rms,
                     std::vector<double>& medians) {
  for (const auto& f : fs) {
    cells += f.cells, valid += f.valid, outliers += f.outliers;
    if (f.valid < 10) continue;
    planeErrs.push_back(std::abs(f.planeErr));
    rms.push_back(f.rmsErr);
    medians.push_back(std::abs(f.medianErr));
    ++s.faces;
  }
}

Summary runVariant(const StereoCalibration& calib, const RangeParams& cell, const std::vector<ModelConfig>& models,
                   const std::vector<Scene>& scenes, const Variant& v) {
  Summary s;
  auto stage = RangeStage::create(calib, paramsFor(cell, v));
  if (!stage) {
    std::fprintf(stderr, "variant skipped: %s\n", stage.error().describe().c_str());
    return s;
  }
  RangeImage r;
  std::vector<double> tr, tm, tf, tp, tt, tw, gv, planeErrs, rms, medians;
  double cells = 0, valid = 0, outliers = 0;
  for (const Scene& sc : scenes) {
    for (int rep = 0; rep < 3; ++rep) {  // the first call allocates; time the later ones
      if (auto ok = stage->compute(sc.left, sc.right, r); !ok) {
        std::fprintf(stderr, "%s\n", ok.error().describe().c_str());
        return s;
      }
      if (rep == 0) continue;
      const RangeTimings& t = stage->lastTimings();
      tr.push_back(t.rectify.cpuMs), tm.push_back(t.match.cpuMs), tf.push_back(t.filter.cpuMs);
      tp.push_back(t.points.cpuMs), tt.push_back(t.totalCpuMs()), tw.push_back(t.totalWallMs());
    }
    gv.push_back(r.validRatio);
    accumulateFaces(faces::measure(r, calib, sc.truth, models), s, planeErrs, cells, valid, outliers, rms, medians);
  }
  s.rectify = median(tr), s.match = median(tm), s.filter = median(tf), s.points = median(tp), s.total = median(tt);
  s.wall = median(tw);
  s.gridValid = median(gv);
  s.faceValid = cells > 0 ? valid / cells : 0;
  s.outlierRatio = valid > 0 ? outliers / valid : 0;
  s.cellRms = median(rms);
  s.medianAbs = median(medians);
  s.planeAbs = 0;
  for (double e : planeErrs) s.planeAbs += e / planeErrs.size(), s.planeMax = std::max(s.planeMax, e);
  s.within5 = planeErrs.empty() ? 0
                                : std::count_if(planeErrs.begin(), planeErrs.end(), [](double e) { return e <= 5; }) /
                                      static_cast<double>(planeErrs.size());
  return s;
}

// The plain OpenCV path at full resolution: what the range stage is measured against.
Summary runPeer(const StereoCalibration& calib, const RangeParams& cell, const std::vector<ModelConfig>& models,
                const std::vector<Scene>& scenes) {
  Summary s;
  const cv::Size size = calib.imageSize;
  // Same rectification geometry as the stage at full width.
  RangeParams p = paramsFor(cell, {StereoMatcherKind::kBlock, Downsample::kRemapThenArea, size.width, 21});
  auto rect = computeRectification(calib, size.width);
  auto search = chooseDisparitySearch(*rect, p);
  applyDisparityOffset(*rect, search->offset);
  const RectifyMaps maps = buildRectifyMaps(calib, *rect, Downsample::kRemapThenArea, CV_16SC2);
  auto bm = cv::StereoBM::create(search->numDisparities, 21);
  bm->setMinDisparity(search->minDisparity);
  bm->setDisp12MaxDiff(1);
  bm->setSpeckleWindowSize(200);
  bm->setSpeckleRange(16);
  cv::Mat Q = (cv::Mat_<double>(4, 4) << 1, 0, 0, -rect->P1(0, 2), 0, 1, 0, -rect->P1(1, 2), 0, 0, 0,
               rect->P1(0, 0), 0, 0, 1 / rect->baselineMm, search->offset / rect->baselineMm);
  std::vector<double> tr, tm, tp, tt, tw, gv, planeErrs, rms, medians;
  double cells = 0, valid = 0, outliers = 0;
  cv::Mat rl, rr, d16, df, xyz;
  for (const Scene& sc : scenes) {
    const StepTimer all, rectifyTimer;
    cv::remap(sc.left, rl, maps.left1, maps.left2, cv::INTER_LINEAR);
    cv::remap(sc.right, rr, maps.right1, maps.right2, cv::INTER_LINEAR);
    const StepTime rt = rectifyTimer.elapsed();
    const StepTimer matchTimer;
    bm->compute(rl, rr, d16);
    const StepTime mt = matchTimer.elapsed();
    const StepTimer pointsTimer;
    d16.convertTo(df, CV_32F, 1.0 / 16);
    cv::reprojectImageTo3D(df, xyz, Q, true, CV_32F);
    const StepTime pt = pointsTimer.elapsed(), at = all.elapsed();
    tr.push_back(rt.cpuMs), tm.push_back(mt.cpuMs), tp.push_back(pt.cpuMs), tt.push_back(at.cpuMs);
    tw.push_back(at.wallMs);
    // The same RangeImage view so the same face measurement applies.
    RangeImage r;
    r.points.create(size, CV_32FC3);
    const cv::Matx33f back(rect->R1.t());
    int nValid = 0;
    for (int y = 0; y < size.height; ++y)
      for (int x = 0; x < size.width; ++x) {
        const short d = d16.at<short>(y, x);
        cv::Vec3f& q = r.points.at<cv::Vec3f>(y, x);
        if (d < search->minDisparity * 16) {
          q = cv::Vec3f(NAN, NAN, NAN);
          continue;
        }
        q = back * xyz.at<cv::Vec3f>(y, x);
        ++nValid;
      }
    r.R1 = rect->R1, r.P1 = rect->P1, r.P1Low = rect->P1Low;
    gv.push_back(static_cast<double>(nValid) / size.area());
    accumulateFaces(faces::measure(r, calib, sc.truth, models), s, planeErrs, cells, valid, outliers, rms, medians);
  }
  s.rectify = median(tr), s.match = median(tm), s.points = median(tp), s.total = median(tt);
  s.wall = median(tw);
  s.gridValid = median(gv);
  s.faceValid = cells > 0 ? valid / cells : 0;
  s.outlierRatio = valid > 0 ? outliers / valid : 0;
  s.cellRms = median(rms), s.medianAbs = median(medians);
  for (double e : planeErrs) s.planeAbs += e / planeErrs.size(), s.planeMax = std::max(s.planeMax, e);
  s.within5 = planeErrs.empty() ? 0
                                : std::count_if(planeErrs.begin(), planeErrs.end(), [](double e) { return e <= 5; }) /
                                      static_cast<double>(planeErrs.size());
  return s;
}

void printRow(const std::string& name, const Summary& s, double peerTotal) {
  std::printf("| %-28s | %6.2f | %6.2f | %6.2f | %6.2f | %7.2f | %7.2f | %6.1f | %5.3f | %5.3f | %6.2f | %6.2f | %6.2f | %6.2f | %5.3f "
              "| %6.4f |\n",
              name.c_str(), s.rectify, s.match, s.filter, s.points, s.total, s.wall, peerTotal / std::max(s.total, 1e-9),
              s.gridValid, s.faceValid, s.cellRms, s.medianAbs, s.planeAbs, s.planeMax, s.within5, s.outlierRatio);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  std::string dataset;
  int count = 8, threads = -1;
  uint64_t seed = 1;
  bool quick = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string { return i + 1 < argc ? argv[++i] : ""; };
    if (a == "--dataset") dataset = next();
    else if (a == "--scenes") count = std::atoi(next().c_str());
    else if (a == "--seed") seed = std::strtoull(next().c_str(), nullptr, 10);
    else if (a == "--threads") threads = std::atoi(next().c_str());
    else if (a == "--quick") quick = true;
    else {
      std::fprintf(stderr, "usage: bench_range [--dataset DIR] [--scenes N] [--seed S] [--threads T] [--quick]\n");
      return 2;
    }
  }
  if (threads >= 0) cv::setNumThreads(threads);
  StereoCalibration calib;
  RangeParams cell;
  std::vector<ModelConfig> models;
  std::vector<Scene> scenes;
  if (!dataset.empty()) {
    auto cfg = loadCellConfig(std::filesystem::path(dataset) / "cell.yaml");
    if (!cfg) return std::fprintf(stderr, "%s\n", cfg.error().describe().c_str()), 1;
    auto c = loadCalibration(cfg->calibrationPath);
    if (!c) return std::fprintf(stderr, "%s\n", c.error().describe().c_str()), 1;
    calib = *c, cell = cfg->range, models = cfg->models;
    for (int i = 0; i < count; ++i) {
      auto b = loadSceneBundle(std::filesystem::path(dataset) / sim::sceneDirName(i, count));
      if (!b) break;
      scenes.push_back({b->left, b->right, b->truth.value_or(std::vector<TruthObject>{})});
    }
  } else {
    sim::SimulatorOptions o;
    o.seed = seed;
    auto s = sim::CellSimulator::create(o);
    if (!s) return std::fprintf(stderr, "%s\n", s.error().describe().c_str()), 1;
    calib = s->calibration(), cell = s->rangeParams(), models = s->models();
    for (int i = 0; i < count; ++i) {
      SceneBundle b = s->render(i);
      scenes.push_back({b.left, b.right, b.truth.value_or(std::vector<TruthObject>{})});
    }
  }
  size_t faceCount = 0;
  for (const auto& s : scenes) faceCount += s.truth.size();
  std::printf("%zu scenes, %zu top faces, %dx%d images, OpenCV threads %d\n\n", scenes.size(), faceCount,
              calib.imageSize.width, calib.imageSize.height, cv::getNumThreads());
  std::printf("CPU ms of the calling thread per step (the whole work when --threads 0), wall ms of the stage, peer/x = "
              "peer CPU / variant CPU; errors on the top faces (robot z vs truth.json)\n\n");
  std::printf("| variant | rectify | match | filter | points | total CPU ms | wall ms | peer/x | grid valid | face valid "
              "| cell rms mm | median |err| mm | plane |err| mm | max plane |err| | faces plane <= 5 mm | outliers |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  const Summary peer = runPeer(calib, cell, models, scenes);
  printRow("peer: full-res remap+BM21", peer, peer.total);
  std::vector<Variant> variants;
  const std::vector<int> widths = quick ? std::vector<int>{320} : std::vector<int>{160, 240, 320, 480};
  for (int w : widths)
    for (auto m : {StereoMatcherKind::kBlock, StereoMatcherKind::kSemiGlobal})
      for (auto d : {Downsample::kAreaThenRemap, Downsample::kRemapLowRes, Downsample::kRemapThenArea})
        variants.push_back({m, d, w, m == StereoMatcherKind::kBlock ? 9 : 5});
  if (!quick)
    for (int b : {5, 7, 11, 15}) variants.push_back({StereoMatcherKind::kBlock, Downsample::kAreaThenRemap, 320, b});
  for (const Variant& v : variants) {
    const std::string name = matcherName(v.matcher) + std::to_string(v.block) + " " + downsampleName(v.downsample) +
                             " w" + std::to_string(v.width);
    printRow(name, runVariant(calib, cell, models, scenes, v), peer.total);
  }
  return 0;
}
