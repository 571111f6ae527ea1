// The single-camera cell (2-D sorting): `cameras:` with only `left:`, sort2d jobs only, no
// stereo calibration or box models needed; a depalletize job there is an error naming the
// job and the key.
#include <gtest/gtest.h>

#include "config/cell_config.h"

namespace pv {
namespace {

const char* kSorting = R"(cameras:
  left: {driver: v4l2, id: /dev/video0}
jobs:
  - {name: sort, mode: sort2d, sort2d: parts/job.yaml}
  - name: sort_small
    mode: sort2d
    sort2d: /srv/small/job.yaml
)";

std::string errorOf(const std::string& yaml) {
  auto r = parseCellConfig(yaml, "/cells/b/cell.yaml");
  EXPECT_FALSE(r) << "expected an error for:\n" << yaml;
  if (r) return "";
  EXPECT_EQ(r.error().code, Errc::kConfig);
  return r.error().message;
}

}  // namespace

TEST(SingleCameraCell, OnlyLeftWithSort2dJobsLoadsWithoutCalibrationOrModels) {
  auto r = parseCellConfig(kSorting, "/cells/b/cell.yaml");
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_TRUE(r->cameras);
  EXPECT_TRUE(r->cameras->single);
  EXPECT_EQ(r->cameras->left.driver, "v4l2");
  EXPECT_EQ(r->cameras->left.id, "/dev/video0");
  EXPECT_TRUE(r->cameras->right.driver.empty());
  EXPECT_TRUE(r->calibrationPath.empty());
  EXPECT_TRUE(r->models.empty());
  EXPECT_FALSE(r->needsStereo());
  ASSERT_EQ(r->jobs.size(), 2u);
  EXPECT_EQ(r->jobs[0].sort2d, "/cells/b/parts/job.yaml");
  EXPECT_EQ(r->jobs[1].sort2d, "/srv/small/job.yaml");
}

TEST(SingleCameraCell, AStereoCellIsStillAPair) {
  auto r = parseCellConfig(std::string(kSorting).replace(std::string(kSorting).find("jobs:"), 0,
                                                         "  right: {driver: v4l2, id: /dev/video2}\n"),
                           "/cells/b/cell.yaml");
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_FALSE(r->cameras->single);
  EXPECT_EQ(r->cameras->right.id, "/dev/video2");
}

TEST(SingleCameraCell, ADepalletizeJobIsAnErrorNamingTheJobAndTheKey) {
  std::string yaml = std::string("calibration: stereo.yaml\nmodels: [{name: box, size_mm: [600, 400, 150]}]\n") +
                     kSorting + "  - {name: pallet, mode: depalletize}\n";
  const std::string msg = errorOf(yaml);
  EXPECT_NE(msg.find("/cells/b/cell.yaml, line 10"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'jobs[2].mode'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("job 'pallet'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'right'"), std::string::npos) << msg;
  // mode left out means depalletize, too
  yaml.replace(yaml.find(", mode: depalletize"), std::string(", mode: depalletize").size(), "");
  EXPECT_NE(errorOf(yaml).find("job 'pallet'"), std::string::npos);
}

TEST(SingleCameraCell, WithoutJobsTheDefaultDepalletizeJobIsAnError) {
  const std::string msg = errorOf(
      "calibration: stereo.yaml\nmodels: [{name: box, size_mm: [600, 400, 150]}]\n"
      "cameras:\n  left: {driver: aravis, id: cam1}\n");
  EXPECT_NE(msg.find("'cameras'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'default'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("depalletize"), std::string::npos) << msg;
}

TEST(SingleCameraCell, LeftIsRequiredAndRightAloneIsNoCell) {
  const std::string msg = errorOf(std::string(kSorting).replace(0, std::string("cameras:\n  left").size(),
                                                                "cameras:\n  right"));
  EXPECT_NE(msg.find("'cameras.left' is required"), std::string::npos) << msg;
}

TEST(SingleCameraCell, CalibrationAndModelsStayRequiredForDepalletizing) {
  EXPECT_NE(errorOf("models: [{name: box, size_mm: [600, 400, 150]}]\n").find("'calibration' is required"),
            std::string::npos);
  EXPECT_NE(errorOf("calibration: stereo.yaml\n").find("'models' must list at least one model"), std::string::npos);
  // A stereo cell mixing both modes still needs them for its depalletize job.
  std::string mixed = std::string(kSorting).replace(std::string(kSorting).find("jobs:"), 0,
                                                    "  right: {driver: v4l2, id: /dev/video2}\n") +
                      "  - {name: pallet}\n";
  EXPECT_NE(errorOf(mixed).find("'calibration' is required"), std::string::npos);
}

}  // namespace pv
