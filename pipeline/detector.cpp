#include "pipeline/detector.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "common/angles.h"

namespace pv {
namespace {

constexpr double kSameCandidateMm = 10, kSameCandidateDeg = 2;

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

Detector::Detector(RangeStage range, ExtractStage extract, PositionStage position, std::vector<int> cellIndex)
    : range_(std::move(range)),
      extract_(std::move(extract)),
      position_(std::move(position)),
      cellIndex_(std::move(cellIndex)) {}

Expected<std::unique_ptr<Detector>> Detector::create(const CellConfig& cell, const StereoCalibration& calib,
                                                     const JobConfig& job) {
  std::vector<ModelConfig> models;
  std::vector<int> index;
  for (size_t i = 0; i < cell.models.size(); ++i) {
    const auto& m = cell.models[i];
    if (job.models.empty() || std::find(job.models.begin(), job.models.end(), m.name) != job.models.end()) {
      models.push_back(m);
      index.push_back(static_cast<int>(i));
    }
  }
  auto range = RangeStage::create(calib, cell.range);
  if (!range) return std::unexpected(range.error());
  auto extract = ExtractStage::create(calib, models, cell.extract);
  if (!extract) return std::unexpected(extract.error());
  auto position = PositionStage::create(calib, models, cell.position);
  if (!position) return std::unexpected(position.error());
  return std::unique_ptr<Detector>(
      new Detector(std::move(*range), std::move(*extract), std::move(*position), std::move(index)));
}

Expected<SceneResult> Detector::detect(const cv::Mat& left, const cv::Mat& right, const cv::Mat& gray) {
  SceneResult result;
  const auto t0 = std::chrono::steady_clock::now();
  if (auto ok = range_.compute(left, right, rangeImage_); !ok) return std::unexpected(ok.error());
  result.timing.rangeMs = msSince(t0);
  if (auto ok = recognize(rangeImage_, gray, result); !ok) return std::unexpected(ok.error());
  result.timing.totalMs = msSince(t0);
  return result;
}

Expected<void> Detector::recognize(const RangeImage& range, const cv::Mat& gray, SceneResult& result) {
  result.objects.clear();
  auto t = std::chrono::steady_clock::now();
  if (auto ok = extract_.extract(range, candidates_); !ok) return ok;
  result.timing.extractMs = msSince(t);
  result.candidates = static_cast<int>(candidates_.size());
  t = std::chrono::steady_clock::now();
  if (auto ok = position_.position(gray, candidates_, result.objects); !ok) return ok;
  result.timing.positionMs = msSince(t);
  tried_ = candidates_;
  for (int round = 0; round < kResidualRounds && !result.objects.empty(); ++round) {
    found_.clear();
    for (const Detection& d : result.objects) {
      Candidate c;
      c.modelIndex = d.modelIndex;
      c.x = d.x;
      c.y = d.y;
      c.z = d.z;
      c.rz = d.rz;
      found_.push_back(c);
    }
    t = std::chrono::steady_clock::now();
    if (auto ok = extract_.extractResidual(found_, candidates_); !ok) return ok;
    result.timing.extractMs += msSince(t);
    // A candidate that repeats one already positioned in this scene would give the same answer.
    std::erase_if(candidates_, [&](const Candidate& c) {
      for (const Candidate& o : tried_)
        if (o.modelIndex == c.modelIndex && std::hypot(o.x - c.x, o.y - c.y) < kSameCandidateMm &&
            std::abs(wrapAngleDeg(o.rz - c.rz, 180.0)) < kSameCandidateDeg)
          return true;
      return false;
    });
    if (candidates_.empty()) break;
    tried_.insert(tried_.end(), candidates_.begin(), candidates_.end());
    result.candidates += static_cast<int>(candidates_.size());
    const size_t before = result.objects.size();
    t = std::chrono::steady_clock::now();
    if (auto ok = position_.positionMore(gray, candidates_, result.objects); !ok) return ok;
    result.timing.positionMs += msSince(t);
    if (result.objects.size() <= before) break;
  }
  for (Detection& d : result.objects) d.modelIndex = cellIndex_[d.modelIndex];
  return {};
}

Expected<LoadedCell> loadDetector(const std::filesystem::path& configFile) {
  LoadedCell out;
  auto cell = loadCellConfig(configFile);
  if (!cell) return std::unexpected(cell.error());
  out.cell = std::move(*cell);
  auto calib = loadCalibration(out.cell.calibrationPath);
  if (!calib) return std::unexpected(calib.error());
  out.calib = *calib;
  auto det = Detector::create(out.cell, out.calib, out.cell.jobs.front());
  if (!det) return std::unexpected(det.error());
  out.detector = std::move(*det);
  return out;
}

}  // namespace pv
