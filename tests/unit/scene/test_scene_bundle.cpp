#include <gtest/gtest.h>

#include <filesystem>

#include "common/files.h"
#include "pipeline/scene_bundle.h"

namespace pv {
namespace fs = std::filesystem;

TEST(SceneBundle, SavesAtomicallyAndLoadsBack) {
  const fs::path dir = fs::temp_directory_path() / ("pv_bundle_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  SceneBundle b;
  b.left = cv::Mat(40, 50, CV_8UC1, cv::Scalar(10));
  b.right = cv::Mat(40, 50, CV_8UC1, cv::Scalar(20));
  b.gray = cv::Mat(40, 50, CV_8UC1, cv::Scalar(30));
  b.meta = nlohmann::json{{"camera", "left"}};
  b.truth = std::vector<TruthObject>{{"box", 12.5, -30.0, 450.0, 12.0}};
  ASSERT_TRUE(saveSceneBundle(dir / "s0", b));
  EXPECT_FALSE(saveSceneBundle(dir / "s0", b)) << "an existing bundle must not be overwritten";
  auto back = loadSceneBundle(dir / "s0");
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->gray.at<uchar>(3, 3), 30);
  ASSERT_TRUE(back->truth);
  ASSERT_EQ(back->truth->size(), 1u);
  EXPECT_EQ((*back->truth)[0].model, "box");
  EXPECT_DOUBLE_EQ((*back->truth)[0].rz, 12.0);
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir)) entries += 1, (void)e;
  EXPECT_EQ(entries, 1) << "no temporary directory may remain";
  fs::remove_all(dir);
}

TEST(SceneBundle, ErrorsNameTheMissingPart) {
  const fs::path dir = fs::temp_directory_path() / ("pv_bundle_bad_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  auto r = loadSceneBundle(dir);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("left.png"), std::string::npos) << r.error().message;
  cv::Mat a(4, 4, CV_8UC1, cv::Scalar(1)), b(5, 4, CV_8UC1, cv::Scalar(1));
  ASSERT_TRUE(writeImageAtomic(dir / "left.png", a));
  ASSERT_TRUE(writeImageAtomic(dir / "right.png", a));
  ASSERT_TRUE(writeImageAtomic(dir / "gray.png", b));
  r = loadSceneBundle(dir);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("differ in size"), std::string::npos);
  ASSERT_TRUE(writeImageAtomic(dir / "gray.png", a));
  ASSERT_TRUE(writeFileAtomic(dir / "truth.json", R"({"objects": [{"model": "box", "x": 1}]})"));
  r = loadSceneBundle(dir);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("objects[0].y must be a number"), std::string::npos) << r.error().message;
  fs::remove_all(dir);
}

}  // namespace pv
