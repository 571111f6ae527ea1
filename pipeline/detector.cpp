#include "pipeline/detector.h"

#include <chrono>

namespace pv {
namespace {

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

Detector::Detector(RangeStage range, ExtractStage extract, PositionStage position)
    : range_(std::move(range)), extract_(std::move(extract)), position_(std::move(position)) {}

Expected<std::unique_ptr<Detector>> Detector::create(const CellConfig& cell, const StereoCalibration& calib,
                                                     const JobConfig& job) {
  std::vector<ModelConfig> models;
  for (const auto& m : cell.models)
    if (job.models.empty() || std::find(job.models.begin(), job.models.end(), m.name) != job.models.end())
      models.push_back(m);
  auto range = RangeStage::create(calib, cell.range);
  if (!range) return std::unexpected(range.error());
  auto extract = ExtractStage::create(calib, models, cell.extract);
  if (!extract) return std::unexpected(extract.error());
  auto position = PositionStage::create(calib, models, cell.position);
  if (!position) return std::unexpected(position.error());
  return std::unique_ptr<Detector>(new Detector(std::move(*range), std::move(*extract), std::move(*position)));
}

Expected<SceneResult> Detector::detect(const cv::Mat& left, const cv::Mat& right, const cv::Mat& gray) {
  SceneResult result;
  const auto t0 = std::chrono::steady_clock::now();
  auto t = t0;
  if (auto ok = range_.compute(left, right, rangeImage_); !ok) return std::unexpected(ok.error());
  result.timing.rangeMs = msSince(t);
  t = std::chrono::steady_clock::now();
  if (auto ok = extract_.extract(rangeImage_, candidates_); !ok) return std::unexpected(ok.error());
  result.timing.extractMs = msSince(t);
  result.candidates = static_cast<int>(candidates_.size());
  t = std::chrono::steady_clock::now();
  if (auto ok = position_.position(gray, candidates_, result.objects); !ok) return std::unexpected(ok.error());
  result.timing.positionMs = msSince(t);
  result.timing.totalMs = msSince(t0);
  return result;
}

}  // namespace pv
