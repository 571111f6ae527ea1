#include <gtest/gtest.h>

#include "config/cell_config.h"

namespace pv {
namespace {

const char* kMinimal = R"(calibration: stereo.yaml
models:
  - name: box
    type: box
    size_mm: [600, 400, 150]
cameras:
  left:  {driver: aravis, id: "192.168.10.11"}
  right: {driver: aravis, id: "192.168.10.12"}
projector:
  modbus: "192.168.10.20:502"
  unit: 1
  coil: 0
)";

std::string errorOf(const std::string& yaml) {
  auto r = parseCellConfig(yaml, "/cells/a/cell.yaml");
  EXPECT_FALSE(r) << "expected an error for:\n" << yaml;
  if (r) return "";
  EXPECT_EQ(r.error().code, Errc::kConfig);
  return r.error().message;
}

}  // namespace

TEST(CellConfig, ContractExampleLoads) {
  auto r = parseCellConfig(kMinimal, "/cells/a/cell.yaml");
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->calibrationPath, "/cells/a/stereo.yaml");
  ASSERT_EQ(r->models.size(), 1u);
  EXPECT_EQ(r->models[0].name, "box");
  EXPECT_EQ(r->models[0].sizeMm, cv::Vec3d(600, 400, 150));
  EXPECT_EQ(r->models[0].symmetryDeg(), 180.0);
  ASSERT_TRUE(r->cameras);
  EXPECT_EQ(r->cameras->right.id, "192.168.10.12");
  EXPECT_TRUE(r->projector.enabled);
  EXPECT_EQ(r->projector.host, "192.168.10.20");
  EXPECT_EQ(r->projector.port, 502);
  ASSERT_EQ(r->jobs.size(), 1u);
  EXPECT_EQ(r->jobs[0].name, "default");
}

TEST(CellConfig, UnknownKeyNamesKeyLineAndAllowedKeys) {
  const std::string msg = errorOf(std::string(kMinimal) + "projecter: 1\n");
  EXPECT_NE(msg.find("unknown key 'projecter'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("line 13"), std::string::npos) << msg;
  EXPECT_NE(msg.find("projector"), std::string::npos) << msg;
}

TEST(CellConfig, NestedUnknownKeyHasDottedPath) {
  std::string yaml = kMinimal;
  yaml.replace(yaml.find("id: \"192.168.10.12\""), 0, "exposure: 3, ");
  const std::string msg = errorOf(yaml);
  EXPECT_NE(msg.find("cameras.right.exposure"), std::string::npos) << msg;
  EXPECT_NE(msg.find("line 8"), std::string::npos) << msg;
}

TEST(CellConfig, BadValuesNameWhatIsAllowed) {
  std::string yaml = kMinimal;
  yaml.replace(yaml.find("[600, 400, 150]"), 15, "[600, 400]");
  EXPECT_NE(errorOf(yaml).find("'models[0].size_mm' must be a list of 3 numbers"), std::string::npos);

  yaml = kMinimal;
  yaml.replace(yaml.find("driver: aravis"), 14, "driver: gige");
  EXPECT_NE(errorOf(yaml).find("allowed: aravis, v4l2, replay"), std::string::npos);

  yaml = kMinimal;
  yaml.replace(yaml.find(":502"), 4, ":70000");
  EXPECT_NE(errorOf(yaml).find("projector.modbus"), std::string::npos);

  EXPECT_NE(errorOf(std::string(kMinimal) + "range: {num_disparities: 40}\n").find("multiple of 16"),
            std::string::npos);
  EXPECT_NE(errorOf(std::string(kMinimal) + "position: {min_score: 2}\n").find("allowed: 0 to 1"),
            std::string::npos);
}

TEST(CellConfig, MissingRequiredKeys) {
  EXPECT_NE(errorOf("models: [{name: a, size_mm: [1,2,3]}]\n").find("'calibration' is required"), std::string::npos);
  EXPECT_NE(errorOf("calibration: s.yaml\n").find("'models' must list at least one model"), std::string::npos);
  EXPECT_NE(errorOf("calibration: s.yaml\nmodels: [{name: a, size_mm: [100,200,300]}, {name: a, size_mm: [100,200,300]}]\n")
                .find("repeats model 'a'"),
            std::string::npos);
}

TEST(CellConfig, SyntaxErrorHasLine) {
  const std::string msg = errorOf("calibration: s.yaml\nmodels: [\n  {name: a\n");
  EXPECT_NE(msg.find("cell.yaml, line"), std::string::npos) << msg;
}

TEST(CellConfig, JobsReferToKnownModels) {
  std::string yaml = std::string(kMinimal) + "jobs:\n  - {name: big, models: [box]}\n";
  auto r = parseCellConfig(yaml, "cell.yaml");
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_EQ(r->jobs.size(), 1u);
  EXPECT_EQ(r->jobs[0].name, "big");
  EXPECT_NE(errorOf(std::string(kMinimal) + "jobs:\n  - {name: big, models: [crate]}\n").find("'crate'"),
            std::string::npos);
}

}  // namespace pv
