#include "drivers/v4l2/v4l2_formats.h"

#include <cstring>

#include <linux/videodev2.h>
#include <opencv2/imgcodecs.hpp>

namespace pv {

Expected<V4l2Format> v4l2FormatFromName(const std::string& name) {
  if (name == "GREY" || name == "Mono8") return V4l2Format::kGrey;
  if (name == "Y16" || name == "Mono16") return V4l2Format::kY16;
  if (name == "YUYV") return V4l2Format::kYuyv;
  if (name == "MJPG") return V4l2Format::kMjpeg;
  return fail(Errc::kConfig, "pixel_format '" + name + "' is not supported by the v4l2 back-end (GREY, Y16, YUYV, MJPG)");
}

std::uint32_t v4l2Fourcc(V4l2Format f) {
  switch (f) {
    case V4l2Format::kGrey: return V4L2_PIX_FMT_GREY;
    case V4l2Format::kY16: return V4L2_PIX_FMT_Y16;
    case V4l2Format::kYuyv: return V4L2_PIX_FMT_YUYV;
    case V4l2Format::kMjpeg: return V4L2_PIX_FMT_MJPEG;
  }
  return 0;
}

const char* v4l2FormatName(V4l2Format f) {
  switch (f) {
    case V4l2Format::kGrey: return "GREY";
    case V4l2Format::kY16: return "Y16";
    case V4l2Format::kYuyv: return "YUYV";
    case V4l2Format::kMjpeg: return "MJPG";
  }
  return "?";
}

int v4l2OutputType(V4l2Format f) { return f == V4l2Format::kY16 ? CV_16UC1 : CV_8UC1; }

Expected<void> convertV4l2(V4l2Format f, const std::uint8_t* data, std::size_t bytesUsed, int width, int height,
                           int bytesPerLine, cv::Mat& out) {
  if (out.rows != height || out.cols != width || out.type() != v4l2OutputType(f))
    return fail(Errc::kInternal, "convertV4l2: output image of the wrong size or type");
  if (f == V4l2Format::kMjpeg) {
    const cv::Mat encoded(1, static_cast<int>(bytesUsed), CV_8UC1, const_cast<std::uint8_t*>(data));
    cv::Mat decoded = cv::imdecode(encoded, cv::IMREAD_GRAYSCALE);
    if (decoded.empty()) return fail(Errc::kCamera, "MJPG frame does not decode");
    if (decoded.rows != height || decoded.cols != width)
      return fail(Errc::kCamera, "MJPG frame decodes to " + std::to_string(decoded.cols) + "x" +
                                     std::to_string(decoded.rows) + ", expected " + std::to_string(width) + "x" +
                                     std::to_string(height));
    decoded.copyTo(out);
    return {};
  }
  const int pixelBytes = f == V4l2Format::kGrey ? 1 : 2;
  const std::size_t rowBytes = static_cast<std::size_t>(width) * pixelBytes;
  if (bytesPerLine < static_cast<int>(rowBytes)) return fail(Errc::kCamera, "bytes per line shorter than a row");
  const std::size_t need = static_cast<std::size_t>(bytesPerLine) * (height - 1) + rowBytes;
  if (height > 0 && bytesUsed < need)
    return fail(Errc::kCamera, "short buffer: " + std::to_string(bytesUsed) + " bytes, the image needs " +
                                   std::to_string(need));
  for (int y = 0; y < height; ++y) {
    const std::uint8_t* src = data + static_cast<std::size_t>(y) * bytesPerLine;
    if (f == V4l2Format::kGrey) {
      std::memcpy(out.ptr<std::uint8_t>(y), src, rowBytes);
    } else if (f == V4l2Format::kY16) {
      auto* dst = out.ptr<std::uint16_t>(y);
      for (int x = 0; x < width; ++x) dst[x] = static_cast<std::uint16_t>(src[2 * x] | (src[2 * x + 1] << 8));
    } else {  // YUYV: Y0 U Y1 V per two pixels
      auto* dst = out.ptr<std::uint8_t>(y);
      for (int x = 0; x < width; ++x) dst[x] = src[2 * x];
    }
  }
  return {};
}

}  // namespace pv
