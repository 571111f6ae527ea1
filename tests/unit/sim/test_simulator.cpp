#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "common/angles.h"
#include "config/calibration.h"
#include "config/cell_config.h"
#include "pipeline/scene_bundle.h"
#include "tools/sim/raycast.h"
#include "tools/sim/rng.h"
#include "tools/sim/simulator.h"

namespace pv::sim {
namespace {
namespace fs = std::filesystem;

fs::path freshDir(const std::string& name) {
  const fs::path dir = fs::path(PV_BINARY_DIR) / ("test_sim_" + name);
  fs::remove_all(dir);
  return dir;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

CellSimulator makeSim(int width = 1280, std::uint64_t seed = 1) {
  SimulatorOptions o;
  o.seed = seed;
  o.rig.imageSize = cv::Size(width, width * 4 / 5);
  auto sim = CellSimulator::create(o);
  EXPECT_TRUE(sim) << sim.error().message;
  return std::move(*sim);
}

TEST(SimPattern, AutocorrelationOfA16x16WindowHasOneSharpPeak) {
  const CellSimulator sim = makeSim(320);
  cv::Mat pattern;
  sim.pattern().convertTo(pattern, CV_32F);
  ASSERT_GE(pattern.cols, 64);
  const double lit = cv::countNonZero(sim.pattern()) / static_cast<double>(pattern.total());
  EXPECT_NEAR(lit, 0.5, 0.05);
  Rng rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const cv::Point at(rng.uniformInt(0, pattern.cols - 16), rng.uniformInt(0, pattern.rows - 16));
    const cv::Mat window = pattern(cv::Rect(at, cv::Size(16, 16)));
    cv::Mat corr;
    cv::matchTemplate(pattern, window, corr, cv::TM_CCOEFF_NORMED);
    double peak;
    cv::Point peakAt;
    cv::minMaxLoc(corr, nullptr, &peak, nullptr, &peakAt);
    EXPECT_EQ(peakAt, at);
    EXPECT_NEAR(peak, 1.0, 1e-4);
    corr.at<float>(at) = -1;  // the origin of the autocorrelation map
    double second;
    cv::minMaxLoc(corr, nullptr, &second);
    EXPECT_LT(second, 0.5) << "window at " << at;
  }
}

TEST(SimRaycast, TileCasterAgreesWithTheBruteForceReference) {
  const CellSimulator sim = makeSim(320);
  for (int index = 0; index < 3; ++index) {
    const SimScene s = sim.scene(index);
    std::vector<PreparedBox> boxes;
    for (const auto& b : s.boxes) boxes.emplace_back(b.solid);
    const CameraModel& cam = sim.rig().left;
    const TileCaster caster(boxes, cam, 8);
    Rng rng(index);
    int onBoxes = 0;
    for (int k = 0; k < 20000; ++k) {
      const double u = rng.uniform(-0.5, cam.size.width - 0.5), v = rng.uniform(-0.5, cam.size.height - 0.5);
      const cv::Vec3d d = cam.rayThrough(u, v);
      const Hit fast = caster.cast(cam.centre, d, static_cast<int>(std::lround(u)), static_cast<int>(std::lround(v)));
      const Hit ref = castAll(boxes, cam.centre, d);
      ASSERT_EQ(fast.box, ref.box) << "ray through " << u << "," << v;
      ASSERT_EQ(fast.face, ref.face);
      ASSERT_DOUBLE_EQ(fast.t, ref.t);
      onBoxes += ref.box >= 0;
    }
    EXPECT_GT(onBoxes, 2000);
  }
}

TEST(SimCamera, UndistortInvertsDistortExactly) {
  const CellSimulator sim = makeSim(320);
  const auto& d = sim.rig().left.dist;
  Rng rng(3);
  for (int k = 0; k < 1000; ++k) {
    const cv::Point2d p(rng.uniform(-0.45, 0.45), rng.uniform(-0.38, 0.38));
    const cv::Point2d back = undistortNormalized(distortNormalized(p, d), d);
    ASSERT_NEAR(back.x, p.x, 1e-12);
    ASSERT_NEAR(back.y, p.y, 1e-12);
  }
}

TEST(SimDataset, SameSeedGivesByteIdenticalFiles) {
  const fs::path a = freshDir("det_a"), b = freshDir("det_b"), c = freshDir("det_c");
  ASSERT_TRUE(makeSim(320, 5).writeDataset(a, 3));
  ASSERT_TRUE(makeSim(320, 5).writeDataset(b, 3));
  ASSERT_TRUE(makeSim(320, 6).writeDataset(c, 1));
  for (const char* f : {"stereo.yaml", "cell.yaml"}) EXPECT_EQ(slurp(a / f), slurp(b / f)) << f;
  for (int i = 0; i < 3; ++i)
    for (const char* f : {"left.png", "right.png", "gray.png", "meta.json", "truth.json"}) {
      const fs::path rel = fs::path(sceneDirName(i, 3)) / f;
      const std::string bytes = slurp(a / rel);
      EXPECT_FALSE(bytes.empty()) << rel;
      EXPECT_EQ(bytes, slurp(b / rel)) << rel;
    }
  EXPECT_NE(slurp(a / "scene_0000/left.png"), slurp(c / "scene_0000/left.png"));
  // A scene does not depend on which others are rendered with it.
  const SceneBundle alone = makeSim(320, 5).render(2);
  auto loaded = loadSceneBundle(a / "scene_0002");
  ASSERT_TRUE(loaded) << loaded.error().message;
  EXPECT_EQ(cv::norm(alone.left, loaded->left, cv::NORM_INF), 0);
  EXPECT_EQ(cv::norm(alone.gray, loaded->gray, cv::NORM_INF), 0);
}

TEST(SimDataset, FilesLoadThroughTheProductLoaders) {
  const CellSimulator sim = makeSim(320);
  const fs::path dir = freshDir("loaders");
  ASSERT_TRUE(sim.writeDataset(dir, 2));
  auto cell = loadCellConfig(dir / "cell.yaml");
  ASSERT_TRUE(cell) << cell.error().message;
  ASSERT_EQ(cell->models.size(), 3u);
  EXPECT_EQ(cell->models[0].name, "box600");
  EXPECT_EQ(cell->models[0].sizeMm, cv::Vec3d(600, 400, 150));
  EXPECT_EQ(cell->range.numDisparities, sim.rangeParams().numDisparities);
  EXPECT_EQ(cell->range.minDisparity, sim.rangeParams().minDisparity);
  auto calib = loadCalibration(cell->calibrationPath);
  ASSERT_TRUE(calib) << calib.error().message;
  EXPECT_EQ(calib->imageSize, cv::Size(320, 256));
  EXPECT_LT(cv::norm(cv::Mat(calib->K1), cv::Mat(sim.calibration().K1), cv::NORM_INF), 1e-12);
  EXPECT_LT(cv::norm(calib->D2, sim.calibration().D2, cv::NORM_INF), 1e-15);
  EXPECT_LT(cv::norm(cv::Mat(calib->cameraToRobot), cv::Mat(sim.calibration().cameraToRobot), cv::NORM_INF), 1e-12);
  // Not an already rectified pair: the cameras converge and the lenses distort.
  EXPECT_GT(cv::norm(cv::Mat(calib->R) - cv::Mat(cv::Matx33d::eye())), 0.1);
  EXPECT_GT(std::abs(calib->D1.at<double>(0)), 0.01);
  EXPECT_NEAR(cv::norm(calib->T), 665, 5);
  for (int i = 0; i < 2; ++i) {
    auto b = loadSceneBundle(dir / sceneDirName(i, 2));
    ASSERT_TRUE(b) << b.error().message;
    EXPECT_EQ(b->left.size(), calib->imageSize);
    EXPECT_EQ(b->left.type(), CV_8UC1);
    ASSERT_TRUE(b->truth);
    ASSERT_TRUE(b->meta);
    EXPECT_EQ((*b->meta)["projector"]["gray"], "off");
    const auto& t = *b->truth;
    const auto want = sim.truth(sim.scene(i));
    ASSERT_EQ(t.size(), want.size());
    for (size_t k = 0; k < t.size(); ++k) {
      EXPECT_TRUE(cell->findModel(t[k].model)) << t[k].model;
      EXPECT_DOUBLE_EQ(t[k].x, want[k].x);
      EXPECT_DOUBLE_EQ(t[k].rz, want[k].rz);
    }
  }
}

TEST(SimTruth, ListsExactlyTheVisibleBoxesOfTheHighestLayer) {
  const CellSimulator sim = makeSim(1280);
  int scenesWithTruth = 0, empties = 0, rotated = 0;
  for (int i = 0; i < 150; ++i) {
    const SimScene s = sim.scene(i);
    const auto truth = sim.truth(s);
    int topLayer = -1;
    double highestTop = 0;
    for (const auto& b : s.boxes)
      if (!b.model.empty()) {
        topLayer = std::max(topLayer, b.layer);
        highestTop = std::max(highestTop, b.solid.top());
      }
    if (s.model.empty()) {
      ++empties;
      EXPECT_EQ(topLayer, -1);
      EXPECT_TRUE(truth.empty());
      continue;
    }
    const ModelConfig* model = nullptr;
    for (const auto& m : sim.models())
      if (m.name == s.model) model = &m;
    ASSERT_TRUE(model);
    int topCount = 0;
    for (const auto& b : s.boxes) topCount += (b.layer == topLayer);
    EXPECT_LE(truth.size(), static_cast<size_t>(topCount));
    EXPECT_GE(truth.size() + 2, static_cast<size_t>(topCount)) << "top boxes should rarely leave the view";
    scenesWithTruth += !truth.empty();
    const double layerTop = kPalletHeightMm + (topLayer + 1) * model->sizeMm[2];
    for (const auto& t : truth) {
      EXPECT_EQ(t.model, s.model);
      EXPECT_GT(t.rz, -90.0);
      EXPECT_LE(t.rz, 90.0);
      EXPECT_NEAR(t.z, layerTop, 0.012 * (topLayer + 1) * model->sizeMm[2] + 1e-9);
      EXPECT_GE(t.z, highestTop - 0.021 * (topLayer + 1) * model->sizeMm[2]);
      EXPECT_LT(std::hypot(t.x, t.y), 800);
      if (std::abs(t.rz) > 45) ++rotated;
      for (const auto* cam : {&sim.rig().left, &sim.rig().right}) {
        bool front = false;
        const cv::Point2d uv = cam->project({t.x, t.y, t.z}, &front);
        EXPECT_TRUE(front);
        EXPECT_TRUE(uv.inside(cv::Rect2d(0, 0, cam->size.width, cam->size.height)));
      }
    }
    // Boxes of one layer never overlap.
    for (size_t a = 0; a < s.boxes.size(); ++a)
      for (size_t b = a + 1; b < s.boxes.size(); ++b)
        if (!s.boxes[a].model.empty() && s.boxes[a].layer == s.boxes[b].layer) {
          EXPECT_FALSE(footprintsOverlap(s.boxes[a].solid, s.boxes[b].solid, 0.01)) << "scene " << i;
        }
  }
  EXPECT_GT(scenesWithTruth, 120);
  EXPECT_GE(empties, 1);
  EXPECT_GT(rotated, 10);
}

TEST(SimScene, PlaneSceneIsSeenAtItsHeightEverywhere) {
  const CellSimulator sim = makeSim(320);
  const SimScene s = sim.planeScene(700);
  std::vector<PreparedBox> boxes;
  for (const auto& b : s.boxes) boxes.emplace_back(b.solid);
  const CameraModel& cam = sim.rig().right;
  for (int v = 0; v < cam.size.height; v += 17)
    for (int u = 0; u < cam.size.width; u += 17) {
      const cv::Vec3d d = cam.rayThrough(u, v);
      const Hit h = castAll(boxes, cam.centre, d);
      ASSERT_EQ(h.box, 0);
      ASSERT_EQ(h.face, kTop);
      EXPECT_NEAR(cam.centre[2] + h.t * d[2], 700, 1e-9);
    }
  const cv::Mat points = sim.surfacePoints(s);
  ASSERT_EQ(points.size(), sim.calibration().imageSize);
  const cv::Matx44d& H = sim.calibration().cameraToRobot;
  for (int v = 0; v < points.rows; v += 13)
    for (int u = 0; u < points.cols; u += 13) {
      const cv::Vec3f p = points.at<cv::Vec3f>(v, u);
      const cv::Vec4d r = H * cv::Vec4d(p[0], p[1], p[2], 1);
      ASSERT_NEAR(r[2], 700, 0.01) << u << "," << v;
    }
  const SceneBundle b = sim.render(s);
  ASSERT_TRUE(b.truth);
  EXPECT_TRUE(b.truth->empty());
  cv::Scalar mean, sd;
  cv::meanStdDev(b.left, mean, sd);
  EXPECT_GT(sd[0], 15) << "the dots make the surface textured";
}

TEST(SimModels, NamesAndCustomSizes) {
  auto m = modelsFromNames({"box400", "crate:500x350x250"});
  ASSERT_TRUE(m) << m.error().message;
  ASSERT_EQ(m->size(), 2u);
  EXPECT_EQ((*m)[1].sizeMm, cv::Vec3d(500, 350, 250));
  EXPECT_FALSE(modelsFromNames({"box999"}));
  EXPECT_FALSE(modelsFromNames({"x:10x10"}));
  EXPECT_FALSE(modelsFromNames({"box400", "box400"}));
}

}  // namespace
}  // namespace pv::sim

namespace pv::sim {
namespace {

// Where the projector cannot see the floor (behind a tall box) no dots land; elsewhere they do.
TEST(SimProjector, TallBoxCastsADotFreeShadow) {
  SimulatorOptions o;
  o.rig.imageSize = cv::Size(640, 512);
  o.render.noise = false;
  o.render.blur = false;
  auto sim = CellSimulator::create(o);
  ASSERT_TRUE(sim) << sim.error().message;
  SimScene s;
  SimBox tower;
  tower.solid.centre = {-450, 0};
  tower.solid.size = cv::Vec3d(300, 300, 900);
  tower.material = Material::kMatte;
  s.boxes.push_back(tower);
  s.floorAlbedo = 0.5f;
  SimScene dark = s;
  dark.lighting.projectorGain = 0;
  const cv::Mat on = sim->render(s).left, off = sim->render(dark).left;
  cv::Mat dots;
  cv::absdiff(on, off, dots);
  const cv::Mat points = sim->surfacePoints(s);
  const cv::Matx44d& H = sim->calibration().cameraToRobot;
  const CameraModel& proj = sim->rig().projector;
  std::vector<PreparedBox> boxes{PreparedBox(tower.solid)};
  auto shadowed = [&](const cv::Vec3d& p) {  // the projector's ray to p hits the tower first
    const cv::Vec3d d = p - proj.centre;
    return castAll(boxes, proj.centre, d).t < 1 - 1e-6;
  };
  int inShadow = 0, lit = 0;
  double litSum = 0;
  auto floorAt = [&](int u, int v) {
    const cv::Vec3f c = points.at<cv::Vec3f>(std::clamp(v, 0, points.rows - 1), std::clamp(u, 0, points.cols - 1));
    return H * cv::Vec4d(c[0], c[1], c[2], 1);
  };
  for (int v = 0; v < points.rows; v += 3)
    for (int u = 0; u < points.cols; u += 3) {
      const cv::Vec4d r = floorAt(u, v);
      bool floorAround = true;  // the whole pixel sees the floor, not the tower's outline
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du) floorAround = floorAround && std::abs(floorAt(u + du, v + dv)[2]) < 1e-3;
      if (!floorAround) continue;
      const cv::Vec3d p(r[0], r[1], 0);
      // Keep away from the shadow's border.
      bool all = true, none = true;
      for (double dx : {-15.0, 15.0})
        for (double dy : {-15.0, 15.0}) {
          const bool sh = shadowed(p + cv::Vec3d(dx, dy, 0));
          all = all && sh;
          none = none && !sh;
        }
      if (all) {
        ++inShadow;
        EXPECT_LE(dots.at<uchar>(v, u), 1) << "dot in the shadow at " << u << "," << v;
      } else if (none) {
        ++lit;
        litSum += dots.at<uchar>(v, u);
      }
    }
  EXPECT_GT(inShadow, 200);
  ASSERT_GT(lit, 1000);
  EXPECT_GT(litSum / lit, 10);
}

}  // namespace
}  // namespace pv::sim
