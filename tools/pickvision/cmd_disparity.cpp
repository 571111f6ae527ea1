// pickvision disparity: disparity of the left image of a stereo pair as a PFM file
// (DESIGN.md §6). docs/range.md describes the options and the pixel convention.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>

#include <opencv2/imgproc.hpp>

#include "common/files.h"
#include "config/calibration.h"
#include "pipeline/stereo/matcher.h"
#include "pipeline/stereo/pfm.h"
#include "pipeline/stereo/range.h"
#include "tools/pickvision/commands.h"

namespace pv::cli {
namespace {

struct DisparityArgs {
  std::string left, right, calib, out, matcher = "bm";
  int numDisparities = 0;
  int minDisparity = 0;
  int blockSize = RangeParams{}.blockSize;
  std::optional<int> width;
};

std::string sizeText(cv::Size s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }

// Usage and input errors print one line and give exit code 2.
int usage(const std::string& what) {
  std::fprintf(stderr, "pickvision disparity: %s\n", what.c_str());
  return 2;
}

// 16-bit pairs are scaled to 8 bit by the pair's maximum, like the range stage does.
void toEightBitPair(cv::Mat& left, cv::Mat& right) {
  if (left.depth() == CV_8U) return;
  double maxL = 0, maxR = 0;
  cv::minMaxLoc(left, nullptr, &maxL);
  cv::minMaxLoc(right, nullptr, &maxR);
  const double full = std::max({maxL, maxR, 1.0});
  cv::Mat l(left.size(), CV_8UC1), r(right.size(), CV_8UC1);
  toEightBit(left, full, l);
  toEightBit(right, full, r);
  left = l;
  right = r;
}

Expected<cv::Mat> withCalibration(const DisparityArgs& a, const RangeParams& base, const cv::Mat& left,
                                  const cv::Mat& right) {
  auto calib = loadCalibration(a.calib);
  if (!calib) return std::unexpected(calib.error());
  if (left.size() != calib->imageSize)
    return fail(Errc::kCalibration, a.left + " is " + sizeText(left.size()) + ", the calibration " + a.calib +
                                        " is for " + sizeText(calib->imageSize));
  RangeParams p = base;
  p.width = a.width.value_or(calib->imageSize.width);
  auto stage = RangeStage::create(*calib, p);
  if (!stage) return std::unexpected(Error{stage.error().code, a.calib + ": " + stage.error().message});
  RangeImage r;
  if (auto ok = stage->compute(left, right, r); !ok) return std::unexpected(ok.error());
  return r.disparity;
}

Expected<cv::Mat> rectifiedPair(const DisparityArgs& a, const RangeParams& p, cv::Mat left, cv::Mat right) {
  toEightBitPair(left, right);
  const int w = a.width.value_or(left.cols);
  if (w < 16 || w > left.cols)
    return fail(Errc::kInvalidArgument, "--width " + std::to_string(w) + " must be within 16.." +
                                            std::to_string(left.cols) + " (the image width)");
  if (w != left.cols) {
    const cv::Size low(w, std::max(8, static_cast<int>(std::lround(static_cast<double>(left.rows) * w / left.cols))));
    cv::Mat l, r;
    cv::resize(left, l, low, 0, 0, cv::INTER_AREA);
    cv::resize(right, r, low, 0, 0, cv::INTER_AREA);
    left = l, right = r;
  }
  DisparitySearch search;
  search.minDisparity = a.minDisparity;
  search.numDisparities = a.numDisparities;
  auto matcher = RectifiedMatcher::create(p, search, left.size());
  if (!matcher) return std::unexpected(matcher.error());
  cv::Mat disparity;
  matcher->compute(left, right, disparity);
  return disparity;
}

int run(const DisparityArgs& a) {
  if (a.numDisparities <= 0 || a.numDisparities % 16 != 0)
    return usage("--num-disparities " + std::to_string(a.numDisparities) + " must be a positive multiple of 16");
  RangeParams p;
  p.numDisparities = a.numDisparities;
  p.minDisparity = a.minDisparity;
  p.blockSize = a.blockSize;
  p.matcher = a.matcher == "sgbm" ? StereoMatcherKind::kSemiGlobal : StereoMatcherKind::kBlock;
  const int minBlock = p.matcher == StereoMatcherKind::kBlock ? 5 : 1;
  if (a.blockSize % 2 == 0 || a.blockSize < minBlock || a.blockSize > 51)
    return usage("--block-size " + std::to_string(a.blockSize) + " must be odd and within " +
                 std::to_string(minBlock) + "..51 for " + a.matcher);
  auto left = readMonoImage(a.left);
  if (!left) return usage(left.error().message);
  auto right = readMonoImage(a.right);
  if (!right) return usage(right.error().message);
  if (left->size() != right->size())
    return usage(a.left + " is " + sizeText(left->size()) + " but " + a.right + " is " + sizeText(right->size()));
  if (left->depth() != right->depth())
    return usage(a.left + " and " + a.right + " differ in bit depth (both 8 or both 16 bit)");
  auto disparity = a.calib.empty() ? rectifiedPair(a, p, *left, *right) : withCalibration(a, p, *left, *right);
  if (!disparity) return usage(disparity.error().message);
  if (auto ok = writePfm(a.out, *disparity); !ok) {
    std::fprintf(stderr, "pickvision disparity: %s\n", ok.error().message.c_str());
    return 1;
  }
  const int valid = cv::countNonZero(*disparity == *disparity);  // NaN != NaN
  std::printf("{\"out\": \"%s\", \"width\": %d, \"height\": %d, \"valid_ratio\": %.4f}\n", a.out.c_str(),
              disparity->cols, disparity->rows, static_cast<double>(valid) / disparity->total());
  return 0;
}

}  // namespace

void registerDisparity(CLI::App& app, int& rc) {
  auto args = std::make_shared<DisparityArgs>();
  auto* cmd = app.add_subcommand("disparity", "disparity of the left image of a stereo pair, as a PFM file");
  cmd->add_option("--left", args->left, "left image (8- or 16-bit mono PNG)")->required();
  cmd->add_option("--right", args->right, "right image, same size and depth")->required();
  cmd->add_option("--calib", args->calib,
                  "stereo.yaml: rectify the raw pair with it (otherwise the pair is taken as rectified)");
  cmd->add_option("--num-disparities", args->numDisparities,
                  "disparities searched, a multiple of 16, in pixels of the output image")
      ->required();
  cmd->add_option("--min-disparity", args->minDisparity, "smallest disparity searched (default 0)");
  cmd->add_option("--block-size", args->blockSize, "matching block, odd (default 9)");
  cmd->add_option("--width", args->width,
                  "width of the matched (output) image; default the input width, height by aspect");
  cmd->add_option("--matcher", args->matcher, "bm (cv::StereoBM, default) or sgbm (cv::StereoSGBM)")
      ->check(CLI::IsMember({"bm", "sgbm"}));
  cmd->add_option("--out", args->out, "output PFM (Middlebury: little endian, bottom row first, invalid = inf)")
      ->required();
  cmd->callback([args, &rc] { rc = run(*args); });
}

}  // namespace pv::cli
