#pragma once
// Direct masked correlation coefficient for a few positions (the refinement windows), where a
// DFT over the whole template is wasted. The template is held as zero-mean row runs; the
// image sums come from integral images, so each position costs one multiply-add per template
// pixel. cv::matchTemplate(TM_CCOEFF_NORMED, mask) is the reference it is tested against.

#include <vector>

#include <opencv2/core.hpp>

namespace pv::match2d {

struct NccProbe {
  struct Run { int y, x0, len, offset; };
  std::vector<Run> runs;
  std::vector<float> tz;  // template minus its masked mean, run by run
  double tNorm2 = 0;      // sum of tz^2
  int count = 0;          // masked pixels
  cv::Size size;
};

// One image prepared for probing: float copy and integral images of I and I^2 (CV_64F).
struct NccImage {
  cv::Mat f32, sum, sqsum;
  cv::Point offset;  // where this image lies in the image it was cut from (0, 0 = whole)
};

// templ, mask: 8-bit of equal size (mask non-zero = pixel used). Reuses out's storage.
void makeProbe(const cv::Mat& templ, const cv::Mat& mask, NccProbe& out);
void prepareNccImage(const cv::Mat& gray, NccImage& out);

// out(j, i) = correlation coefficient of the probe with its top-left corner at
// origin + (i, j), for a window of `count` positions that must lie inside the image.
// A flat image patch scores 0. out is CV_32F of size `count`.
void nccWindow(const NccImage& img, const NccProbe& probe, cv::Point origin, cv::Size count,
               cv::Mat& out);

}  // namespace pv::match2d
