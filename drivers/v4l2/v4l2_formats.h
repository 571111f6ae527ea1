#pragma once
// V4L2 pixel formats the v4l2 back-end accepts and their conversion to the mono frames of the
// camera contract. Pure functions over the bytes of one dequeued buffer: no ioctl, no state.

#include <cstddef>
#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

#include "common/error.h"

namespace pv {

enum class V4l2Format { kGrey, kY16, kYuyv, kMjpeg };

// "GREY" (or "Mono8"), "Y16" (or "Mono16"), "YUYV", "MJPG"; Errc::kConfig otherwise.
Expected<V4l2Format> v4l2FormatFromName(const std::string& name);
std::uint32_t v4l2Fourcc(V4l2Format f);
const char* v4l2FormatName(V4l2Format f);
int v4l2OutputType(V4l2Format f);  // CV_8UC1, or CV_16UC1 for Y16

// Converts one buffer (`bytesUsed` valid bytes, rows `bytesPerLine` apart) of a width x height
// image into `out`, which the caller allocated with that size and v4l2OutputType(f).
// GREY: copied; Y16: little-endian 16-bit samples copied; YUYV: the Y (luma) byte of each
// pixel; MJPG: decoded as gray (the only conversion that allocates). Errc::kCamera for a
// buffer too short for the image or a JPEG that does not decode to width x height.
Expected<void> convertV4l2(V4l2Format f, const std::uint8_t* data, std::size_t bytesUsed, int width, int height,
                           int bytesPerLine, cv::Mat& out);

}  // namespace pv
