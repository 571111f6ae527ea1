#include "drivers/aravis/pixel_format.h"

#include <opencv2/imgproc.hpp>

namespace pv {

Expected<PixelLayout> pixelLayout(const std::string& name) {
  // OpenCV names a Bayer pattern by the second row's second and third pixels, GenICam by the
  // first row's first two: GenICam RG is OpenCV BG, and so on.
  if (name == "Mono8") return PixelLayout{name, CV_8UC1, -1, 8};
  if (name == "Mono10") return PixelLayout{name, CV_16UC1, -1, 10};
  if (name == "Mono12") return PixelLayout{name, CV_16UC1, -1, 12};
  if (name == "Mono16") return PixelLayout{name, CV_16UC1, -1, 16};
  if (name == "BayerRG8") return PixelLayout{name, CV_8UC1, cv::COLOR_BayerBG2GRAY, 8};
  if (name == "BayerGR8") return PixelLayout{name, CV_8UC1, cv::COLOR_BayerGB2GRAY, 8};
  if (name == "BayerBG8") return PixelLayout{name, CV_8UC1, cv::COLOR_BayerRG2GRAY, 8};
  if (name == "BayerGB8") return PixelLayout{name, CV_8UC1, cv::COLOR_BayerGR2GRAY, 8};
  return fail(Errc::kConfig, "pixel_format '" + name +
                                 "' is not supported by the aravis back-end (Mono8, Mono10, Mono12, Mono16, "
                                 "BayerRG8, BayerGR8, BayerBG8, BayerGB8)");
}

void bayerToGray(const cv::Mat& raw, int bayerCode, cv::Mat& out) { cv::cvtColor(raw, out, bayerCode); }

void bayerToGrayReference(const cv::Mat& raw, const std::string& pattern, cv::Mat& out) {
  // Position of R and B in the 2x2 block, from the GenICam name ("BayerRG8" -> "RG").
  const std::string p = pattern.substr(5, 2);
  int rRow = 0, rCol = 0;
  if (p == "RG") rRow = 0, rCol = 0;
  if (p == "GR") rRow = 0, rCol = 1;
  if (p == "GB") rRow = 1, rCol = 0;
  if (p == "BG") rRow = 1, rCol = 1;
  const int bRow = 1 - rRow, bCol = 1 - rCol;
  for (int y = 0; y + 1 < raw.rows; y += 2) {
    for (int x = 0; x + 1 < raw.cols; x += 2) {
      const double r = raw.at<std::uint8_t>(y + rRow, x + rCol);
      const double b = raw.at<std::uint8_t>(y + bRow, x + bCol);
      const double g = (raw.at<std::uint8_t>(y + rRow, x + bCol) + raw.at<std::uint8_t>(y + bRow, x + rCol)) / 2.0;
      const auto v = cv::saturate_cast<std::uint8_t>(0.299 * r + 0.587 * g + 0.114 * b);
      out.at<std::uint8_t>(y, x) = out.at<std::uint8_t>(y, x + 1) = v;
      out.at<std::uint8_t>(y + 1, x) = out.at<std::uint8_t>(y + 1, x + 1) = v;
    }
  }
}

}  // namespace pv
