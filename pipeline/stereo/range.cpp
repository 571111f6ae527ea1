#include "pipeline/stereo/range.h"

#include <algorithm>
#include <string>

#include <opencv2/imgproc.hpp>

namespace pv {
namespace {

std::string sizeText(cv::Size s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }

}  // namespace

Expected<RangeStage> RangeStage::create(const StereoCalibration& calib, const RangeParams& params) {
  auto rect = computeRectification(calib, params.width);
  if (!rect) return std::unexpected(rect.error());
  auto search = chooseDisparitySearch(*rect, params);
  if (!search) return std::unexpected(search.error());
  applyDisparityOffset(*rect, search->offset);
  rect->padLeft = paddingFor(*search, params.blockSize);

  RangeStage s;
  s.calib_ = calib;
  s.params_ = params;
  s.rect_ = *rect;
  s.search_ = *search;
  s.roi_ = cv::Rect(rect->padLeft, 0, rect->lowSize.width, rect->lowSize.height);
  s.geometry_.fx = rect->P1Low(0, 0);
  s.geometry_.fy = rect->P1Low(1, 1);
  s.geometry_.cx = rect->P1Low(0, 2);
  s.geometry_.cy = rect->P1Low(1, 2);
  s.geometry_.baselineMm = rect->baselineMm;
  s.geometry_.rectToRaw = rect->R1.t();

  const cv::Size low = rect->lowSize, grid = matchGrid(*rect).size;
  try {
    RectifyMaps maps = buildRectifyMaps(calib, *rect, params.downsample, CV_16SC2);
    s.mapL1_ = maps.left1, s.mapL2_ = maps.left2, s.mapR1_ = maps.right1, s.mapR2_ = maps.right2;
    const cv::Size step =
        params.downsample == Downsample::kRemapThenArea ? mapTarget(*rect, params.downsample).size : low;
    s.stepL_.create(step, CV_8UC1);
    s.stepR_.create(step, CV_8UC1);
  } catch (const cv::Exception& e) {
    return fail(Errc::kCalibration, std::string("cannot build the rectification maps: ") + e.what());
  }
  s.left8_.create(rect->rawSize, CV_8UC1);
  s.right8_.create(rect->rawSize, CV_8UC1);
  for (cv::Mat* m : {&s.rectL_, &s.rectR_}) m->create(grid, CV_8UC1);
  s.dispGrid_.create(grid, CV_32FC1);
  auto matcher = RectifiedMatcher::create(params, *search, grid);
  if (!matcher) return std::unexpected(matcher.error());
  s.matcher_.emplace(std::move(*matcher));
  // The fields: what the same rectification makes of an all-white pair (full 255 = every
  // contributing raw pixel lies inside the image).
  const cv::Mat white(rect->rawSize, CV_8UC1, cv::Scalar(255));
  s.rectify(white, white);
  s.matcher_->setFields(s.rectL_ == 255, s.rectR_ == 255);
  return s;
}

Expected<void> RangeStage::check(const cv::Mat& left, const cv::Mat& right) const {
  for (const auto* im : {&left, &right}) {
    const char* name = im == &left ? "left" : "right";
    if (im->empty()) return fail(Errc::kInvalidArgument, std::string(name) + " image is empty");
    if (im->size() != rect_.rawSize)
      return fail(Errc::kCalibration, std::string(name) + " image is " + sizeText(im->size()) +
                                          ", the calibration is for " + sizeText(rect_.rawSize));
    if (im->channels() != 1 || (im->depth() != CV_8U && im->depth() != CV_16U))
      return fail(Errc::kInvalidArgument, std::string(name) + " image must be mono 8- or 16-bit");
  }
  if (left.depth() != right.depth()) return fail(Errc::kInvalidArgument, "left and right images differ in bit depth");
  return {};
}

void RangeStage::rectify(const cv::Mat& left8, const cv::Mat& right8) {
  const cv::Size low = rect_.lowSize, grid = rectL_.size();
  switch (params_.downsample) {
    case Downsample::kRemapLowRes:
      cv::remap(left8, rectL_, mapL1_, mapL2_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
      cv::remap(right8, rectR_, mapR1_, mapR2_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
      break;
    case Downsample::kRemapThenArea:
      cv::remap(left8, stepL_, mapL1_, mapL2_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
      cv::remap(right8, stepR_, mapR1_, mapR2_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
      cv::resize(stepL_, rectL_, grid, 0, 0, cv::INTER_AREA);
      cv::resize(stepR_, rectR_, grid, 0, 0, cv::INTER_AREA);
      break;
    case Downsample::kAreaThenRemap:
      cv::resize(left8, stepL_, low, 0, 0, cv::INTER_AREA);
      cv::resize(right8, stepR_, low, 0, 0, cv::INTER_AREA);
      cv::remap(stepL_, rectL_, mapL1_, mapL2_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
      cv::remap(stepR_, rectR_, mapR1_, mapR2_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
      break;
  }
}

Expected<void> RangeStage::compute(const cv::Mat& left, const cv::Mat& right, RangeImage& out) {
  if (auto ok = check(left, right); !ok) return ok;
  const StepTimer rectifyTimer;
  const cv::Mat* l = &left;
  const cv::Mat* r = &right;
  if (left.depth() == CV_16U) {
    double maxL = 0, maxR = 0;
    cv::minMaxLoc(left, nullptr, &maxL);
    cv::minMaxLoc(right, nullptr, &maxR);
    const double full = std::max({maxL, maxR, 1.0});
    toEightBit(left, full, left8_);
    toEightBit(right, full, right8_);
    l = &left8_;
    r = &right8_;
  }
  rectify(*l, *r);
  timings_.rectify = rectifyTimer.elapsed();

  matcher_->compute(rectL_, rectR_, dispGrid_, &timings_.match, &timings_.filter);
  out.disparity.create(rect_.lowSize, CV_32FC1);
  dispGrid_(roi_).copyTo(out.disparity);
  const size_t valid = countFinite(out.disparity);

  const StepTimer pointsTimer;
  out.points.create(rect_.lowSize, CV_32FC3);
  disparityToPoints(out.disparity, geometry_, out.points);
  out.scale = rect_.scale;
  out.R1 = rect_.R1;
  out.P1 = rect_.P1;
  out.P1Low = rect_.P1Low;
  out.baselineMm = rect_.baselineMm;
  out.disparityOffset = search_.offset;
  out.validRatio = static_cast<double>(valid) / static_cast<double>(rect_.lowSize.area());
  timings_.points = pointsTimer.elapsed();
  return {};
}

}  // namespace pv
