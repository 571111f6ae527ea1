// V4L2 buffer conversions, byte for byte.
#include <gtest/gtest.h>

#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "drivers/v4l2/v4l2_formats.h"

namespace pv {
namespace {

TEST(V4l2Formats, NamesMapToFourccs) {
  EXPECT_EQ(*v4l2FormatFromName("GREY"), V4l2Format::kGrey);
  EXPECT_EQ(*v4l2FormatFromName("Mono8"), V4l2Format::kGrey);
  EXPECT_EQ(*v4l2FormatFromName("Y16"), V4l2Format::kY16);
  EXPECT_EQ(*v4l2FormatFromName("YUYV"), V4l2Format::kYuyv);
  EXPECT_EQ(*v4l2FormatFromName("MJPG"), V4l2Format::kMjpeg);
  EXPECT_EQ(v4l2Fourcc(V4l2Format::kYuyv), 0x56595559u);  // 'YUYV'
  auto bad = v4l2FormatFromName("BayerRG8");
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, Errc::kConfig);
  EXPECT_NE(bad.error().message.find("BayerRG8"), std::string::npos);
}

TEST(V4l2Formats, GreyRowsAreCopiedSkippingThePadding) {
  // 3x2 image, 4 bytes per line (one byte of padding per row).
  const std::vector<std::uint8_t> buf{1, 2, 3, 99, 4, 5, 6, 99};
  cv::Mat out(2, 3, CV_8UC1);
  ASSERT_TRUE(convertV4l2(V4l2Format::kGrey, buf.data(), buf.size(), 3, 2, 4, out));
  const std::vector<std::uint8_t> want{1, 2, 3, 4, 5, 6};
  EXPECT_EQ(std::vector<std::uint8_t>(out.begin<std::uint8_t>(), out.end<std::uint8_t>()), want);
}

TEST(V4l2Formats, Y16IsLittleEndian) {
  const std::vector<std::uint8_t> buf{0x34, 0x12, 0xff, 0x00, 0x00, 0xff, 0x01, 0x80};
  cv::Mat out(2, 2, CV_16UC1);
  ASSERT_TRUE(convertV4l2(V4l2Format::kY16, buf.data(), buf.size(), 2, 2, 4, out));
  EXPECT_EQ(out.at<std::uint16_t>(0, 0), 0x1234);
  EXPECT_EQ(out.at<std::uint16_t>(0, 1), 0x00ff);
  EXPECT_EQ(out.at<std::uint16_t>(1, 0), 0xff00);
  EXPECT_EQ(out.at<std::uint16_t>(1, 1), 0x8001);
}

TEST(V4l2Formats, YuyvKeepsTheLuma) {
  // Y0 U Y1 V for 4x1 pixels.
  const std::vector<std::uint8_t> buf{10, 128, 20, 64, 30, 200, 40, 0};
  cv::Mat out(1, 4, CV_8UC1);
  ASSERT_TRUE(convertV4l2(V4l2Format::kYuyv, buf.data(), buf.size(), 4, 1, 8, out));
  const std::vector<std::uint8_t> want{10, 20, 30, 40};
  EXPECT_EQ(std::vector<std::uint8_t>(out.begin<std::uint8_t>(), out.end<std::uint8_t>()), want);
}

TEST(V4l2Formats, ShortBuffersAreCameraErrors) {
  const std::vector<std::uint8_t> buf(7, 0);
  cv::Mat out(2, 3, CV_8UC1);
  auto r = convertV4l2(V4l2Format::kGrey, buf.data(), buf.size(), 3, 2, 4, out);  // needs 4 + 3
  EXPECT_TRUE(r);
  r = convertV4l2(V4l2Format::kGrey, buf.data(), 6, 3, 2, 4, out);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::kCamera);
  cv::Mat yuyv(2, 3, CV_8UC1);
  EXPECT_FALSE(convertV4l2(V4l2Format::kYuyv, buf.data(), buf.size(), 3, 2, 6, yuyv));
}

TEST(V4l2Formats, MjpegDecodesToGrayOfTheNegotiatedSize) {
  cv::Mat img(16, 24, CV_8UC1, cv::Scalar(77));
  img(cv::Rect(0, 0, 8, 8)).setTo(200);
  std::vector<std::uint8_t> jpeg;
  ASSERT_TRUE(cv::imencode(".jpg", img, jpeg, {cv::IMWRITE_JPEG_QUALITY, 100}));
  cv::Mat out(16, 24, CV_8UC1);
  ASSERT_TRUE(convertV4l2(V4l2Format::kMjpeg, jpeg.data(), jpeg.size(), 24, 16, 0, out));
  EXPECT_NEAR(out.at<std::uint8_t>(12, 20), 77, 2);
  EXPECT_NEAR(out.at<std::uint8_t>(3, 3), 200, 2);
  cv::Mat wrong(8, 8, CV_8UC1);
  auto r = convertV4l2(V4l2Format::kMjpeg, jpeg.data(), jpeg.size(), 8, 8, 0, wrong);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::kCamera);
  EXPECT_FALSE(convertV4l2(V4l2Format::kMjpeg, jpeg.data(), jpeg.size() / 4, 24, 16, 0, out));
}

}  // namespace
}  // namespace pv
