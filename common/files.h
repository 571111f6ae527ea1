#pragma once
// File helpers shared by the CLI, the daemon's snapshots and the calibration tools.
// Every writer is atomic: the content goes to a temporary file in the same directory, is
// flushed to disk, and is renamed over the target, so a reader never sees half a file and a
// crash never leaves a truncated one.

#include <filesystem>
#include <string>
#include <string_view>

#include <opencv2/core.hpp>

#include "common/error.h"

namespace pv {

Expected<std::string> readTextFile(const std::filesystem::path& path);

Expected<void> writeFileAtomic(const std::filesystem::path& path, std::string_view bytes);

// PNG for images (8- or 16-bit, 1 or 3 channels); the format follows the extension.
Expected<void> writeImageAtomic(const std::filesystem::path& path, const cv::Mat& image);

// Reads an image unchanged (keeps 16-bit depth); errors name the file.
Expected<cv::Mat> readImage(const std::filesystem::path& path);

// Mono image as CV_8UC1 or CV_16UC1; colour input is converted to gray.
Expected<cv::Mat> readMonoImage(const std::filesystem::path& path);

}  // namespace pv
