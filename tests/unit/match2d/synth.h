#pragma once
// Test scenes with known poses: real image content (Debian's opencv-doc samples) warped by
// exact sub-pixel similarity transforms, plus noise and occlusion.

#include <filesystem>
#include <random>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "pipeline/match2d/match_types.h"

namespace pv::match2d::test {

inline const std::filesystem::path kOpenCvData = "/usr/share/doc/opencv-doc/examples/data";

inline cv::Mat loadGray(const std::string& name) {
  return cv::imread((kOpenCvData / name).string(), cv::IMREAD_GRAYSCALE);
}

// The affine map of the pose contract: template point p -> s R(a) (p - c) + (x, y).
inline cv::Mat poseMatrix(cv::Size templ, const Match& pose) {
  const cv::Point2f c((templ.width - 1) / 2.0f, (templ.height - 1) / 2.0f);
  cv::Mat m = cv::getRotationMatrix2D(c, pose.angle, pose.scale);
  m.at<double>(0, 2) += pose.x - c.x;
  m.at<double>(1, 2) += pose.y - c.y;
  return m;
}

// Pastes templ (inside mask, empty = all) into scene at `pose`, with anti-aliased borders.
inline void paste(cv::Mat& scene, const cv::Mat& templ, const cv::Mat& mask, const Match& pose) {
  const cv::Mat m = poseMatrix(templ.size(), pose);
  cv::Mat warped, alpha;
  cv::warpAffine(templ, warped, m, scene.size(), cv::INTER_CUBIC, cv::BORDER_REPLICATE);
  cv::Mat inside = mask.empty() ? cv::Mat(templ.size(), CV_8U, cv::Scalar(255)) : mask;
  cv::warpAffine(inside, alpha, m, scene.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
  cv::Mat s32, w32, a32;
  scene.convertTo(s32, CV_32F);
  warped.convertTo(w32, CV_32F);
  alpha.convertTo(a32, CV_32F, 1.0 / 255);
  cv::Mat out = s32.mul(1.0 - a32) + w32.mul(a32);
  out.convertTo(scene, CV_8U);
}

// A background of real texture at low contrast: another sample image, blurred and faded.
inline cv::Mat background(cv::Size size, const std::string& name = "building.jpg") {
  cv::Mat src = loadGray(name), out;
  cv::resize(src, out, size, 0, 0, cv::INTER_LINEAR);
  cv::GaussianBlur(out, out, cv::Size(0, 0), 2.0);
  out.convertTo(out, CV_8U, 0.4, 70);
  return out;
}

inline void addNoise(cv::Mat& img, double sigma, unsigned seed) {
  cv::Mat noise(img.size(), CV_32F);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::NORMAL, 0, sigma);
  cv::Mat f;
  img.convertTo(f, CV_32F);
  f += noise;
  f.convertTo(img, CV_8U);
}

// Covers a fraction of the instance's bounding circle with a flat patch (occlusion).
inline void occlude(cv::Mat& img, const Match& pose, cv::Size templ, double fraction, int gray) {
  const double r = 0.5 * std::min(templ.width, templ.height) * pose.scale;
  const int side = static_cast<int>(2 * r * std::sqrt(fraction));
  cv::rectangle(img, cv::Rect(cvRound(pose.x + r * 0.3), cvRound(pose.y - side / 2), side, side),
                cv::Scalar(gray), cv::FILLED);
}

}  // namespace pv::match2d::test
