#include "pipeline/stereo/matcher.h"

#include <time.h>

#include <algorithm>
#include <string>

#include <opencv2/imgproc.hpp>

#include "pipeline/stereo/disparity_kernels.h"

namespace pv {
namespace {

double threadCpuMs() {
  timespec ts{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

cv::Ptr<cv::StereoMatcher> makeMatcher(const RangeParams& p, const DisparitySearch& s) {
  // Speckle filtering and the left-right check run outside the matcher (filterSpeckles,
  // leftRightCheck) so that both matchers get exactly the same post-processing.
  if (p.matcher == StereoMatcherKind::kSemiGlobal) {
    const int area = p.blockSize * p.blockSize;
    return cv::StereoSGBM::create(s.minDisparity, s.numDisparities, p.blockSize, 8 * area, 32 * area, -1, 31,
                                  p.uniquenessRatio, 0, 0, cv::StereoSGBM::MODE_SGBM);
  }
  auto m = cv::StereoBM::create(s.numDisparities, p.blockSize);
  m->setMinDisparity(s.minDisparity);
  m->setUniquenessRatio(p.uniquenessRatio);
  m->setSpeckleWindowSize(0);
  m->setDisp12MaxDiff(-1);
  m->setTextureThreshold(10);
  m->setPreFilterCap(31);
  return m;
}

}  // namespace

StepTimer::StepTimer() : wall0_(cv::getTickCount()), cpu0_(threadCpuMs()) {}

StepTime StepTimer::elapsed() const {
  return {(cv::getTickCount() - wall0_) * 1000.0 / cv::getTickFrequency(), threadCpuMs() - cpu0_};
}

Expected<RectifiedMatcher> RectifiedMatcher::create(const RangeParams& params, const DisparitySearch& search,
                                                    cv::Size size) {
  if (search.numDisparities <= 0 || search.numDisparities % 16 != 0)
    return fail(Errc::kConfig, "number of disparities must be a positive multiple of 16, is " +
                                   std::to_string(search.numDisparities));
  if (search.numDisparities + std::max(search.minDisparity, 0) + params.blockSize >= size.width)
    return fail(Errc::kConfig, "the disparity search (" + std::to_string(search.numDisparities) +
                                   " px from " + std::to_string(search.minDisparity) +
                                   ") does not fit an image " + std::to_string(size.width) + " px wide");
  if (params.blockSize % 2 == 0 || params.blockSize < (params.matcher == StereoMatcherKind::kBlock ? 5 : 1) ||
      params.blockSize > 51 || params.blockSize >= std::min(size.width, size.height))
    return fail(Errc::kConfig, "block size " + std::to_string(params.blockSize) +
                                   " must be odd, 5..51 for bm (1..51 for sgbm) and smaller than the image");
  RectifiedMatcher m;
  m.params_ = params;
  m.search_ = search;
  m.size_ = size;
  try {
    m.matcher_ = makeMatcher(params, search);
  } catch (const cv::Exception& e) {
    return fail(Errc::kConfig, std::string("cannot create the stereo matcher: ") + e.what());
  }
  for (cv::Mat* b : {&m.flipL_, &m.flipR_}) b->create(size, CV_8UC1);
  for (cv::Mat* b : {&m.disp16_, &m.dispRightFlipped16_, &m.dispRight16_}) b->create(size, CV_16SC1);
  return m;
}

void RectifiedMatcher::setFields(const cv::Mat& leftField, const cv::Mat& rightField) {
  CV_Assert(leftField.size() == size_ && rightField.size() == size_ && leftField.type() == CV_8UC1 &&
            rightField.type() == CV_8UC1);
  const cv::Mat block = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(params_.blockSize, params_.blockSize));
  // Outside the image counts as outside the field.
  cv::erode(leftField, leftInside_, block, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::erode(rightField, rightInside_, block, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
}

size_t RectifiedMatcher::compute(const cv::Mat& left, const cv::Mat& right, cv::Mat& disparity, StepTime* match,
                                 StepTime* filter) {
  CV_Assert(left.size() == size_ && right.size() == size_ && left.type() == CV_8UC1 && right.type() == CV_8UC1);
  const StepTimer matchTimer;
  matcher_->compute(left, right, disp16_);
  if (params_.leftRightCheck) {
    // The right view's disparities: the same matcher on the mirrored pair (the mirrored
    // right image as the left one) searches the same range.
    cv::flip(left, flipL_, 1);
    cv::flip(right, flipR_, 1);
    matcher_->compute(flipR_, flipL_, dispRightFlipped16_);
    cv::flip(dispRightFlipped16_, dispRight16_, 1);
  }
  if (match) *match = matchTimer.elapsed();

  const StepTimer filterTimer;
  const int invalid16 = (search_.minDisparity - 1) * 16;
  if (params_.leftRightCheck) {
    // The mirrored match is blind in its first numDisparities-1+min columns plus half a
    // block: the right image's last columns, where a left match cannot be checked.
    const int blind = paddingFor(search_, params_.blockSize);
    leftRightCheck(disp16_, dispRight16_, params_.leftRightMaxDiff * 16, invalid16, size_.width - blind);
  }
  if (!leftInside_.empty()) maskOutsideField(disp16_, leftInside_, rightInside_, invalid16);
  if (params_.speckleWindow > 0)
    cv::filterSpeckles(disp16_, invalid16, params_.speckleWindow, static_cast<int>(params_.speckleRange * 16),
                       speckleBuf_);
  disparity.create(size_, CV_32FC1);
  const size_t valid =
      disparityToFloat(disp16_, search_.minDisparity * 16, static_cast<float>(search_.offset), disparity);
  if (filter) *filter = filterTimer.elapsed();
  return valid;
}

}  // namespace pv
