#include "pipeline/calib/stereo_views.h"

#include <glob.h>

#include <algorithm>

#include <opencv2/core.hpp>

#include "common/files.h"

namespace pv {
namespace {

std::string sizeText(cv::Size s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }

// 8-bit mono for the corner detectors; 16-bit input is scaled by its range.
Expected<cv::Mat> readGray8(const std::string& path) {
  auto img = readMonoImage(path);
  if (!img) return fail(Errc::kInvalidArgument, img.error().message);
  if (img->depth() == CV_8U) return *img;
  double lo = 0, hi = 0;
  cv::minMaxLoc(*img, &lo, &hi);
  cv::Mat out;
  img->convertTo(out, CV_8U, hi > lo ? 255.0 / (hi - lo) : 1.0, hi > lo ? -lo * 255.0 / (hi - lo) : 0.0);
  return out;
}

}  // namespace

std::vector<std::string> globFiles(const std::string& pattern) {
  glob_t g{};
  std::vector<std::string> out;
  if (::glob(pattern.c_str(), 0, nullptr, &g) == 0)
    for (size_t i = 0; i < g.gl_pathc; ++i) out.emplace_back(g.gl_pathv[i]);
  ::globfree(&g);
  std::sort(out.begin(), out.end());
  return out;
}

Expected<StereoViewSet> loadStereoViews(const std::string& leftGlob, const std::string& rightGlob, cv::Size inner) {
  const std::vector<std::string> left = globFiles(leftGlob), right = globFiles(rightGlob);
  if (left.empty()) return fail(Errc::kInvalidArgument, "--left '" + leftGlob + "' matches no file");
  if (right.empty()) return fail(Errc::kInvalidArgument, "--right '" + rightGlob + "' matches no file");
  if (left.size() != right.size())
    return fail(Errc::kInvalidArgument, "--left matches " + std::to_string(left.size()) + " files (" + left.front() +
                                            " ... " + left.back() + ") but --right matches " +
                                            std::to_string(right.size()) + " (" + right.front() + " ... " +
                                            right.back() + "); the pairs are taken in sorted order");
  StereoViewSet set;
  std::string firstFile;
  for (size_t i = 0; i < left.size(); ++i) {
    StereoViewInput v;
    v.left = left[i];
    v.right = right[i];
    auto l = readGray8(left[i]);
    if (!l) return std::unexpected(l.error());
    auto r = readGray8(right[i]);
    if (!r) return std::unexpected(r.error());
    for (const auto& [img, name] : {std::pair{&*l, &left[i]}, std::pair{&*r, &right[i]}}) {
      if (firstFile.empty()) {
        set.imageSize = img->size();
        firstFile = *name;
      } else if (img->size() != set.imageSize) {
        return fail(Errc::kInvalidArgument, "image sizes differ: " + firstFile + " is " + sizeText(set.imageSize) +
                                                ", " + *name + " is " + sizeText(img->size()));
      }
    }
    const bool foundLeft = detectChessboard(*l, inner, v.cornersLeft);
    const bool foundRight = detectChessboard(*r, inner, v.cornersRight);
    if (foundLeft && foundRight) alignCornerOrder(v.cornersLeft, v.cornersRight);
    set.views.push_back(std::move(v));
  }
  return set;
}

Expected<MonoViewSet> loadMonoViews(const std::string& pattern, cv::Size inner) {
  MonoViewSet set;
  set.files = globFiles(pattern);
  if (set.files.empty()) return fail(Errc::kInvalidArgument, "--images '" + pattern + "' matches no file");
  for (const auto& file : set.files) {
    auto img = readGray8(file);
    if (!img) return std::unexpected(img.error());
    if (set.corners.empty())
      set.imageSize = img->size();
    else if (img->size() != set.imageSize)
      return fail(Errc::kInvalidArgument, "image sizes differ: " + set.files.front() + " is " +
                                              sizeText(set.imageSize) + ", " + file + " is " + sizeText(img->size()));
    std::vector<cv::Point2f> corners;
    detectChessboard(*img, inner, corners);
    set.corners.push_back(std::move(corners));
  }
  return set;
}

}  // namespace pv
