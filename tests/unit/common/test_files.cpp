#include <gtest/gtest.h>

#include <filesystem>

#include <opencv2/core.hpp>

#include "common/files.h"

namespace pv {
namespace fs = std::filesystem;

class FilesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("pv_files_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(FilesTest, AtomicWriteReplacesAndLeavesNoTemporary) {
  const fs::path p = dir_ / "a.txt";
  ASSERT_TRUE(writeFileAtomic(p, "first"));
  ASSERT_TRUE(writeFileAtomic(p, "second"));
  EXPECT_EQ(*readTextFile(p), "second");
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir_)) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
}

TEST_F(FilesTest, WriteIntoMissingDirectoryFailsWithPath) {
  auto r = writeFileAtomic(dir_ / "missing" / "a.txt", "x");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::kIo);
  EXPECT_NE(r.error().message.find("missing"), std::string::npos);
}

TEST_F(FilesTest, SixteenBitImageRoundTrips) {
  cv::Mat img(7, 9, CV_16UC1);
  cv::randu(img, 0, 65535);
  ASSERT_TRUE(writeImageAtomic(dir_ / "i.png", img));
  auto back = readMonoImage(dir_ / "i.png");
  ASSERT_TRUE(back);
  EXPECT_EQ(back->type(), CV_16UC1);
  EXPECT_EQ(cv::norm(img, *back, cv::NORM_INF), 0.0);
}

TEST_F(FilesTest, UnreadableImageNamesTheFile) {
  ASSERT_TRUE(writeFileAtomic(dir_ / "bad.png", "not a png"));
  auto r = readMonoImage(dir_ / "bad.png");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::kParse);
  EXPECT_NE(r.error().message.find("bad.png"), std::string::npos);
  auto m = readMonoImage(dir_ / "none.png");
  ASSERT_FALSE(m);
  EXPECT_EQ(m.error().code, Errc::kNotFound);
}

}  // namespace pv
