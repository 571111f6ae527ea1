// The CLI contract of `pickvision match`, `teach`, `sort` and `sort-eval`: the real binary on
// generated files.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/files.h"
#include "tests/unit/match2d/parts_sim.h"
#include "tests/unit/match2d/synth.h"

namespace pv::match2d {
namespace {
namespace fs = std::filesystem;

const std::string kCli = std::string(PV_BINARY_DIR) + "/tools/pickvision/pickvision";

struct CliRun {
  int rc = -1;
  std::string out;
};

CliRun run(const std::string& args) {
  CliRun r;
  FILE* p = ::popen((kCli + " " + args + " 2>/dev/null").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int status = ::pclose(p);
  r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(kCli)) GTEST_SKIP() << "pickvision not built";
    // One directory per test: CTest runs the tests of this binary as parallel processes.
    dir_ = fs::path(PV_BINARY_DIR) / "test_tmp" /
           ("match2d_cli_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  fs::path dir_;
};

TEST_F(CliTest, MatchPrintsTheJsonContract) {
  const cv::Mat box = test::loadGray("box.png");
  if (box.empty()) GTEST_SKIP() << "opencv-doc sample data not installed";
  cv::Mat templ;
  cv::resize(box, templ, {}, 0.5, 0.5, cv::INTER_AREA);
  cv::Mat scene = test::background({640, 480});
  const Match truth{250.25, 230.75, 25.0, 1.0, 1};
  test::paste(scene, templ, {}, truth);
  ASSERT_TRUE(writeImageAtomic(dir_ / "t.png", templ));
  ASSERT_TRUE(writeImageAtomic(dir_ / "s.png", scene));
  for (const char* method : {"shape", "ncc"}) {
    const CliRun r = run("match --template " + (dir_ / "t.png").string() + " --image " + (dir_ / "s.png").string() +
                      " --method " + method + " --max-matches 3");
    ASSERT_EQ(r.rc, 0) << method;
    const auto j = nlohmann::json::parse(r.out);
    ASSERT_TRUE(j.is_array());
    ASSERT_EQ(j.size(), 1u) << r.out;
    const auto& m = j[0];
    EXPECT_EQ(m.size(), 5u) << "exactly x, y, angle, scale, score";
    EXPECT_NEAR(m.at("x").get<double>(), truth.x, 0.3) << method;
    EXPECT_NEAR(m.at("y").get<double>(), truth.y, 0.3) << method;
    EXPECT_NEAR(m.at("angle").get<double>(), truth.angle, 0.5) << method;  // counter-clockwise positive
    EXPECT_NEAR(m.at("scale").get<double>(), 1.0, 1e-9);
    EXPECT_GT(m.at("score").get<double>(), 0.8);
  }
  // Nothing there: an empty list, success.
  cv::Mat empty = test::background({640, 480});
  ASSERT_TRUE(writeImageAtomic(dir_ / "e.png", empty));
  CliRun r = run("match --template " + (dir_ / "t.png").string() + " --image " + (dir_ / "e.png").string());
  EXPECT_EQ(r.rc, 0);
  EXPECT_EQ(nlohmann::json::parse(r.out), nlohmann::json::array());
  // Bad input: exit 2.
  EXPECT_EQ(run("match --template " + (dir_ / "nope.png").string() + " --image " + (dir_ / "s.png").string()).rc, 2);
  EXPECT_EQ(run("match --template " + (dir_ / "s.png").string() + " --image " + (dir_ / "t.png").string()).rc, 2);
  EXPECT_EQ(run("match --template " + (dir_ / "t.png").string() + " --image " + (dir_ / "s.png").string() +
                " --angle-min 30 --angle-max 10").rc, 2);
  EXPECT_EQ(run("match --template " + (dir_ / "t.png").string() + " --image " + (dir_ / "s.png").string() +
                " --scale-min 2 --scale-max 1").rc, 2);
  ASSERT_TRUE(writeFileAtomic(dir_ / "junk.png", "not an image"));
  EXPECT_EQ(run("match --template " + (dir_ / "junk.png").string() + " --image " + (dir_ / "s.png").string()).rc, 2);
}

TEST_F(CliTest, TeachSortAndEvaluate) {
  const std::string job = (dir_ / "job.yaml").string();
  for (const std::string& name : test::partNames()) {
    const auto sc = test::makePartScene({name}, 99);
    const std::string img = (dir_ / ("teach_" + name + ".png")).string();
    ASSERT_TRUE(writeImageAtomic(img, sc.image));
    const auto& t = sc.parts[0];
    const std::string roi = std::to_string(cvRound(t.u) - 60) + "," + std::to_string(cvRound(t.v) - 60) + ",121,121";
    const CliRun r = run("teach --image " + img + " --roi " + roi + " --name " + name + " --job " + job);
    ASSERT_EQ(r.rc, 0) << r.out;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j.at("model"), name);
  }
  EXPECT_TRUE(fs::exists(dir_ / "crank.png"));
  EXPECT_TRUE(fs::exists(dir_ / "crank_mask.png"));
  EXPECT_EQ(run("teach --image " + (dir_ / "teach_crank.png").string() + " --roi 0,0,5000,10 --name x --job " + job).rc, 2);

  const fs::path data = dir_ / "labelled";
  fs::create_directories(data);
  for (unsigned s = 0; s < 3; ++s) {
    const auto sc = test::makePartScene({"spacer", "crank", "bracket", "unknown"}, 900 + s);
    const std::string stem = (data / ("scene" + std::to_string(s))).string();
    ASSERT_TRUE(writeImageAtomic(stem + ".png", sc.image));
    nlohmann::json labels{{"parts", nlohmann::json::array()}};
    for (const auto& t : sc.parts) labels["parts"].push_back({{"model", t.model}, {"u", t.u}, {"v", t.v}});
    ASSERT_TRUE(writeFileAtomic(stem + ".json", labels.dump()));
  }
  CliRun r = run("sort --job " + job + " " + (data / "scene0.png").string());
  ASSERT_EQ(r.rc, 0);
  auto line = nlohmann::json::parse(r.out);
  EXPECT_TRUE(line.at("ok").get<bool>());
  int recognized = 0;
  for (const auto& p : line.at("parts")) recognized += p.at("recognized").get<bool>();
  EXPECT_EQ(recognized, 3);

  r = run("sort-eval --json --job " + job + " " + data.string());
  ASSERT_EQ(r.rc, 0);
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j.at("recognitions"), 12);
  EXPECT_EQ(j.at("correct"), 12);
  const auto& cm = j.at("confusion");  // rows crank, bracket, spacer, unknown
  EXPECT_EQ(cm[0][0], 3);
  EXPECT_EQ(cm[1][1], 3);
  EXPECT_EQ(cm[2][2], 3);
  EXPECT_EQ(cm[3][3], 3);
  r = run("sort-eval --job " + job + " " + data.string());
  EXPECT_EQ(r.rc, 0);
  EXPECT_NE(r.out.find("not recognized"), std::string::npos);
  EXPECT_NE(r.out.find("success rate 100.00 %"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace pv::match2d
