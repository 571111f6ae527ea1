#pragma once
// Pixel formats the Aravis back-end accepts and their conversion to the mono frames of the
// camera contract (CV_8UC1 / CV_16UC1). Free functions, no Aravis types.

#include <string>

#include <opencv2/core.hpp>

#include "common/error.h"

namespace pv {

struct PixelLayout {
  std::string name;      // GenICam PixelFormat entry ("Mono8", "BayerRG8" ...)
  int cvType = CV_8UC1;  // type of the delivered buffer viewed as an image
  int bayerCode = -1;    // cv::COLOR_Bayer*2GRAY for Bayer formats, -1 for mono
  int bits = 8;          // significant bits per pixel (Mono12 in a 16-bit container: 12)
};

// Errc::kConfig for a format the back-end cannot turn into gray.
Expected<PixelLayout> pixelLayout(const std::string& name);

// Converts one delivered image `raw` (rows of raw.cols pixels) to gray into `out`, which
// must already have raw's size and type CV_8UC1. Bayer demosaicing only; mono formats are
// viewed, not converted.
void bayerToGray(const cv::Mat& raw, int bayerCode, cv::Mat& out);

// Plain reference for bayerToGray on 8-bit mosaics: 2x2 block average of R, G, G, B
// weighted to luma, written to the four pixels of the block. The oracle for flat regions.
void bayerToGrayReference(const cv::Mat& raw, const std::string& pattern, cv::Mat& out);

}  // namespace pv
