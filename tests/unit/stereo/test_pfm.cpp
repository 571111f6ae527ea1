// PFM files: round trip, Middlebury layout, inf for holes, malformed input.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>

#include "pipeline/stereo/pfm.h"

namespace pv {
namespace {

TEST(Pfm, RoundTripKeepsValuesAndInfinity) {
  cv::Mat img(5, 7, CV_32FC1);
  cv::randu(img, -100, 100);
  img.at<float>(1, 2) = std::numeric_limits<float>::infinity();
  img.at<float>(4, 6) = std::numeric_limits<float>::quiet_NaN();
  auto back = decodePfm(encodePfm(img), "mem");
  ASSERT_TRUE(back) << back.error().describe();
  ASSERT_EQ(back->size(), img.size());
  ASSERT_EQ(back->type(), CV_32FC1);
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const float a = img.at<float>(y, x), b = back->at<float>(y, x);
      if (std::isnan(a))
        EXPECT_EQ(b, std::numeric_limits<float>::infinity());  // holes are +inf in the file
      else
        EXPECT_EQ(a, b);
    }
}

TEST(Pfm, MiddleburyLayoutLittleEndianBottomRowFirst) {
  cv::Mat img = (cv::Mat_<float>(2, 2) << 1, 2, 3, 4);
  const std::string bytes = encodePfm(img);
  const std::string header = "Pf\n2 2\n-1.0\n";
  ASSERT_EQ(bytes.substr(0, header.size()), header);
  ASSERT_EQ(bytes.size(), header.size() + 16);
  float first;
  std::memcpy(&first, bytes.data() + header.size(), 4);
  EXPECT_EQ(first, 3.0f);  // the bottom row is stored first
}

TEST(Pfm, ReadsBigEndianAndThreeChannels) {
  std::string bytes = "PF\n1 1\n1.0\n";
  for (float v : {1.5f, -2.0f, 8.0f}) {
    uint32_t bits;
    std::memcpy(&bits, &v, 4);
    for (int s = 24; s >= 0; s -= 8) bytes.push_back(static_cast<char>((bits >> s) & 0xff));
  }
  auto img = decodePfm(bytes, "be");
  ASSERT_TRUE(img) << img.error().describe();
  ASSERT_EQ(img->type(), CV_32FC3);
  EXPECT_EQ(img->at<cv::Vec3f>(0, 0), cv::Vec3f(1.5f, -2.0f, 8.0f));
}

TEST(Pfm, RejectsMalformedFilesNamingThem) {
  for (const std::string bad : {"", "P5\n1 1\n-1\n", "Pf\n0 1\n-1.0\n", "Pf\n2 2\n-1.0\n1234", "Pf\n2 x\n-1\n",
                                "Pf\n1 1\n0\n\1\1\1\1", "Pf\n99999999 1\n-1\n"}) {
    auto r = decodePfm(bad, "bad.pfm");
    ASSERT_FALSE(r) << bad;
    EXPECT_EQ(r.error().code, Errc::kParse);
    EXPECT_NE(r.error().message.find("bad.pfm"), std::string::npos);
  }
}

TEST(Pfm, FileRoundTripIsAtomicWrite) {
  const auto dir = std::filesystem::temp_directory_path() / ("pv_pfm_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  cv::Mat img(3, 4, CV_32FC1, cv::Scalar(2.25));
  ASSERT_TRUE(writePfm(dir / "d.pfm", img));
  auto back = readPfm(dir / "d.pfm");
  ASSERT_TRUE(back);
  EXPECT_EQ(cv::countNonZero(*back != img), 0);
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), {}), 1);  // no temporary left
  EXPECT_FALSE(readPfm(dir / "missing.pfm"));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace pv
