// The 2-D sorting job: classification of similar parts (the seed's experiment), teach and job
// file round trip, scale optimization, grasp offsets and the robot frame.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>

#include <opencv2/imgcodecs.hpp>

#include "common/angles.h"
#include "common/files.h"
#include "pipeline/match2d/sort2d_job.h"
#include "tests/unit/match2d/parts_sim.h"

namespace pv::match2d {
namespace {
namespace fs = std::filesystem;

fs::path freshDir(const std::string& name) {
  const fs::path d = fs::path(PV_BINARY_DIR) / "test_tmp" / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// Teaches every part type from its own image (one part, 121 x 121 region) into dir/job.yaml.
Sort2dJobSpec teachAll(const fs::path& dir, double minScore = 0.75) {
  Sort2dJobSpec spec;
  for (const std::string& name : test::partNames()) {
    const auto sc = test::makePartScene({name}, 99);
    const auto& t = sc.parts[0];
    auto tm = teachFromImage(sc.image, {cvRound(t.u) - 60, cvRound(t.v) - 60, 121, 121}, spec.segmentation);
    EXPECT_TRUE(tm) << tm.error().message;
    EXPECT_FALSE(tm->mask.empty());
    EXPECT_TRUE(writeImageAtomic(dir / (name + ".png"), tm->templ));
    EXPECT_TRUE(writeImageAtomic(dir / (name + "_mask.png"), tm->mask));
    PartModel m;
    m.name = name;
    m.templatePath = name + ".png";
    m.maskPath = name + "_mask.png";
    m.cog = tm->cog;
    m.minScore = minScore;
    spec.models.push_back(m);
  }
  EXPECT_TRUE(saveJobSpec(dir / "job.yaml", spec));
  return spec;
}

const PartResult* nearest(const std::vector<PartResult>& parts, const test::PartTruth& t) {
  const PartResult* best = nullptr;
  double bd = 10;
  for (const PartResult& p : parts) {
    const double d = std::hypot(p.blob.centroid.x - t.u, p.blob.centroid.y - t.v);
    if (d < bd) { bd = d; best = &p; }
  }
  return best;
}

TEST(Sort2d, SimilarPartsAreToldApartAndUnknownOnesAreNotRecognized) {
  const fs::path dir = freshDir("sort2d_classify");
  teachAll(dir);
  auto job = Sort2dJob::load(dir / "job.yaml");
  ASSERT_TRUE(job) << job.error().message;
  // rows: crank, bracket, spacer, unknown; cols: the same models + not recognized
  std::map<std::string, std::map<std::string, int>> confusion;
  double graspErr = 0;
  int recognized = 0;
  for (unsigned s = 0; s < 8; ++s) {
    const auto sc = test::makePartScene({"crank", "bracket", "spacer", "bracket", "crank", "unknown"}, 500 + s);
    auto parts = job->analyze(sc.image);
    ASSERT_TRUE(parts) << parts.error().message;
    for (const auto& t : sc.parts) {
      const PartResult* p = nearest(*parts, t);
      ASSERT_NE(p, nullptr) << "part not segmented: " << t.model;
      const std::string got = p->model >= 0 ? job->spec().models[p->model].name : "none";
      ++confusion[t.model][got];
      if (p->model >= 0) {
        graspErr += std::hypot(p->grasp.x - t.u, p->grasp.y - t.v);
        ++recognized;
      }
    }
  }
  EXPECT_EQ(confusion["crank"]["crank"], 16);
  EXPECT_EQ(confusion["bracket"]["bracket"], 16);
  EXPECT_EQ(confusion["spacer"]["spacer"], 8);
  EXPECT_EQ(confusion["unknown"]["none"], 8);
  // The grasp (no offset) is the centre of gravity.
  EXPECT_LT(graspErr / recognized, 1.0);
}

TEST(Sort2d, JobFileRoundTripAndErrors) {
  const fs::path dir = freshDir("sort2d_jobfile");
  Sort2dJobSpec spec = teachAll(dir);
  spec.models[1].grasp = {4.5, -2.0, 90.0};
  spec.models[1].scale = 1.25;
  spec.segmentation.threshold = 123;
  spec.tableZ = 12.5;
  ASSERT_TRUE(saveJobSpec(dir / "job.yaml", spec));
  auto back = loadJobSpec(dir / "job.yaml");
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_EQ(back->models.size(), 3u);
  EXPECT_EQ(back->models[1].name, "bracket");
  EXPECT_EQ(back->models[1].grasp, cv::Vec3d(4.5, -2.0, 90.0));
  EXPECT_DOUBLE_EQ(back->models[1].scale, 1.25);
  EXPECT_NEAR(back->models[2].cog->x, spec.models[2].cog->x, 1e-6);
  EXPECT_EQ(back->segmentation.threshold, 123);
  EXPECT_DOUBLE_EQ(back->tableZ, 12.5);
  EXPECT_EQ(back->models[0].maskPath, "crank_mask.png");

  auto text = readTextFile(dir / "job.yaml").value();
  ASSERT_TRUE(writeFileAtomic(dir / "bad.yaml", text + "colour: red\n"));
  auto bad = loadJobSpec(dir / "bad.yaml");
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, Errc::kJob);
  EXPECT_NE(bad.error().message.find("colour"), std::string::npos) << bad.error().message;
  ASSERT_TRUE(writeFileAtomic(dir / "bad2.yaml", "models:\n  - {name: a, template: a.png, min_score: 7}\n"));
  bad = loadJobSpec(dir / "bad2.yaml");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("min_score"), std::string::npos) << bad.error().message;
  ASSERT_TRUE(writeFileAtomic(dir / "bad3.yaml", "models: [ {name: a, template: missing.png} ]\n"));
  auto noTemplate = Sort2dJob::load(dir / "bad3.yaml");
  ASSERT_FALSE(noTemplate);
  EXPECT_NE(noTemplate.error().message.find("missing.png"), std::string::npos);
  ASSERT_TRUE(writeFileAtomic(dir / "bad4.yaml", "models: [ {name: a, template: a.png\n"));
  EXPECT_FALSE(loadJobSpec(dir / "bad4.yaml"));  // malformed YAML, no crash
}

TEST(Sort2d, ScaleOptimizationFindsTheImageScale) {
  const auto teach = test::makePartScene({"bracket"}, 99);
  const auto& t = teach.parts[0];
  SegmentationParams seg;
  auto tm = teachFromImage(teach.image, {cvRound(t.u) - 60, cvRound(t.v) - 60, 121, 121}, seg);
  ASSERT_TRUE(tm);
  std::vector<cv::Mat> samples;
  for (unsigned s = 0; s < 3; ++s) samples.push_back(test::makePartScene({"bracket"}, 40 + s, 1.2).image);
  auto opt = optimizeScale(tm->templ, tm->mask, samples, seg, 0.8, 1.6, 0.05, 4.0);
  ASSERT_TRUE(opt) << opt.error().message;
  EXPECT_EQ(opt->perImage.size(), 3u);
  EXPECT_NEAR(opt->scale, 1.2, 0.03);
  EXPECT_FALSE(optimizeScale(tm->templ, tm->mask, {cv::Mat(50, 50, CV_8U, cv::Scalar(0))}, seg, 0.8, 1.6, 0.05, 4));
}

TEST(Sort2d, GraspOffsetAndRobotFrame) {
  const fs::path dir = freshDir("sort2d_robot");
  Sort2dJobSpec spec = teachAll(dir);
  spec.models[2].grasp = {20.0, 0.0, 90.0};  // spacer: 20 template px along its x axis
  PlaneCalibration plane;
  plane.xy = cv::Matx23d(0.5, 0, 100, 0, -0.5, 300);  // mm = affine(u, v)
  plane.pairs = 6;
  ASSERT_TRUE(savePlaneCalibration(dir / "plane.yaml", plane));
  spec.planeCalibration = "plane.yaml";
  spec.tableZ = 5;
  ASSERT_TRUE(saveJobSpec(dir / "job.yaml", spec));
  auto job = Sort2dJob::load(dir / "job.yaml");
  ASSERT_TRUE(job) << job.error().message;
  const auto sc = test::makePartScene({"crank", "spacer"}, 77);
  std::vector<Detection> dets;
  ASSERT_TRUE(job->detect(sc.image, dets));
  ASSERT_EQ(dets.size(), 2u);
  auto parts = job->analyze(sc.image).value();
  for (const Detection& d : dets) {
    const auto& t = sc.parts[d.model == "crank" ? 0 : 1];
    EXPECT_EQ(d.modelIndex, d.model == "crank" ? 0 : 2);
    EXPECT_DOUBLE_EQ(d.z, 5);
    if (d.model == "crank") {
      EXPECT_NEAR(d.x, 0.5 * t.u + 100, 0.5);
      EXPECT_NEAR(d.y, -0.5 * t.v + 300, 0.5);
    } else {
      // 20 px from the centre of gravity, turned with the part; the gripper turned by 90 deg.
      EXPECT_NEAR(std::hypot(d.u - t.u, d.v - t.v), 20.0, 1.0);
      const PartResult* p = nearest(parts, t);
      ASSERT_NE(p, nullptr);
      EXPECT_NEAR(wrapAngleDeg(p->graspAngle - p->pose.angle), 90.0, 1e-9);
      EXPECT_NEAR(d.x, 0.5 * d.u + 100, 1e-6);
    }
  }
}

}  // namespace
}  // namespace pv::match2d

#include "pipeline/match2d/sort2d_stages.h"

namespace pv::match2d {
namespace {

TEST(Sort2d, DaemonStagesFillTheSlotFromTheGrayImage) {
  const fs::path dir = freshDir("sort2d_stages");
  teachAll(dir);
  JobConfig jc;
  jc.name = "sorting";
  jc.mode = JobMode::kSort2d;
  jc.sort2d = dir / "job.yaml";
  auto stages = createSort2dStages(jc);
  ASSERT_TRUE(stages) << stages.error().message;
  EXPECT_EQ((*stages)->job(), "sorting");
  SceneSlot slot;
  const auto sc = test::makePartScene({"spacer", "unknown", "crank"}, 31);
  slot.gray = sc.image;
  ASSERT_TRUE((*stages)->range(slot));
  ASSERT_TRUE((*stages)->extract(slot));
  ASSERT_TRUE((*stages)->position(slot));
  ASSERT_EQ(slot.objects.size(), 2u);
  for (const Detection& d : slot.objects) EXPECT_TRUE(d.model == "spacer" || d.model == "crank");
  jc.sort2d = dir / "missing.yaml";
  auto bad = createSort2dStages(jc);
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, Errc::kJob);
  jc.mode = JobMode::kDepalletize;
  EXPECT_FALSE(createSort2dStages(jc));
}

}  // namespace
}  // namespace pv::match2d
