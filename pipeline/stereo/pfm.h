#pragma once
// PFM (portable float map), Middlebury convention for disparity maps: header "Pf" (one
// channel) or "PF" (three), "width height", then the scale whose sign gives the byte order
// (negative = little endian); rows are stored bottom to top. Invalid disparities are +inf.

#include <filesystem>
#include <string>
#include <string_view>

#include <opencv2/core.hpp>

#include "common/error.h"

namespace pv {

// image: CV_32FC1 or CV_32FC3. NaN is written as +inf (the Middlebury mark for "unknown").
// Little endian, scale -1.0.
std::string encodePfm(const cv::Mat& image);

// Either byte order; returns CV_32FC1 ("Pf") or CV_32FC3 ("PF"), rows top to bottom.
// Errors (Errc::kParse) name `name` and what is wrong; never reads past `bytes`.
Expected<cv::Mat> decodePfm(std::string_view bytes, const std::string& name);

// Atomic write (common/files.h) and a read whose errors name the file.
Expected<void> writePfm(const std::filesystem::path& path, const cv::Mat& image);
Expected<cv::Mat> readPfm(const std::filesystem::path& path);

}  // namespace pv
